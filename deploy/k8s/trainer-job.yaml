# Trainers: an Indexed Job, pod i trains the i-th run id of the `safestep-runs` ConfigMap
# (one id per line; `safestep runs create ... --start` prints them) and reports to the
# teacher over Zenoh through the routers, with the trainer certificate. A killed pod is
# retried (backoffLimitPerIndex) and resumes from its checkpoint on the shared volume.
#   kubectl -n safestep create configmap safestep-runs --from-file=runs.txt
# Set `completions`/`parallelism` to the number of runs.
apiVersion: batch/v1
kind: Job
metadata:
  name: safestep-trainers
  namespace: safestep
  labels: {app.kubernetes.io/name: safestep-trainer, app.kubernetes.io/part-of: safestep}
spec:
  completionMode: Indexed
  completions: 8
  parallelism: 8
  backoffLimitPerIndex: 10
  maxFailedIndexes: 2
  template:
    metadata:
      labels: {app.kubernetes.io/name: safestep-trainer, app.kubernetes.io/part-of: safestep}
    spec:
      restartPolicy: Never
      containers:
        - name: trainer
          image: safestep:0.1.0
          command: ["/bin/bash", "-c"]
          args:
            - |
              set -eu
              RUN=$(sed -n "$((JOB_COMPLETION_INDEX + 1))p" /etc/safestep/runs/runs.txt)
              TLS=/etc/safestep/tls
              exec safestep train --run "$RUN" --transport zenoh --checkpoints /checkpoints \
                --teacher "tls/zenoh-router.safestep.svc.cluster.local:7447#root_ca_certificate_file=$TLS/ca.pem;connect_certificate_file=$TLS/trainer.pem;connect_private_key_file=$TLS/trainer.key;enable_mtls=true"
          env:
            - {name: OMP_NUM_THREADS, value: "1"}
            - {name: MKL_NUM_THREADS, value: "1"}
            - name: SAFESTEP_API_TOKEN
              valueFrom: {secretKeyRef: {name: safestep-teacher, key: api-token}}
          resources:
            requests: {cpu: "1", memory: 2Gi}
            limits: {memory: 4Gi}
          volumeMounts:
            - {name: tls, mountPath: /etc/safestep/tls, readOnly: true}
            - {name: runs, mountPath: /etc/safestep/runs, readOnly: true}
            - {name: checkpoints, mountPath: /checkpoints}
          securityContext:
            runAsNonRoot: true
            runAsUser: 10001
            allowPrivilegeEscalation: false
      volumes:
        - name: tls
          secret: {secretName: safestep-tls, defaultMode: 0440}
        - name: runs
          configMap: {name: safestep-runs}
        - name: checkpoints
          persistentVolumeClaim: {claimName: safestep-checkpoints}
---
apiVersion: v1
kind: PersistentVolumeClaim
metadata:
  name: safestep-checkpoints
  namespace: safestep
spec:
  accessModes: [ReadWriteMany]
  resources:
    requests: {storage: 20Gi}
