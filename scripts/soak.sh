#!/usr/bin/env bash
# Mixed load on loopback with the server's memory watched, bounded in time (SECONDS + build).
#
#   scripts/soak.sh [SECONDS] [CONNECTIONS] [CACHE_MIB] [OVERHEAD_MIB]
#                    (defaults: 60 s, 64 connections, a 64 MiB cache, 64 MiB overhead)
#
# Builds the release binary and the generator (examples/mixed_load.rs), starts the server on a
# free port with cache.max_bytes = CACHE_MIB, drives the mix (cached, distinct, 16384-sample,
# invalid, malformed, batch, sweep, health) and prints the answers by status, latency
# percentiles and the server's resident memory. Fails (exit 1) on any 5xx other than 503, any
# connection error, any unexpected status, or a peak RSS above CACHE_MIB + OVERHEAD_MIB.
set -euo pipefail
cd "$(dirname "$0")/.."
seconds=${1:-60}
connections=${2:-64}
cache_mib=${3:-64}
overhead_mib=${4:-64}
target=${CARGO_TARGET_DIR:-target}

cargo build --release --quiet --bin head-impact --example mixed_load
server_bin="$target/release/head-impact"

source scripts/lib/server.sh
trap stop_server EXIT
start_server - HEAD_IMPACT_CACHE__MAX_BYTES=$((cache_mib * 1024 * 1024))

echo "# head-impact soak: $connections connections, ${seconds} s, cache budget ${cache_mib} MiB, $(nproc) CPU cores"
echo
status=0
"$target/release/examples/mixed_load" "$url" "$seconds" "$connections" "$server" \
  2> >(tee "${TMPDIR:-/tmp}/head-impact-soak.err" >&2) || status=$?
sleep 0.2
# python3 rather than curl: it is on every machine of this kind, curl is not promised.
metrics=$(python3 -c "import urllib.request; print(urllib.request.urlopen('$url/metrics', timeout=10).read().decode())")
cache_bytes=$(echo "$metrics" | awk '/^head_impact_cache_weighted_bytes /{print $2}')
entries=$(echo "$metrics" | awk '/^head_impact_cache_entries /{print $2}')
echo "| cache held at end | $((cache_bytes / 1024 / 1024)) MiB in $entries entries (budget ${cache_mib} MiB) |"
peak_kb=$(sed -n 's/^peak_rss_kb=//p' "${TMPDIR:-/tmp}/head-impact-soak.err")
limit_kb=$(( (cache_mib + overhead_mib) * 1024 ))
echo
if [ -n "$peak_kb" ] && [ "$peak_kb" -le "$limit_kb" ]; then
  echo "peak RSS $((peak_kb / 1024)) MiB <= cache budget ${cache_mib} MiB + overhead ${overhead_mib} MiB: ok"
else
  echo "peak RSS ${peak_kb:-?} kB > cache budget ${cache_mib} MiB + overhead ${overhead_mib} MiB: FAILED"
  status=1
fi
exit "$status"
