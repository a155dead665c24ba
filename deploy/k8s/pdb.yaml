# A node drain takes at most one of the (at least two) replicas away at a time.
apiVersion: policy/v1
kind: PodDisruptionBudget
metadata:
  name: head-impact
  labels:
    app.kubernetes.io/name: head-impact
    app.kubernetes.io/component: api
spec:
  minAvailable: 1
  selector:
    matchLabels:
      app.kubernetes.io/name: head-impact
      app.kubernetes.io/component: api
