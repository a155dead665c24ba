#!/usr/bin/env bash
# Contract fuzzing: schemathesis against the running server's own /openapi.json.
#
#   scripts/contract-fuzz.sh [EXTRA SCHEMATHESIS ARGS...]
#
# Installs schemathesis (pinned) into a private venv, builds the release binary, starts
# `head-impact serve` on a free loopback port, waits for /health, then runs every
# schemathesis check (all of them, set in scripts/schemathesis.toml: server errors, status-code, content-type, response-header
# and response-schema conformance, negative-data rejection, positive-data acceptance, ...)
# on every operation of the document with 300 generated examples per operation, in both
# positive and negative mode, with a fixed seed. Per-operation exceptions (each with its
# reason) are in scripts/schemathesis.toml. Stops the server and exits non-zero on any failure.
# Bounded in time: the schemathesis run is killed after FUZZ_TIMEOUT seconds (default 1500). The
# bound guards against a hang, not against a slow machine: with POST /fit the run took 347 s in
# a clean-clone CI run and 724 s beside other work on this machine (2026-12-16).
set -euo pipefail
cd "$(dirname "$0")/.."

version=4.32.5
seed=${FUZZ_SEED:-20261213}
examples=${FUZZ_EXAMPLES:-300}
limit=${FUZZ_TIMEOUT:-1500}
target=${CARGO_TARGET_DIR:-target}

venv="${TMPDIR:-/tmp}/head-impact-schemathesis-venv"
if [ "$("$venv/bin/st" --version 2>/dev/null)" != "st, version $version" ]; then
  rm -rf "$venv"
  python3 -m venv "$venv"
  "$venv/bin/pip" install --quiet --disable-pip-version-check "schemathesis==$version"
fi

cargo build --release --quiet --bin head-impact
server_bin="$target/release/head-impact"

log="${TMPDIR:-/tmp}/head-impact-contract-fuzz-server.log"
source scripts/lib/server.sh
trap stop_server EXIT
# Default limits throughout: the fuzzer must meet the service as it is deployed.
start_server "$log"

start=$(date +%s)
status=0
# The serializer of application/x-ndjson request bodies (scripts/schemathesis_hooks.py).
PYTHONPATH="$PWD/scripts${PYTHONPATH:+:$PYTHONPATH}" SCHEMATHESIS_HOOKS=schemathesis_hooks \
  timeout --signal=INT --kill-after=10 "$limit" \
  "$venv/bin/st" --config-file scripts/schemathesis.toml run "$url/openapi.json" \
  --mode all \
  --max-examples "$examples" \
  --seed "$seed" \
  --generation-database none \
  --request-timeout 10 \
  --workers 1 \
  --no-color \
  "$@" || status=$?
elapsed=$(($(date +%s) - start))

if ! kill -0 "$server" 2>/dev/null; then
  echo "contract-fuzz: the server died during the run; its log ($log):" >&2
  tail -20 "$log" >&2
  status=1
fi
if [ "$status" -eq 124 ]; then
  echo "contract-fuzz: schemathesis did not finish within $limit s" >&2
fi
if server_logged_errors "$log" contract-fuzz; then
  status=1
fi
echo "contract-fuzz: schemathesis $version, seed $seed, $examples examples per operation, ${elapsed} s, exit $status"
exit "$status"
