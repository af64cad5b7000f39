# The shared state store: every pod writes its sessions' snapshots here (faep serve --state-dir),
# so a session can be resumed on another pod. It must be ReadWriteMany (NFS, CephFS, EFS, Filestore,
# Azure Files...): set storageClassName to such a class of your cluster.
apiVersion: v1
kind: PersistentVolumeClaim
metadata:
  name: faep-state
  labels:
    app.kubernetes.io/name: faep
spec:
  accessModes: ["ReadWriteMany"]
  resources:
    requests:
      storage: 20Gi
