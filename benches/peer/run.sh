#!/usr/bin/env bash
# The peer benchmark: the same scenarios through a vectorised numpy fixed-Talbot inversion
# (benches/peer/talbot.py) and through the project, each pinned to one core.
#
#   benches/peer/run.sh [COUNT] [MODEL]   (COUNT distinct 256-sample scenarios, default 400;
#                                          MODEL shells, the default, or rigid)
#
# numpy is installed into a private venv (target/peer-venv). Prints a Markdown table:
# the numpy peer per history, the solver alone per history (examples/peer_cases.rs: poles,
# cut rule, summary, the 256 forces), and `head-impact batch` per scenario (the whole product
# path: ndjson parsing, validation, the solve, the severity block and the JSON answer), the
# median of 5 runs; then the ratios.
set -euo pipefail
cd "$(dirname "$0")/../.."
count=${1:-400}
model=${2:-shells}
work=$(mktemp -d "${TMPDIR:-/tmp}/head-impact-peer.XXXXXX")
trap 'rm -rf "$work"' EXIT
venv=target/peer-venv
if [ ! -x "$venv/bin/python" ]; then
    python3 -m venv "$venv"
fi
"$venv/bin/python" -c 'import numpy' 2>/dev/null || "$venv/bin/pip" install -q 'numpy>=1.26,<3'
cargo build --release -q --example peer_cases --bin head-impact
solver=$(taskset -c 0 target/release/examples/peer_cases "$count" "$work/cases.json" \
    "$work/batch.ndjson" "$model" | awk '/^solver_us_per_history/ {print $2}')
peer_out=$(taskset -c 0 "$venv/bin/python" benches/peer/talbot.py "$work/cases.json")
numpy=$(awk '/^numpy_us_per_history/ {print $2}' <<<"$peer_out")
deviation=$(awk '/^numpy_worst_deviation_of_peak/ {print $2}' <<<"$peer_out")
runs=()
for _ in 1 2 3 4 5; do
    start=$(date +%s%N)
    taskset -c 0 target/release/head-impact batch "$work/batch.ndjson" >"$work/answers.ndjson"
    end=$(date +%s%N)
    lines=$(wc -l <"$work/answers.ndjson")
    problems=$(grep -c '"problem"' "$work/answers.ndjson" || true)
    if [ "$lines" -ne "$count" ] || [ "$problems" -ne 0 ]; then
        echo "batch answered $lines lines with $problems problems, expected $count clean" >&2
        exit 1
    fi
    runs+=("$(awk -v ns=$((end - start)) -v n="$count" 'BEGIN {printf "%.2f", ns / 1e3 / n}')")
done
batch=$(printf '%s\n' "${runs[@]}" | sort -g | sed -n 3p)
echo "| path (one core, $count $model scenarios of 256 samples) | µs per history |"
echo "|---|---:|"
echo "| numpy fixed Talbot, 32 nodes (deviation from the solver: $deviation of the peak) | $numpy |"
echo "| solver alone (examples/peer_cases.rs) | $solver |"
echo "| \`head-impact batch\` (whole product path) | $batch |"
awk -v n="$numpy" -v s="$solver" -v b="$batch" \
    'BEGIN {printf "\nsolver / numpy: %.0fx faster; batch / numpy: %.0fx faster\n", n / s, n / b}'
