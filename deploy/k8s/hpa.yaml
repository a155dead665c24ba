# Two to six replicas on CPU: the solver is CPU-bound (memory is bounded by cache.max_bytes, not
# by load). 70 % of the 500m request; scale-down waits 5 minutes of lower load.
apiVersion: autoscaling/v2
kind: HorizontalPodAutoscaler
metadata:
  name: head-impact
  labels:
    app.kubernetes.io/name: head-impact
    app.kubernetes.io/component: api
spec:
  scaleTargetRef:
    apiVersion: apps/v1
    kind: Deployment
    name: head-impact
  minReplicas: 2
  maxReplicas: 6
  metrics:
    - type: Resource
      resource:
        name: cpu
        target:
          type: Utilization
          averageUtilization: 70
  behavior:
    scaleDown:
      stabilizationWindowSeconds: 300
