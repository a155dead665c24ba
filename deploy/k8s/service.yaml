# The API inside the cluster: http://head-impact (port 80) to the pods' port 8080.
apiVersion: v1
kind: Service
metadata:
  name: head-impact
  labels:
    app.kubernetes.io/name: head-impact
    app.kubernetes.io/component: api
spec:
  type: ClusterIP
  selector:
    app.kubernetes.io/name: head-impact
    app.kubernetes.io/component: api
  ports:
    - name: http
      port: 80
      targetPort: http
      protocol: TCP
