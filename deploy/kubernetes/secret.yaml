# The bearer tokens (name, SHA-256 of the token, scopes; never the token itself) and the
# database URL. Replace both before applying; or create it from files:
#   kubectl -n hexguard create secret generic hexguard \
#     --from-file=tokens.json --from-literal=database-url=postgres://...
apiVersion: v1
kind: Secret
metadata:
  name: hexguard
  namespace: hexguard
  labels: { app.kubernetes.io/name: hexguard }
type: Opaque
stringData:
  database-url: postgres://hexguard:change-me@postgres.hexguard.svc:5432/hexguard
  tokens.json: |
    [{"name": "example", "sha256": "8e37be9964b5eaf61f63e92c337c762df71e2cc91f06e9a575f31240557d078f", "scopes": ["admin"]}]
