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
#   batch     POST /impact/batch with 400 distinct items a request
# then the ratios to /health, and the server's own CPU time (utime + stime of its process,
# from /proc/PID/stat) per uncached request and per batch item, against the median time of
# the same computation in-process (`inprocess`: service::impact, no HTTP/JSON), timed on one
# thread (the issue's measure) and on one thread a core at once (every core busy, as inside
# the loaded server; on this shared VM busy cores slow each other's solves by 1.0 to 1.5x),
# as ratios and as the absolute CPU beyond the computation.
# The same closed-loop generator drives all three, so the ratios compare like with like.
# If `oha` is on PATH (cargo install oha --locked), it also measures health and cached.
set -euo pipefail
cd "$(dirname "$0")/.."
seconds=${1:-10}
connections=${2:-32}
target=${CARGO_TARGET_DIR:-target}

cargo build --release --quiet --bin head-impact --example load_bench
# SERVER_BIN: another build of the server to measure with the same generator (e.g. an older
# commit's binary, for ratios between builds in one run).
server_bin="${SERVER_BIN:-$target/release/head-impact}"
bench_bin="$target/release/examples/load_bench"

source scripts/lib/server.sh
trap stop_server EXIT
start_server -

echo "# head-impact load benchmark: $connections connections, ${seconds} s per scenario, $(nproc) CPU cores"
echo
echo "| scenario | requests/s | p50 (ms) | p99 (ms) | errors |"
echo "|---|---:|---:|---:|---:|"
# CPU seconds (user + system) the server process has used so far.
server_cpu() {
  awk -v tick="$(getconf CLK_TCK)" '{sub(/^.*\) /, ""); print ($12 + $13) / tick}' "/proc/$server/stat"
}
rows=()
declare -A cpu_per
for scenario in health cached distinct batch; do
  before=$(server_cpu)
  out=$("$bench_bin" "$url" "$scenario" "$seconds" "$connections")
  after=$(server_cpu)
  row=$(head -1 <<<"$out")
  completed=$(awk '/^completed/ {print $2}' <<<"$out")
  cpu_per[$scenario]=$(awk -v a="$after" -v b="$before" -v n="$completed" 'BEGIN {printf "%.1f", (a - b) / n * 1e6}')
  rows+=("$row")
  echo "$row"
done
inprocess=$("$bench_bin" "$url" inprocess "$seconds" 1 | head -1)
echo "$inprocess"
inprocess_busy=$("$bench_bin" "$url" inprocess "$seconds" "$(nproc)" | head -1)
echo "${inprocess_busy/inprocess/inprocess, $(nproc) threads}"
rate() { echo "$1" | awk -F'|' '{gsub(/ /,"",$3); print $3}'; }
h=$(rate "${rows[0]}"); c=$(rate "${rows[1]}"); d=$(rate "${rows[2]}")
echo
awk -v h="$h" -v c="$c" -v d="$d" 'BEGIN {
  printf "cached / health   = %.2f (target >= 0.70) %s\n", c/h, (c/h >= 0.70 ? "ok" : "MISSED");
  # The 0.30 the service issue asked for here contradicted itself on two cores; issue 13
  # replaced it with the CPU against the computation, printed below.
  printf "distinct / health = %.2f (no target: see the CPU per request below)\n", d/h;
}'
p50_us=$(echo "$inprocess" | awk -F'|' '{gsub(/ /,"",$4); print $4 * 1000}')
busy_us=$(echo "$inprocess_busy" | awk -F'|' '{gsub(/ /,"",$4); print $4 * 1000}')
echo
awk -v d="${cpu_per[distinct]}" -v b="${cpu_per[batch]}" -v p="$p50_us" -v q="$busy_us" 'BEGIN {
  printf "server CPU per uncached POST /impact = %.1f us = %.2f x in-process impact (%.1f us median, one thread; target <= 1.5), %.2f x with every core busy (%.1f us)\n", d, d/p, p, d/q, q;
  printf "server CPU per batch item            = %.1f us = %.2f x in-process impact (target <= 1.3), %.2f x with every core busy\n", b, b/p, b/q;
  # The cost beyond the computation as an absolute figure: a ratio to the computation rises
  # whenever the computation gets faster (docs/performance.md, "HTTP load").
  printf "server CPU beyond the in-process impact (one thread) = %.1f us per uncached POST /impact, %.1f us per batch item\n", d - p, b - p;
}'

if command -v oha >/dev/null 2>&1; then
  echo
  echo "oha cross-check (health, cached):"
  oha -z "${seconds}s" -c "$connections" --no-tui "$url/health" | grep -E "Requests/sec|50.00%|99.00%"
  body=$(python3 -c 'import json; print(json.dumps(json.load(open("tests/data/impact_cases.json"))["cases"][0]["request"]))')
  oha -z "${seconds}s" -c "$connections" --no-tui -m POST -H "content-type: application/json" \
    -d "$body" "$url/impact" | grep -E "Requests/sec|50.00%|99.00%"
fi
