#!/usr/bin/env bash
# The speed figures of parameter studies (docs/performance.md#studies), in one run on this
# machine: the criterion bench `study` (the in-process reference and the engine's study), then
# `head-impact study` of the same 20,000 rows (RUNS runs, each a fresh process: start-up,
# parsing, the cache and the writing included), POST /impact/study (a fresh server each run), the Python module and Dask
# (benches/study/python_bench.py, in the venv of scripts/python-test.sh). Prints medians and the
# rates as ratios of the reference's.
#
#   benches/study/run.sh [RUNS]
set -euo pipefail
cd "$(dirname "$0")/../.."
runs=${1:-5}
venv="${TMPDIR:-/tmp}/head-impact-python/test-venv"
if [ ! -x "$venv/bin/python" ]; then
  echo "study bench: no $venv; run scripts/python-test.sh first" >&2
  exit 1
fi
cargo build --release --quiet --bin head-impact
cargo bench --quiet --bench study -- --noplot 2>&1 | grep -E "^study/|time:|thrpt:" || true
median() { sort -g | awk '{a[NR] = $1} END {print (NR % 2) ? a[(NR + 1) / 2] : (a[NR / 2] + a[NR / 2 + 1]) / 2}'; }
cli_times=()
for _ in $(seq "$runs"); do
  start=$(date +%s.%N)
  target/release/head-impact study target/study-20000.csv --base target/study-base.json -o /dev/null
  end=$(date +%s.%N)
  cli_times+=("$(echo "$end - $start" | bc -l)")
done
cli=$(printf '%s\n' "${cli_times[@]}" | median)
# POST /impact/study of the same table, a fresh server each run (no cache hits).
port=$(python3 -c 'import socket; s = socket.socket(); s.bind(("127.0.0.1", 0)); print(s.getsockname()[1])')
http_times=()
for _ in $(seq "$runs"); do
  HEAD_IMPACT_SERVER__BIND="127.0.0.1:$port" target/release/head-impact serve >/dev/null 2>&1 &
  server=$!
  until curl -sf "http://127.0.0.1:$port/health" >/dev/null; do sleep 0.1; done
  start=$(date +%s.%N)
  curl -sf -o /dev/null "http://127.0.0.1:$port/impact/study" -H 'content-type: text/csv' \
    --data-binary @target/study-20000.csv --url-query base@target/study-base.json
  end=$(date +%s.%N)
  kill "$server"; wait "$server" 2>/dev/null || true
  http_times+=("$(echo "$end - $start" | bc -l)")
done
http=$(printf '%s\n' "${http_times[@]}" | median)
python=$("$venv/bin/python" benches/study/python_bench.py "$runs")
estimate() { python3 -c "import json,sys; print(json.load(open(sys.argv[1]))['median']['point_estimate'] / 1e9)" "target/criterion/study/$1/new/estimates.json"; }
reference=$(estimate reference)
engine=$(estimate engine)
python3 - "$reference" "$engine" "$cli" "$python" "${cli_times[*]}" "$http" <<'PY'
import json, sys
reference, engine, cli = (float(x) for x in sys.argv[1:4])
py = json.loads(sys.argv[4])
http = float(sys.argv[6])
rows = py["rows"]
rate = lambda seconds: rows / seconds
print(f"rows: {rows}; CLI runs (s): {sys.argv[5]}")
print("| what | median (s) | rows/s | rate / reference |")
print("|---|---|---|---|")
for name, seconds in [
    ("study/reference (criterion, in process, every core)", reference),
    ("study/engine (criterion, CSV through the engine)", engine),
    ("head-impact study (fresh process)", cli),
    ("POST /impact/study (curl, fresh server)", http),
    ("head_impact.study (Python, one process)", py["python"]),
    ("Dask LocalCluster, 1 worker process on 1 core", py["dask_1"]),
    ("Dask LocalCluster, 2 worker processes on 1 core each", py["dask_2"]),
]:
    print(f"| {name} | {seconds:.3f} | {rate(seconds):.0f} | {reference / seconds:.2f} |")
print(f"Dask, 2 workers against 1: {py['dask_1'] / py['dask_2']:.2f}")
PY
