#!/usr/bin/env bash
# `head-impact batch` against the HTTP streamed batch, same scenarios, same run.
#
#   scripts/batch-bench.sh [LINES] [ROUNDS]      (defaults: 20000 distinct scenarios, 3 rounds)
#
# Writes LINES distinct /impact requests (reference case 0 with distinct impactor velocities,
# the default 256-sample output) as ndjson, then, ROUNDS times in turn:
#   cli   `head-impact batch FILE > /dev/null`;
#   http  a fresh `head-impact serve` (empty cache) and `curl --data-binary @FILE` to
#         POST /impact/batch/ndjson with Content-Type application/x-ndjson, answer to a file.
# Both use every core and start with an empty cache. Every run must answer LINES lines.
# Prints the median scenarios/s of each and their ratio.
set -euo pipefail
cd "$(dirname "$0")/.."
lines=${1:-20000}
rounds=${2:-3}
target=${CARGO_TARGET_DIR:-target}
cargo build --release --quiet --bin head-impact
server_bin="$target/release/head-impact"
source scripts/lib/server.sh
work=$(mktemp -d)
trap 'stop_server; rm -rf "$work"' EXIT

python3 - "$lines" "$work/requests.ndjson" <<'PY'
import json, sys
count, path = int(sys.argv[1]), sys.argv[2]
request = json.load(open("tests/data/impact_cases.json"))["cases"][0]["request"]
with open(path, "w") as out:
    for i in range(count):
        request["impactor"]["velocity"] = 3.0 + i * 1e-6
        out.write(json.dumps(request) + "\n")
PY

now() { date +%s.%N; }
check() { # FILE NAME: every line answered, no problem line
  local answered problems
  answered=$(wc -l <"$1")
  problems=$(grep -c '"problem"' "$1" || true)
  if [ "$answered" -ne "$lines" ] || [ "$problems" -ne 0 ]; then
    echo "batch-bench: $2 answered $answered lines ($problems problems) of $lines" >&2
    exit 1
  fi
}
cli=(); http=()
for round in $(seq "$rounds"); do
  start=$(now)
  "$server_bin" batch "$work/requests.ndjson" >"$work/cli.ndjson"
  cli+=("$(echo "$lines / ($(now) - $start)" | bc -l)")
  check "$work/cli.ndjson" cli

  start_server "$work/server.log"
  start=$(now)
  curl -sS --fail -H 'content-type: application/x-ndjson' --data-binary @"$work/requests.ndjson" \
    "$url/impact/batch/ndjson" >"$work/http.ndjson"
  http+=("$(echo "$lines / ($(now) - $start)" | bc -l)")
  stop_server
  server=
  check "$work/http.ndjson" http
  echo "round $round: cli ${cli[-1]%.*}/s, http ${http[-1]%.*}/s" >&2
done
median() { printf '%s\n' "$@" | sort -g | awk '{a[NR]=$1} END {print (NR%2 ? a[(NR+1)/2] : (a[NR/2]+a[NR/2+1])/2)}'; }
c=$(median "${cli[@]}"); h=$(median "${http[@]}")
echo "# head-impact batch vs POST /impact/batch/ndjson: $lines distinct scenarios, $rounds rounds, $(nproc) CPU cores"
echo
echo "| path | scenarios/s (median) |"
echo "|---|---:|"
printf '| `head-impact batch FILE` | %.0f |\n' "$c"
printf '| HTTP, ndjson streamed in (curl) | %.0f |\n' "$h"
printf '\ncli / http = %.2f\n' "$(echo "$c / $h" | bc -l)"
