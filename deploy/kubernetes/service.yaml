apiVersion: v1
kind: Service
metadata:
  name: hexguard
  namespace: hexguard
  labels: { app.kubernetes.io/name: hexguard }
spec:
  selector: { app.kubernetes.io/name: hexguard }
  ports:
    - { name: http, port: 8080, targetPort: http, protocol: TCP }
