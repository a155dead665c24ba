# kubectl apply -k deploy/k8s
# Point it at your registry first, e.g.:
#   kustomize edit set image head-impact=registry.example/head-impact:0.2.0
apiVersion: kustomize.config.k8s.io/v1beta1
kind: Kustomization
resources:
  - redis.yaml
  - deployment.yaml
  - service.yaml
  - hpa.yaml
  - pdb.yaml
images:
  - name: head-impact
    newTag: 0.2.0
