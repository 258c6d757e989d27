# Stateless replicas on one PostgreSQL: any replica serves any request and claims any job.
apiVersion: apps/v1
kind: Deployment
metadata:
  name: hexguard
  namespace: hexguard
  labels: { app.kubernetes.io/name: hexguard }
spec:
  replicas: 2
  selector:
    matchLabels: { app.kubernetes.io/name: hexguard }
  strategy:
    type: RollingUpdate
    rollingUpdate: { maxUnavailable: 0, maxSurge: 1 }
  template:
    metadata:
      labels: { app.kubernetes.io/name: hexguard }
      annotations:
        prometheus.io/scrape: "true"
        prometheus.io/port: "8080"
        prometheus.io/path: /metrics
    spec:
      # Longer than HEXGUARD_SHUTDOWN_GRACE_S: requests in flight finish, running jobs go
      # back to the queue before the pod is killed.
      terminationGracePeriodSeconds: 30
      securityContext:
        runAsNonRoot: true
        runAsUser: 10001
        runAsGroup: 10001
        seccompProfile: { type: RuntimeDefault }
      containers:
        - name: hexguard
          image: hexguard:latest
          imagePullPolicy: IfNotPresent
          args: ["serve"]
          ports:
            - { name: http, containerPort: 8080, protocol: TCP }
          envFrom:
            - configMapRef: { name: hexguard }
          env:
            - name: HEXGUARD_DATABASE
              valueFrom:
                secretKeyRef: { name: hexguard, key: database-url }
            - name: HEXGUARD_REPLICA
              valueFrom:
                fieldRef: { fieldPath: metadata.name }
          volumeMounts:
            - { name: tokens, mountPath: /etc/hexguard, readOnly: true }
          resources:
            requests: { cpu: "1", memory: 512Mi }
            limits: { cpu: "2", memory: 2Gi }
          # Liveness: the process answers (never waits behind the CPU pool).
          livenessProbe:
            httpGet: { path: /healthz, port: http }
            periodSeconds: 10
            timeoutSeconds: 3
            failureThreshold: 3
          # Readiness: 503 while every CPU worker is busy with requests waiting, or while
          # shutting down, so the Service sends new work elsewhere.
          readinessProbe:
            httpGet: { path: /readyz, port: http }
            periodSeconds: 5
            timeoutSeconds: 2
            failureThreshold: 2
          startupProbe:
            httpGet: { path: /healthz, port: http }
            periodSeconds: 2
            failureThreshold: 30
          securityContext:
            allowPrivilegeEscalation: false
            readOnlyRootFilesystem: true
            capabilities: { drop: ["ALL"] }
      volumes:
        - name: tokens
          secret:
            secretName: hexguard
            items:
              - { key: tokens.json, path: tokens.json }
