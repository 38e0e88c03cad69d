# Zenoh routers of the fleet (zenohd, the Eclipse Zenoh image), TLS + access control from
# deploy/zenoh/router.json5. Before applying (see docs/operations.md):
#   kubectl -n safestep create configmap zenoh-router --from-file=router.json5=deploy/zenoh/router.json5
#   kubectl -n safestep create secret generic safestep-tls --from-file=CERT_DIR   # gen-certs.sh output
# One router here. A larger fleet runs routers as a StatefulSet (stable names) and lists
# the others in each router's `connect`, so that a teacher and a trainer on different
# routers still meet; the teacher and trainers may then list several routers too.
apiVersion: apps/v1
kind: Deployment
metadata:
  name: zenoh-router
  namespace: safestep
  labels: {app.kubernetes.io/name: zenoh-router, app.kubernetes.io/part-of: safestep}
spec:
  replicas: 1
  selector:
    matchLabels: {app.kubernetes.io/name: zenoh-router}
  template:
    metadata:
      labels: {app.kubernetes.io/name: zenoh-router, app.kubernetes.io/part-of: safestep}
    spec:
      containers:
        - name: zenohd
          image: eclipse/zenoh:1.10.2
          args: ["-c", "/etc/zenoh/router.json5"]
          ports:
            - {name: zenoh-tls, containerPort: 7447, protocol: TCP}
          volumeMounts:
            - {name: config, mountPath: /etc/zenoh, readOnly: true}
            - {name: tls, mountPath: /etc/safestep/tls, readOnly: true}
          readinessProbe:
            tcpSocket: {port: zenoh-tls}
            periodSeconds: 5
          resources:
            requests: {cpu: 250m, memory: 128Mi}
            limits: {memory: 512Mi}
          securityContext:
            runAsNonRoot: true
            runAsUser: 65532
            allowPrivilegeEscalation: false
            readOnlyRootFilesystem: true
      volumes:
        - name: config
          configMap: {name: zenoh-router}
        - name: tls
          secret: {secretName: safestep-tls, defaultMode: 0440}
---
apiVersion: v1
kind: Service
metadata:
  name: zenoh-router
  namespace: safestep
  labels: {app.kubernetes.io/name: zenoh-router, app.kubernetes.io/part-of: safestep}
spec:
  selector: {app.kubernetes.io/name: zenoh-router}
  ports:
    - {name: zenoh-tls, port: 7447, targetPort: zenoh-tls, protocol: TCP}
