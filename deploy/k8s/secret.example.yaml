# The token every client sends in its hello. Do not apply this file as it is: create the Secret
# from a file of your own (first line = the token), for example
#   head -c 32 /dev/urandom | base64 > token && kubectl create secret generic faep-token --from-file=token=token
# This example exists so that the offline check (make test) sees the Secret the pods mount.
apiVersion: v1
kind: Secret
metadata:
  name: faep-token
  labels:
    app.kubernetes.io/name: faep
type: Opaque
stringData:
  token: "replace-me-with-a-random-token"
