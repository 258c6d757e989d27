# kubectl apply -k deploy/kubernetes  (edit secret.yaml first: the tokens and the database URL)
apiVersion: kustomize.config.k8s.io/v1beta1
kind: Kustomization
namespace: hexguard
resources:
  - namespace.yaml
  - configmap.yaml
  - secret.yaml
  - deployment.yaml
  - service.yaml
  - hpa.yaml
  - pdb.yaml
