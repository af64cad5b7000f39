# faep serve's options for every pod (deploy/README.md has the table). listen, state-dir and
# token-file are set on the command line in deployment.yaml.
apiVersion: v1
kind: ConfigMap
metadata:
  name: faep-config
  labels:
    app.kubernetes.io/name: faep
data:
  faep.toml: |
    # Sessions per pod: deployment.yaml's resource requests are sized for this number
    # (bench/results/2026-12-17-sessions-per-core).
    max-sessions = 8
    max-connections = 64
    max-map-voxels = 67108864
    idle-timeout-s = 300
    max-request-rate = 10000
    max-outgoing-bytes = 67108864
    max-line-bytes = 1048576
    max-attachment-bytes = 16777216
    snapshot-interval-s = 1
    log-format = "json"
