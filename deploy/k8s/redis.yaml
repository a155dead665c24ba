# Redis for the replicas' shared answer cache (cache.redis_url). A cache, so no persistence: no
# snapshots, no append-only file, a bounded memory with least-recently-used eviction; a restart
# only empties it. One replica: losing it costs cache hits, not answers. Redis 7.2: the last
# BSD-licensed line (valkey/valkey:7.2 is a drop-in alternative).
apiVersion: apps/v1
kind: Deployment
metadata:
  name: head-impact-redis
  labels:
    app.kubernetes.io/name: head-impact
    app.kubernetes.io/component: cache
spec:
  replicas: 1
  selector:
    matchLabels:
      app.kubernetes.io/name: head-impact
      app.kubernetes.io/component: cache
  template:
    metadata:
      labels:
        app.kubernetes.io/name: head-impact
        app.kubernetes.io/component: cache
    spec:
      enableServiceLinks: false
      automountServiceAccountToken: false
      securityContext:
        # The image's redis user; as non-root its entrypoint runs redis-server directly.
        runAsNonRoot: true
        runAsUser: 999
        runAsGroup: 999
        seccompProfile:
          type: RuntimeDefault
      containers:
        - name: redis
          image: redis:7.2-bookworm
          imagePullPolicy: IfNotPresent
          args:
            - redis-server
            - --save
            - ""
            - --appendonly
            - "no"
            - --maxmemory
            - 96mb
            - --maxmemory-policy
            - allkeys-lru
          ports:
            - name: redis
              containerPort: 6379
              protocol: TCP
          resources:
            requests:
              cpu: 100m
              memory: 128Mi
            limits:
              cpu: "1"
              memory: 160Mi
          readinessProbe:
            exec:
              command: ["redis-cli", "ping"]
            periodSeconds: 5
            timeoutSeconds: 1
          livenessProbe:
            tcpSocket:
              port: redis
            periodSeconds: 10
            timeoutSeconds: 2
          securityContext:
            allowPrivilegeEscalation: false
            readOnlyRootFilesystem: true
            privileged: false
            capabilities:
              drop: ["ALL"]
          volumeMounts:
            # The image's working directory; nothing is written there without persistence.
            - name: data
              mountPath: /data
      volumes:
        - name: data
          emptyDir:
            sizeLimit: 16Mi
---
apiVersion: v1
kind: Service
metadata:
  name: head-impact-redis
  labels:
    app.kubernetes.io/name: head-impact
    app.kubernetes.io/component: cache
spec:
  type: ClusterIP
  selector:
    app.kubernetes.io/name: head-impact
    app.kubernetes.io/component: cache
  ports:
    - name: redis
      port: 6379
      targetPort: redis
      protocol: TCP
