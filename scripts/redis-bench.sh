#!/usr/bin/env bash
# Latency of the cache tiers on loopback: a memory hit, a Redis hit, a solve without Redis and
# a solve with Redis on (a Redis miss plus the background write), bounded in time (about
# 8 x SECONDS + build).
#
#   scripts/redis-bench.sh [SECONDS] [CONNECTIONS...]     (defaults: 5 s per row; 1 and 8)
#
# Starts its own redis-server (installed by scripts/redis-test.sh) on a free port with no
# persistence, and the release server with the closed-loop generator of scripts/load-bench.sh
# (examples/load_bench.rs):
#   memory hit   `cached` with the default memory cache (the body is remembered too: no parse)
#   redis hit    `cached` with cache.max_bytes = 0 and Redis on: every request is parsed,
#                looked up in memory (nothing) and answered from Redis (GET + JSON parse back)
#   solve        `distinct` without Redis
#   solve+redis  `distinct` with Redis on: the Redis miss, the solve, the spawned write
# and prints requests/s, p50 and p99 per row.
set -euo pipefail
cd "$(dirname "$0")/.."
seconds=${1:-5}
shift || true
connections=("$@")
[ ${#connections[@]} -gt 0 ] || connections=(1 8)
target=${CARGO_TARGET_DIR:-target}
tmp=${TMPDIR:-/tmp}

cargo build --release --quiet --bin head-impact --example load_bench
server_bin="$target/release/head-impact"
bench_bin="$target/release/examples/load_bench"

source scripts/lib/server.sh
redis_port=$(free_port)
redis_dir=$(mktemp -d "$tmp/head-impact-redis-bench.XXXXXX")
redis-server --port "$redis_port" --bind 127.0.0.1 --save '' --appendonly no --dir "$redis_dir" >/dev/null &
redis=$!
cleanup() {
  stop_server
  kill "$redis" 2>/dev/null || true
  wait "$redis" 2>/dev/null || true
  rm -rf "$redis_dir"
}
trap cleanup EXIT
for _ in $(seq 100); do
  [ "$(redis-cli -p "$redis_port" ping 2>/dev/null)" = PONG ] && break
  sleep 0.05
done
redis_url="redis://127.0.0.1:$redis_port/0"

echo "# head-impact cache tiers: ${seconds} s per row, $(nproc) CPU cores, $(redis-server --version | cut -d' ' -f3)"
echo
echo "| tier | connections | requests/s | p50 (ms) | p99 (ms) | errors |"
echo "|---|---:|---:|---:|---:|---:|"
row() {
  local name=$1 scenario=$2 c=$3
  shift 3
  start_server "$tmp/head-impact-redis-bench-server.log" "$@"
  "$bench_bin" "$url" "$scenario" "$seconds" "$c" | sed "s/^| $scenario |/| $name | $c |/"
  stop_server
  server=
  if server_logged_errors "$tmp/head-impact-redis-bench-server.log" redis-bench; then exit 1; fi
}
for c in "${connections[@]}"; do
  row "memory hit" cached "$c"
  redis-cli -p "$redis_port" flushall >/dev/null
  row "redis hit" cached "$c" HEAD_IMPACT_CACHE__REDIS_URL="$redis_url" HEAD_IMPACT_CACHE__MAX_BYTES=0
  row "solve" distinct "$c"
  row "solve+redis" distinct "$c" HEAD_IMPACT_CACHE__REDIS_URL="$redis_url"
done
