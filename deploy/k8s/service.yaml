# The one address vehicles connect to: any ready pod takes a new session; a vehicle whose pod went
# away reconnects here and resumes its session (session.resume with its secret) on another pod.
apiVersion: v1
kind: Service
metadata:
  name: faep
  labels:
    app.kubernetes.io/name: faep
spec:
  type: ClusterIP
  selector:
    app.kubernetes.io/name: faep
    app.kubernetes.io/component: planner
  ports:
    - name: faep
      port: 7447
      targetPort: faep
      protocol: TCP
