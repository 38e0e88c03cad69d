# The teacher: one replica (each report is one database transaction, so a second replica
# on the same PostgreSQL would also be correct, but the dashboard's live events come from
# the replica that recorded them). It is a Zenoh client of the routers and serves REST
# (dashboard, CLI, /metrics, /health) inside the cluster.
#   kubectl -n safestep create secret generic safestep-teacher \
#     --from-literal=database-url=postgresql://safestep:...@postgres:5432/safestep \
#     --from-literal=api-token=$(openssl rand -hex 24)
apiVersion: v1
kind: Namespace
metadata:
  name: safestep
---
apiVersion: apps/v1
kind: Deployment
metadata:
  name: safestep-teacher
  namespace: safestep
  labels: {app.kubernetes.io/name: safestep-teacher, app.kubernetes.io/part-of: safestep}
spec:
  replicas: 1
  strategy: {type: Recreate}
  selector:
    matchLabels: {app.kubernetes.io/name: safestep-teacher}
  template:
    metadata:
      labels: {app.kubernetes.io/name: safestep-teacher, app.kubernetes.io/part-of: safestep}
    spec:
      terminationGracePeriodSeconds: 20
      containers:
        - name: teacher
          image: safestep:0.1.0
          command: ["safestep", "serve", "--log-level", "info"]
          env:
            - name: SAFESTEP_DATABASE_URL
              valueFrom: {secretKeyRef: {name: safestep-teacher, key: database-url}}
            - name: SAFESTEP_API_TOKEN
              valueFrom: {secretKeyRef: {name: safestep-teacher, key: api-token}}
            - {name: SAFESTEP_HOST, value: "0.0.0.0"}
            - {name: SAFESTEP_PORT, value: "8000"}
            - {name: SAFESTEP_ZENOH_MODE, value: client}
            - {name: SAFESTEP_ZENOH_LISTEN, value: "[]"}
            - name: SAFESTEP_ZENOH_CONNECT
              value: '["tls/zenoh-router.safestep.svc.cluster.local:7447#root_ca_certificate_file=/etc/safestep/tls/ca.pem;connect_certificate_file=/etc/safestep/tls/teacher.pem;connect_private_key_file=/etc/safestep/tls/teacher.key;enable_mtls=true"]'
            - {name: SAFESTEP_ZENOH_WORKERS, value: "4"}
            - {name: SAFESTEP_LOG_FORMAT, value: json}
          ports:
            - {name: http, containerPort: 8000, protocol: TCP}
          readinessProbe:
            httpGet: {path: /health, port: http}
            periodSeconds: 5
            failureThreshold: 3
          livenessProbe:
            httpGet: {path: /health, port: http}
            periodSeconds: 15
            failureThreshold: 8
          resources:
            requests: {cpu: "1", memory: 512Mi}
            limits: {memory: 2Gi}
          volumeMounts:
            - {name: tls, mountPath: /etc/safestep/tls, readOnly: true}
          securityContext:
            runAsNonRoot: true
            runAsUser: 10001
            allowPrivilegeEscalation: false
      volumes:
        - name: tls
          secret: {secretName: safestep-tls, defaultMode: 0440}
---
apiVersion: v1
kind: Service
metadata:
  name: safestep-teacher
  namespace: safestep
  labels: {app.kubernetes.io/name: safestep-teacher, app.kubernetes.io/part-of: safestep}
  annotations:
    prometheus.io/scrape: "true"
    prometheus.io/port: "8000"
    prometheus.io/path: /metrics
spec:
  selector: {app.kubernetes.io/name: safestep-teacher}
  ports:
    - {name: http, port: 8000, targetPort: http, protocol: TCP}
