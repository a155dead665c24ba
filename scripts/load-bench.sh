#!/usr/bin/env bash
# Load benchmark of the service on loopback, bounded in time (about 3 x SECONDS + build).
#
#   scripts/load-bench.sh [SECONDS] [CONNECTIONS]      (defaults: 10 s per scenario, 32)
#
# Builds the release binary and the load generator (examples/load_bench.rs), starts the
# server on a free loopback port with an empty cache, and reports requests/s and p50/p99
# latency for:
#   health    GET /health
#   cached    POST /impact with one body (every request after the first is a cache hit)
#   distinct  POST /impact with a new parameter set per request (cache misses: one solve each)
# then the ratios to /health (targets: cached >= 0.70, distinct >= 0.30).
# The same closed-loop generator drives all three, so the ratios compare like with like.
# If `oha` is on PATH (cargo install oha --locked), it also measures health and cached.
set -euo pipefail
cd "$(dirname "$0")/.."
seconds=${1:-10}
connections=${2:-32}
target=${CARGO_TARGET_DIR:-target}

cargo build --release --quiet --bin head-impact --example load_bench
server_bin="$target/release/head-impact"
bench_bin="$target/release/examples/load_bench"

source scripts/lib/server.sh
trap stop_server EXIT
start_server -

echo "# head-impact load benchmark: $connections connections, ${seconds} s per scenario, $(nproc) CPU cores"
echo
echo "| scenario | requests/s | p50 (ms) | p99 (ms) | errors |"
echo "|---|---:|---:|---:|---:|"
rows=()
for scenario in health cached distinct; do
  row=$("$bench_bin" "$url" "$scenario" "$seconds" "$connections")
  rows+=("$row")
  echo "$row"
done
rate() { echo "$1" | awk -F'|' '{gsub(/ /,"",$3); print $3}'; }
h=$(rate "${rows[0]}"); c=$(rate "${rows[1]}"); d=$(rate "${rows[2]}")
echo
awk -v h="$h" -v c="$c" -v d="$d" 'BEGIN {
  printf "cached / health   = %.2f (target >= 0.70) %s\n", c/h, (c/h >= 0.70 ? "ok" : "MISSED");
  printf "distinct / health = %.2f (target >= 0.30) %s\n", d/h, (d/h >= 0.30 ? "ok" : "MISSED");
}'

if command -v oha >/dev/null 2>&1; then
  echo
  echo "oha cross-check (health, cached):"
  oha -z "${seconds}s" -c "$connections" --no-tui "$url/health" | grep -E "Requests/sec|50.00%|99.00%"
  body=$(python3 -c 'import json; print(json.dumps(json.load(open("tests/data/impact_cases.json"))["cases"][0]["request"]))')
  oha -z "${seconds}s" -c "$connections" --no-tui -m POST -H "content-type: application/json" \
    -d "$body" "$url/impact" | grep -E "Requests/sec|50.00%|99.00%"
fi
