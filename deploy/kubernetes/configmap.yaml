# Service settings (each flag of `hexguard serve` has an environment variable).
apiVersion: v1
kind: ConfigMap
metadata:
  name: hexguard
  namespace: hexguard
  labels: { app.kubernetes.io/name: hexguard }
data:
  HEXGUARD_ADDR: "0.0.0.0:8080"
  HEXGUARD_TOKENS: /etc/hexguard/tokens.json
  # Requests' time budget, the lease of a claimed job, and the shutdown grace (s): the pod's
  # terminationGracePeriodSeconds is longer than the grace.
  HEXGUARD_TIMEOUT_S: "30"
  HEXGUARD_JOB_LEASE_S: "15"
  HEXGUARD_SHUTDOWN_GRACE_S: "20"
  # CPU workers: the container's CPU limit (the default would be the node's cores).
  HEXGUARD_CPU_WORKERS: "2"
  # The workers' scheduling below the request threads (nice increment, or idle).
  HEXGUARD_CPU_PRIORITY: "10"
  RUST_LOG: info
