# The admin token and the database URL of binpickd, and PostgreSQL's password. An example: make your own with
#   kubectl create secret generic binpick --from-literal=admin-token=$(openssl rand -hex 32) \
#     --from-literal=postgres-password=... --from-literal=database-url=postgresql://binpick:...@postgres:5432/binpick
# and never commit real values.
apiVersion: v1
kind: Secret
metadata:
  name: binpick
  labels:
    app.kubernetes.io/part-of: binpick
type: Opaque
stringData:
  admin-token: CHANGE-ME-admin-token
  postgres-password: CHANGE-ME-postgres-password
  database-url: postgresql://binpick:CHANGE-ME-postgres-password@postgres:5432/binpick
