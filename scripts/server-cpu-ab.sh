#!/usr/bin/env bash
# The server's own CPU per uncached request, compared between server binaries in one run.
#
#   scripts/server-cpu-ab.sh [ROUNDS] [SECONDS] BINARY...     (defaults: 6 rounds of 4 s)
#
# Each round starts every BINARY in turn (`BINARY serve`, empty cache, a free loopback port),
# drives it with the load generator (examples/load_bench.rs, built here) at 32 connections,
# `distinct` (one POST /impact solve each) then `batch` (400 distinct items a request), and
# reads the server's utime + stime from /proc/PID/stat around each. The binaries alternate
# within every round, so a shared machine's drift falls on all of them alike; the medians over
# the rounds are printed with the in-process time of the same computation (`inprocess`) taken
# before and after. Build the binaries to compare first, e.g. a `git worktree` of the older
# commit with its own CARGO_TARGET_DIR.
set -euo pipefail
cd "$(dirname "$0")/.."
rounds=6
seconds=4
if [[ ${1:-} =~ ^[0-9]+$ ]]; then rounds=$1; shift; fi
if [[ ${1:-} =~ ^[0-9]+$ ]]; then seconds=$1; shift; fi
(($# > 0)) || { echo "usage: $0 [ROUNDS] [SECONDS] BINARY..." >&2; exit 2; }
target=${CARGO_TARGET_DIR:-target}
cargo build --release --quiet --example load_bench
bench="$target/release/examples/load_bench"

cpu_seconds() {
  awk -v tick="$(getconf CLK_TCK)" '{sub(/^.*\) /, ""); print ($12 + $13) / tick}' "/proc/$1/stat"
}
free_port() {
  python3 -c 'import socket; s = socket.socket(); s.bind(("127.0.0.1", 0)); print(s.getsockname()[1])'
}
# Server CPU (us) per completed request of SCENARIO against the server PID at URL.
per_request() {
  local pid=$1 url=$2 scenario=$3 before after out completed
  before=$(cpu_seconds "$pid")
  out=$("$bench" "$url" "$scenario" "$seconds" 32)
  after=$(cpu_seconds "$pid")
  completed=$(awk '/^completed/ {print $2}' <<<"$out")
  awk -v a="$after" -v b="$before" -v n="$completed" 'BEGIN {printf "%.1f", (a - b) / n * 1e6}'
}

results=$(mktemp)
trap 'rm -f "$results"' EXIT
echo "in-process before: $("$bench" - inprocess "$seconds" 1 | head -1)"
for round in $(seq "$rounds"); do
  for binary in "$@"; do
    port=$(free_port)
    HEAD_IMPACT_SERVER__BIND="127.0.0.1:$port" HEAD_IMPACT_LOG__LEVEL=warn "$binary" serve \
      >/dev/null 2>&1 &
    pid=$!
    url="http://127.0.0.1:$port"
    for _ in $(seq 100); do
      curl -fsS "$url/health" >/dev/null 2>&1 && break
      sleep 0.05
    done
    distinct=$(per_request "$pid" "$url" distinct)
    batch=$(per_request "$pid" "$url" batch)
    kill "$pid"
    wait "$pid" 2>/dev/null || true
    echo "round $round $binary: $distinct us per uncached POST /impact, $batch us per batch item"
    echo "$binary $distinct $batch" >>"$results"
  done
done
echo "in-process after: $("$bench" - inprocess "$seconds" 1 | head -1)"
echo
echo "| server binary | CPU per uncached POST /impact (us, median) | per batch item (us, median) |"
echo "|---|---:|---:|"
python3 - "$results" "$@" <<'EOF'
import statistics, sys
rows = [line.split() for line in open(sys.argv[1])]
for binary in sys.argv[2:]:
    mine = [r for r in rows if r[0] == binary]
    d = statistics.median(float(r[1]) for r in mine)
    b = statistics.median(float(r[2]) for r in mine)
    print(f"| `{binary}` | {d:.0f} | {b:.0f} |")
EOF
