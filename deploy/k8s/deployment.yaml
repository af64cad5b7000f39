# faep serve pods. Sessions live in memory and are snapshotted to the shared faep-state volume;
# any pod can resume any session from its snapshot. Requests are sized for configmap.yaml's
# max-sessions from the measured CPU per session (bench/results/2026-12-17-sessions-per-core).
apiVersion: apps/v1
kind: Deployment
metadata:
  name: faep
  labels:
    app.kubernetes.io/name: faep
    app.kubernetes.io/component: planner
spec:
  replicas: 3
  selector:
    matchLabels:
      app.kubernetes.io/name: faep
      app.kubernetes.io/component: planner
  strategy:
    type: RollingUpdate
    rollingUpdate:
      maxUnavailable: 1
      maxSurge: 1
  template:
    metadata:
      labels:
        app.kubernetes.io/name: faep
        app.kubernetes.io/component: planner
    spec:
      # SIGTERM: faep serve stops accepting, writes every session's final snapshot and closes its
      # connections with a `shutdown` notification; the vehicles reconnect through the Service.
      terminationGracePeriodSeconds: 30
      securityContext:
        runAsNonRoot: true
        runAsUser: 7447
        runAsGroup: 7447
        fsGroup: 7447
        seccompProfile:
          type: RuntimeDefault
      affinity:
        podAntiAffinity:
          preferredDuringSchedulingIgnoredDuringExecution:
            - weight: 100
              podAffinityTerm:
                topologyKey: kubernetes.io/hostname
                labelSelector:
                  matchLabels:
                    app.kubernetes.io/name: faep
      containers:
        - name: faep
          image: faep:0.1.0  # built from deploy/Dockerfile; push it to your registry and set it here
          imagePullPolicy: IfNotPresent
          command: ["/usr/local/bin/faep"]
          args:
            - serve
            - --config
            - /etc/faep/faep.toml
            - --listen
            - 0.0.0.0:7447
            - --state-dir
            - /var/lib/faep
            - --token-file
            - /etc/faep/token/token
          ports:
            - name: faep
              containerPort: 7447
              protocol: TCP
          resources:
            requests:
              cpu: "1"       # 8 sessions x 0.118 CPU s per flight s (bench/results/2026-12-17-sessions-per-core)
              memory: 1Gi    # 13 MB + 8 x ~44 MB office-sized sessions, with room
            limits:
              memory: 8Gi
          startupProbe:
            exec:
              command: ["/usr/local/bin/faep", "health", "--connect", "127.0.0.1:7447", "--token-file", "/etc/faep/token/token", "--timeout-s", "2"]
            periodSeconds: 2
            timeoutSeconds: 3
            failureThreshold: 60
          livenessProbe:
            exec:
              command: ["/usr/local/bin/faep", "health", "--connect", "127.0.0.1:7447", "--token-file", "/etc/faep/token/token", "--timeout-s", "2"]
            periodSeconds: 10
            timeoutSeconds: 3
            failureThreshold: 3
          readinessProbe:
            exec:
              command: ["/usr/local/bin/faep", "health", "--ready", "--connect", "127.0.0.1:7447", "--token-file", "/etc/faep/token/token", "--timeout-s", "2"]
            periodSeconds: 5
            timeoutSeconds: 3
            failureThreshold: 1
          securityContext:
            allowPrivilegeEscalation: false
            readOnlyRootFilesystem: true
            capabilities:
              drop: ["ALL"]
          volumeMounts:
            - name: config
              mountPath: /etc/faep/faep.toml
              subPath: faep.toml
              readOnly: true
            - name: token
              mountPath: /etc/faep/token
              readOnly: true
            - name: state
              mountPath: /var/lib/faep
            - name: tmp
              mountPath: /tmp
      volumes:
        - name: config
          configMap:
            name: faep-config
        - name: token
          secret:
            secretName: faep-token
            defaultMode: 0440
        - name: state
          persistentVolumeClaim:
            claimName: faep-state
        - name: tmp
          emptyDir:
            sizeLimit: 1Gi
