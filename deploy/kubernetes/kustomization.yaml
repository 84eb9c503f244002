# kubectl apply -k deploy/kubernetes   (after replacing secret.example.yaml's values, or create the Secret yourself)
apiVersion: kustomize.config.k8s.io/v1beta1
kind: Kustomization
resources:
  - secret.example.yaml
  - postgres.yaml
  - binpickd.yaml
