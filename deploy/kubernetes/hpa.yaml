# Checks are CPU-bound: scale on CPU use, slowly down (a long check should not lose its pod).
apiVersion: autoscaling/v2
kind: HorizontalPodAutoscaler
metadata:
  name: hexguard
  namespace: hexguard
  labels: { app.kubernetes.io/name: hexguard }
spec:
  scaleTargetRef:
    apiVersion: apps/v1
    kind: Deployment
    name: hexguard
  minReplicas: 2
  maxReplicas: 10
  metrics:
    - type: Resource
      resource:
        name: cpu
        target: { type: Utilization, averageUtilization: 70 }
  behavior:
    scaleDown:
      stabilizationWindowSeconds: 300
      policies:
        - { type: Pods, value: 1, periodSeconds: 60 }
