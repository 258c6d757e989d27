# At most one replica down at a time for voluntary disruptions (node drains, upgrades).
apiVersion: policy/v1
kind: PodDisruptionBudget
metadata:
  name: hexguard
  namespace: hexguard
  labels: { app.kubernetes.io/name: hexguard }
spec:
  maxUnavailable: 1
  selector:
    matchLabels: { app.kubernetes.io/name: hexguard }
