# head-impact: two replicas behind the Service in service.yaml, scaled on CPU by hpa.yaml, sharing
# the answer cache through Redis (redis.yaml).
#
# Sizing (figures in docs/hardening.md, "Memory under mixed load"): 60 s of mixed load at 64
# connections with a 64 MiB cache peaked at 116.7 MiB RSS, inside the soak's bound of cache
# budget + 64 MiB = 128 MiB (the same load with the cache off peaked at 37 MiB). So each pod gets
# cache.max_bytes = 64 MiB, requests the bound (128 Mi) and is limited to the bound + 64 MiB of
# headroom (192 Mi) for connections beyond 64 and large bodies (server.body_limit_bytes, 4 MiB).
# Answers being built or queued get 32 MiB (server.answer_memory_bytes, limits.max_answer_bytes
# 16 MiB): the attacks of docs/hardening.md peak under cache + answer memory + 96 MiB = 192 MiB.
# Streamed answers a client does not read yet are spooled to /spool, an emptyDir on the node's
# disk (not memory: a tmpfs would count against the memory limit), at most 256 MiB a stream.
# CPU: an uncached solve costs the server about 0.29 ms of CPU (docs/performance.md), so one core
# answers about 3,400 distinct requests/s; the soak drove two cores. Request half a core (what
# the HorizontalPodAutoscaler's utilisation is measured against), limit two. solver.max_concurrent
# = 0 means one solver per core, and Rust counts the cores of the CPU limit (the cgroup quota).
#
# Stopping: Kubernetes runs the preStop hook, then sends SIGTERM; the server stops accepting and
# answers the requests in flight, each bounded by server.request_timeout_ms (30 s). The grace
# period must cover both: 5 s (preStop, while the endpoints controller and the proxies drop the
# pod, so no new request is routed to it) + 30 s (the longest request) + 5 s = 40 s.
apiVersion: apps/v1
kind: Deployment
metadata:
  name: head-impact
  labels:
    app.kubernetes.io/name: head-impact
    app.kubernetes.io/component: api
spec:
  replicas: 2
  selector:
    matchLabels:
      app.kubernetes.io/name: head-impact
      app.kubernetes.io/component: api
  strategy:
    type: RollingUpdate
    rollingUpdate:
      maxUnavailable: 0
      maxSurge: 1
  template:
    metadata:
      labels:
        app.kubernetes.io/name: head-impact
        app.kubernetes.io/component: api
    spec:
      # Service links would put HEAD_IMPACT_SERVICE_HOST, HEAD_IMPACT_REDIS_PORT and the like
      # into the environment (from the Services named head-impact and head-impact-redis); the
      # server reads every HEAD_IMPACT_* variable as configuration and refuses unknown ones.
      enableServiceLinks: false
      automountServiceAccountToken: false
      terminationGracePeriodSeconds: 40
      securityContext:
        runAsNonRoot: true
        runAsUser: 10001
        runAsGroup: 10001
        seccompProfile:
          type: RuntimeDefault
      containers:
        - name: head-impact
          image: head-impact:0.2.0
          imagePullPolicy: IfNotPresent
          args: ["serve"]
          ports:
            - name: http
              containerPort: 8080
              protocol: TCP
          env:
            - name: HEAD_IMPACT_SERVER__BIND
              value: "0.0.0.0:8080"
            # Keep below terminationGracePeriodSeconds minus the preStop sleep.
            - name: HEAD_IMPACT_SERVER__REQUEST_TIMEOUT_MS
              value: "30000"
            - name: HEAD_IMPACT_CACHE__MAX_BYTES
              value: "67108864"
            - name: HEAD_IMPACT_CACHE__REDIS_URL
              value: "redis://head-impact-redis:6379"
            - name: HEAD_IMPACT_LOG__FORMAT
              value: "json"
            - name: HEAD_IMPACT_SERVER__ANSWER_MEMORY_BYTES
              value: "33554432"
            - name: HEAD_IMPACT_LIMITS__MAX_ANSWER_BYTES
              value: "16777216"
            - name: HEAD_IMPACT_SERVER__SPOOL_DIR
              value: "/spool"
            - name: HEAD_IMPACT_SERVER__SPOOL_MAX_BYTES
              value: "268435456"
          volumeMounts:
            - name: spool
              mountPath: /spool
          resources:
            requests:
              cpu: 500m
              memory: 128Mi
            limits:
              cpu: "2"
              memory: 192Mi
          # GET /health answered within 7.4 ms while the server was full and shedding load
          # (docs/hardening.md), so a 1 s timeout leaves room for CPU throttling.
          readinessProbe:
            httpGet:
              path: /health
              port: http
            periodSeconds: 5
            timeoutSeconds: 1
            failureThreshold: 2
          livenessProbe:
            httpGet:
              path: /health
              port: http
            initialDelaySeconds: 5
            periodSeconds: 10
            timeoutSeconds: 2
            failureThreshold: 3
          lifecycle:
            preStop:
              exec:
                command: ["sleep", "5"]
          securityContext:
            allowPrivilegeEscalation: false
            readOnlyRootFilesystem: true
            privileged: false
            capabilities:
              drop: ["ALL"]
      volumes:
        - name: spool
          emptyDir:
            sizeLimit: 2Gi
