# Two head-impact replicas and Redis for their shared answer cache, on one host:
#   docker compose -p head-impact -f deploy/compose.yaml up -d --build
#   curl -s http://127.0.0.1:8081/health; curl -s http://127.0.0.1:8082/health
#   docker compose -p head-impact -f deploy/compose.yaml down    # waits up to stop_grace_period (35 s) each
#
# Two named services rather than `deploy.replicas: 2`: replicas of one service cannot publish the
# same host port, and Compose balances nothing itself; with one port each, a proxy in front (or
# the client) picks a replica, and either can be stopped or rebuilt alone. The ports are bound to
# loopback: put a TLS proxy in front to serve beyond the host.
#
# The same settings as deploy/k8s/deployment.yaml (its header explains the sizing): a 64 MiB
# cache, 32 MiB of answer memory, 192 MiB of memory, streamed answers spooled to the image's
# /spool volume (an anonymous volume of each container, on disk), read-only root, no capabilities, uid 10001, and a stop grace above
# the 30 s request timeout (Docker's default of 10 s would cut a long request: `docker stop -t
# 35` by hand). scripts/check-manifests.sh validates this file.
x-head-impact: &head-impact
  build:
    context: ..
    dockerfile: Dockerfile
  image: head-impact:0.2.0
  command: ["serve"]
  environment:
    HEAD_IMPACT_SERVER__BIND: "0.0.0.0:8080"
    HEAD_IMPACT_SERVER__REQUEST_TIMEOUT_MS: "30000"
    HEAD_IMPACT_CACHE__MAX_BYTES: "67108864"
    HEAD_IMPACT_CACHE__REDIS_URL: "redis://head-impact-redis:6379"
    HEAD_IMPACT_LOG__FORMAT: "json"
    HEAD_IMPACT_SERVER__ANSWER_MEMORY_BYTES: "33554432"
    HEAD_IMPACT_LIMITS__MAX_ANSWER_BYTES: "16777216"
    HEAD_IMPACT_SERVER__SPOOL_MAX_BYTES: "268435456"
  user: "10001:10001"
  read_only: true
  cap_drop: [ALL]
  security_opt: ["no-new-privileges:true"]
  mem_limit: 192m
  mem_reservation: 128m
  cpus: 2
  stop_signal: SIGTERM
  stop_grace_period: 35s
  healthcheck:
    test: ["CMD", "head-impact", "health-check"]
    interval: 10s
    timeout: 5s
    start_period: 5s
    retries: 3
  depends_on:
    head-impact-redis:
      condition: service_healthy
  restart: unless-stopped

services:
  head-impact-1:
    <<: *head-impact
    ports: ["127.0.0.1:8081:8080"]

  head-impact-2:
    <<: *head-impact
    ports: ["127.0.0.1:8082:8080"]

  # A cache, so no persistence (no snapshots, no append-only file); /data is a tmpfs.
  head-impact-redis:
    image: redis:7.2-bookworm
    command: ["redis-server", "--save", "", "--appendonly", "no",
              "--maxmemory", "96mb", "--maxmemory-policy", "allkeys-lru"]
    user: "999:999"
    read_only: true
    cap_drop: [ALL]
    security_opt: ["no-new-privileges:true"]
    tmpfs: ["/data:size=16m,uid=999,gid=999"]
    mem_limit: 160m
    healthcheck:
      test: ["CMD", "redis-cli", "ping"]
      interval: 5s
      timeout: 2s
      retries: 5
    restart: unless-stopped
