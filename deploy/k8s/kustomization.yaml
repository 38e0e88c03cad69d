# kubectl apply -k deploy/k8s (after creating the ConfigMaps and Secrets named in the files)
apiVersion: kustomize.config.k8s.io/v1beta1
kind: Kustomization
resources:
  - teacher.yaml
  - zenoh-router.yaml
  - trainer-job.yaml
