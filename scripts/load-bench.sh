#!/usr/bin/env bash
# Load benchmark of the service on loopback, bounded in time (about 11 x SECONDS + build).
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
# each of the last three also as `-summary` (the same requests with "history": false); then
# the cached rates against /health, and the server's own CPU time (utime + stime of its
# process, from /proc/PID/stat) per uncached request and per batch item, against the median
# time of the same computation in-process (`inprocess`, `inprocess-summary`: service::impact,
# no HTTP/JSON), timed on one thread (the issue's measure) and on one thread a core at once
# (every core busy, as inside the loaded server), as ratios and as the CPU beyond it.
# The same closed-loop generator drives every scenario, so the ratios compare like with like.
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
declare -A cpu_per rate_of
# Column N (1-based, after the leading "|") of a Markdown table row.
cell() { awk -F'|' -v n="$1" '{gsub(/ /, "", $(n + 1)); print $(n + 1)}' <<<"$2"; }
for scenario in health cached cached-summary distinct distinct-summary batch batch-summary; do
  before=$(server_cpu)
  out=$("$bench_bin" "$url" "$scenario" "$seconds" "$connections")
  after=$(server_cpu)
  row=$(head -1 <<<"$out")
  completed=$(awk '/^completed/ {print $2}' <<<"$out")
  cpu_per[$scenario]=$(awk -v a="$after" -v b="$before" -v n="$completed" 'BEGIN {printf "%.1f", (a - b) / n * 1e6}')
  rate_of[$scenario]=$(cell 2 "$row")
  echo "$row"
done
# The in-process computation's median time (us) per request: one thread, then one a core.
declare -A alone busy
for kind in inprocess inprocess-summary; do
  row=$("$bench_bin" "$url" "$kind" "$seconds" 1 | head -1)
  echo "$row"
  alone[$kind]=$(awk -v ms="$(cell 3 "$row")" 'BEGIN {print ms * 1000}')
  row=$("$bench_bin" "$url" "$kind" "$seconds" "$(nproc)" | head -1)
  echo "${row/$kind/$kind, $(nproc) threads}"
  busy[$kind]=$(awk -v ms="$(cell 3 "$row")" 'BEGIN {print ms * 1000}')
done
echo
awk -v h="${rate_of[health]}" -v c="${rate_of[cached]}" -v s="${rate_of[cached-summary]}" 'BEGIN {
  printf "cached / health         = %.2f (target >= 0.80) %s\n", c/h, (c/h >= 0.80 ? "ok" : "MISSED");
  printf "cached summary / health = %.2f (target >= 0.90) %s\n", s/h, (s/h >= 0.90 ? "ok" : "MISSED");
}'
echo "server CPU per request: health ${cpu_per[health]} us, cached ${cpu_per[cached]} us, cached summary ${cpu_per[cached-summary]} us"
echo
# Server CPU per request or item against the in-process computation of the same answer, and
# the CPU beyond it (a ratio to the computation rises whenever the computation gets faster).
# The full answers' targets (issue 13's) are shown as before, unjudged; the summary answers'
# (issue 32's) are judged.
cpu_line() {
  awk -v name="$1" -v d="${cpu_per[$2]}" -v p="${alone[$3]}" -v q="${busy[$3]}" -v t="$4" -v judged="${5:-}" 'BEGIN {
    verdict = (judged == "" ? "" : (d / p <= t ? " ok" : " MISSED"));
    printf "server CPU per %-28s = %6.1f us = %.2f x in-process (%.1f us, one thread; target <= %s)%s, %.2f x with every core busy (%.1f us); %.1f us beyond it\n", name, d, d/p, p, t, verdict, d/q, q, d - p;
  }'
}
cpu_line "uncached POST /impact" distinct inprocess 1.5
cpu_line "batch item" batch inprocess 1.3
cpu_line "uncached summary POST /impact" distinct-summary inprocess-summary 2.0 judged
cpu_line "summary batch item" batch-summary inprocess-summary 1.3 judged

if command -v oha >/dev/null 2>&1; then
  echo
  echo "oha cross-check (health, cached):"
  oha -z "${seconds}s" -c "$connections" --no-tui "$url/health" | grep -E "Requests/sec|50.00%|99.00%"
  body=$(python3 -c 'import json; print(json.dumps(json.load(open("tests/data/impact_cases.json"))["cases"][0]["request"]))')
  oha -z "${seconds}s" -c "$connections" --no-tui -m POST -H "content-type: application/json" \
    -d "$body" "$url/impact" | grep -E "Requests/sec|50.00%|99.00%"
fi
