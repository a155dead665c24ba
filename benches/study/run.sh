#!/usr/bin/env bash
# The speed figures of parameter studies (docs/performance.md#studies), in one run on this
# machine: the criterion bench `study` (the in-process reference and the engine's study), then
# `head-impact study` of the same 20,000 rows (RUNS runs, each a fresh process: start-up,
# parsing, the cache and the writing included), the Python module and Dask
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
python=$("$venv/bin/python" benches/study/python_bench.py "$runs")
estimate() { python3 -c "import json,sys; print(json.load(open(sys.argv[1]))['median']['point_estimate'] / 1e9)" "target/criterion/study/$1/new/estimates.json"; }
reference=$(estimate reference)
engine=$(estimate engine)
python3 - "$reference" "$engine" "$cli" "$python" "${cli_times[*]}" <<'PY'
import json, sys
reference, engine, cli = (float(x) for x in sys.argv[1:4])
py = json.loads(sys.argv[4])
rows = py["rows"]
rate = lambda seconds: rows / seconds
print(f"rows: {rows}; CLI runs (s): {sys.argv[5]}")
print("| what | median (s) | rows/s | rate / reference |")
print("|---|---|---|---|")
for name, seconds in [
    ("study/reference (criterion, in process, every core)", reference),
    ("study/engine (criterion, CSV through the engine)", engine),
    ("head-impact study (fresh process)", cli),
    ("head_impact.study (Python, one process)", py["python"]),
    ("Dask LocalCluster, 1 worker process on 1 core", py["dask_1"]),
    ("Dask LocalCluster, 2 worker processes on 1 core each", py["dask_2"]),
]:
    print(f"| {name} | {seconds:.3f} | {rate(seconds):.0f} | {reference / seconds:.2f} |")
print(f"Dask, 2 workers against 1: {py['dask_1'] / py['dask_2']:.2f}")
PY
