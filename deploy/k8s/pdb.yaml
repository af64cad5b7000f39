# Voluntary disruptions (node drains, upgrades) take down at most one pod at a time.
apiVersion: policy/v1
kind: PodDisruptionBudget
metadata:
  name: faep
  labels:
    app.kubernetes.io/name: faep
spec:
  maxUnavailable: 1
  selector:
    matchLabels:
      app.kubernetes.io/name: faep
      app.kubernetes.io/component: planner
