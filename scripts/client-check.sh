#!/usr/bin/env bash
# Generated clients of the served OpenAPI document, checked against the running server.
#
#   scripts/client-check.sh
#
# Builds and starts `head-impact serve` on a free loopback port, saves its GET /openapi.json, and
# then, each step bounded in time and timed:
#   lint        Redocly CLI `lint` with scripts/clients/redocly.yaml (the `recommended` rules):
#               any error fails, warnings are printed;
#   ts-generate openapi-typescript 7 writes the document's types (schema.ts);
#   ts-compile  scripts/clients/ts/check.ts (openapi-fetch with those types) must hold no type
#               cast, `any`, non-null assertion or @ts- comment, and compile with tsc --strict
#               (scripts/clients/ts/tsconfig.json);
#   ts-run      runs it against the server: POST /impact's peak_force against the first case of
#               tests/data/impact_cases.json (1e-12 relative) and its warnings holding
#               shock_stage_only; POST /impact/batch with a valid and an invalid item (one result,
#               one problem); POST /impact with "model": "rigid" and both bodies written as the
#               generated RigidBodyParameters (README's rigid example): peak_force and
#               contact_duration against the server's figures for it (1e-12 relative),
#               separation.restitution present, derived narrowed to RigidDerivedResponse;
#   py-generate openapi-python-client writes the package head_impact_client (no warnings allowed);
#   py-run      scripts/clients/py/check.py: no duplicate enum classes in it, and the same three
#               calls with its models (ModelName.RIGID, RigidBodyParameters, WarningCode).
# A step that fails does not stop the others (unless they need its output); the script exits 1
# if any failed, and prints a line per step with its time.
#
# Every tool is pinned and installed here, into private folders under ${TMPDIR:-/tmp} that are
# reused while their pins and the Node.js / Python versions are unchanged:
#   head-impact-clients-npm   npm ci of scripts/clients/package-lock.json (Redocly CLI,
#                             openapi-typescript, openapi-fetch, typescript, @types/node);
#   head-impact-clients-venv  pip install of scripts/clients/py/requirements.txt.
# Node.js and npm come from apt-get (Debian's nodejs and npm) only when missing.
#
# Environment: CLIENT_CHECK_TIMEOUT (seconds per step, default 120; installs get 5 times that),
# CLIENT_CHECK_SERVER_BIN (a built head-impact to use instead of `cargo build --release`),
# CLIENT_CHECK_DOC (a document file to lint and generate from instead of the served one, to try a
# candidate document against today's server), CLIENT_CHECK_KEEP (non-empty: keep the work folder
# with the document, the generated clients and the server's log).
set -euo pipefail
cd "$(dirname "$0")/.."

limit=${CLIENT_CHECK_TIMEOUT:-120}
install_limit=$((limit * 5))
target=${CARGO_TARGET_DIR:-target}
tmp=${TMPDIR:-/tmp}
clients=scripts/clients
cases=tests/data/impact_cases.json
npm_dir="$tmp/head-impact-clients-npm"
venv="$tmp/head-impact-clients-venv"
work=$(mktemp -d "$tmp/head-impact-client-check.XXXXXX")
server_log="$work/server.log"

# Redocly CLI: no usage telemetry, no check for a newer release (neither host is reachable here).
export REDOCLY_TELEMETRY=off REDOCLY_SUPPRESS_UPDATE_NOTICE=true
export npm_config_update_notifier=false npm_config_fund=false npm_config_audit=false

status=0
summary=()
failed_steps=()

# step NAME LIMIT COMMAND...: runs COMMAND under `timeout`, records its time and result.
step() {
  local name=$1 seconds=$2 rc=0 start end
  shift 2
  echo "client-check: -- $name"
  start=$EPOCHREALTIME
  timeout --kill-after=10 "$seconds" "$@" || rc=$?
  end=$EPOCHREALTIME
  local took
  took=$(python3 -c "print(f'{$end - $start:.1f}')")
  if [ "$rc" -eq 0 ]; then
    summary+=("$(printf '%-11s ok      %6s s' "$name" "$took")")
  else
    if [ "$rc" -eq 124 ]; then
      echo "client-check: $name did not finish within $seconds s" >&2
      summary+=("$(printf '%-11s TIMEOUT %6s s' "$name" "$took")")
    else
      summary+=("$(printf '%-11s FAILED  %6s s (exit %s)' "$name" "$took" "$rc")")
    fi
    failed_steps+=("$name")
    status=1
  fi
  return "$rc"
}

skip() {
  summary+=("$(printf '%-11s skipped (needs %s)' "$1" "$2")")
  status=1
}

source scripts/lib/server.sh
cleanup() {
  stop_server
  if [ -n "${CLIENT_CHECK_KEEP:-}" ]; then
    echo "client-check: kept $work"
  else
    rm -rf "$work"
  fi
}
trap cleanup EXIT

finish() {
  echo "client-check: summary"
  printf '  %s\n' "${summary[@]}"
  if [ "$status" -ne 0 ]; then
    echo "client-check: FAILED: ${failed_steps[*]:-}" >&2
  else
    echo "client-check: passed"
  fi
  exit "$status"
}

# --- Tools -----------------------------------------------------------------------------------
if ! command -v node >/dev/null || ! command -v npm >/dev/null; then
  echo "client-check: installing nodejs and npm"
  apt-get update -qq
  DEBIAN_FRONTEND=noninteractive apt-get install -y -qq nodejs npm >/dev/null
fi
# Redocly CLI 2 wants Node.js 20.19+ (or 22.12+).
if ! node -e 'const [a, b] = process.versions.node.split(".").map(Number); process.exit(a > 20 || (a === 20 && b >= 19) ? 0 : 1)'; then
  echo "client-check: Node.js $(node --version) is older than the 20.19 that Redocly CLI 2 needs" >&2
  exit 1
fi

install_npm_tools() {
  local stamp
  stamp="$(sha256sum "$clients/package-lock.json" | cut -d' ' -f1) node $(node --version)"
  if [ "$(cat "$npm_dir/.stamp" 2>/dev/null)" = "$stamp" ] && [ -x "$npm_dir/node_modules/.bin/tsc" ]; then
    echo "client-check: npm tools cached in $npm_dir"
    return 0
  fi
  rm -rf "$npm_dir"
  mkdir -p "$npm_dir"
  cp "$clients/package.json" "$clients/package-lock.json" "$npm_dir/"
  (cd "$npm_dir" && npm ci --no-audit --no-fund --loglevel=error --cache "$npm_dir/.npm-cache")
  rm -rf "$npm_dir/.npm-cache"
  echo "$stamp" >"$npm_dir/.stamp"
}

install_python_tools() {
  local stamp
  stamp="$(sha256sum "$clients/py/requirements.txt" | cut -d' ' -f1) $(python3 --version)"
  if [ "$(cat "$venv/.stamp" 2>/dev/null)" = "$stamp" ] && [ -x "$venv/bin/openapi-python-client" ]; then
    echo "client-check: Python tools cached in $venv"
    return 0
  fi
  rm -rf "$venv"
  python3 -m venv "$venv"
  "$venv/bin/pip" install --quiet --disable-pip-version-check --no-cache-dir -r "$clients/py/requirements.txt"
  echo "$stamp" >"$venv/.stamp"
}

npm_ok=true
py_ok=true
# The steps that are shell functions run in `bash -c` under `timeout`, with these exported.
export clients npm_dir venv work
export -f install_npm_tools install_python_tools
step npm-install "$install_limit" bash -c 'set -euo pipefail; install_npm_tools' || npm_ok=false
step py-install "$install_limit" bash -c 'set -euo pipefail; install_python_tools' || py_ok=false
bin="$npm_dir/node_modules/.bin"

# --- Server and document ---------------------------------------------------------------------
if [ -n "${CLIENT_CHECK_SERVER_BIN:-}" ]; then
  server_bin=$CLIENT_CHECK_SERVER_BIN
else
  step build 1800 cargo build --release --quiet --bin head-impact || finish
  server_bin="$target/release/head-impact"
fi
if ! start_server "$server_log"; then
  echo "client-check: the server did not start; its log:" >&2
  tail -20 "$server_log" >&2
  status=1
  finish
fi
doc="$work/openapi.json"
step fetch-doc 30 python3 -c '
import sys, urllib.request
with urllib.request.urlopen(sys.argv[1], timeout=10) as answer:
    open(sys.argv[2], "wb").write(answer.read())
' "$url/openapi.json" "$doc" || finish
if [ -n "${CLIENT_CHECK_DOC:-}" ]; then
  echo "client-check: CLIENT_CHECK_DOC: linting and generating from $CLIENT_CHECK_DOC, not the served document"
  cp "$CLIENT_CHECK_DOC" "$doc"
fi

# --- Redocly lint ----------------------------------------------------------------------------
if $npm_ok; then
  step lint "$limit" "$bin/redocly" lint --config "$clients/redocly.yaml" --format=stylish "$doc" || true
else
  skip lint npm-install
fi

# --- TypeScript: openapi-typescript + openapi-fetch ------------------------------------------
ts_lint() {
  # Comments stripped; then no `as` cast, no `any`, no `<T>value` cast, no non-null assertion and
  # no @ts- directive may remain.
  local found
  found=$(sed -e 's://.*$::' "$1" | grep -nE '\bas\b|\bany\b|[=(,:?]\s*<[A-Za-z]|[A-Za-z0-9_)\]]!([^=]|$)|@ts-' || true)
  if [ -n "$found" ]; then
    echo "client-check: $1 has a cast, an any or an assertion:" >&2
    echo "$found" >&2
    return 1
  fi
}
export -f ts_lint
if $npm_ok; then
  mkdir -p "$work/ts"
  cp "$clients/ts/check.ts" "$clients/ts/tsconfig.json" "$work/ts/"
  echo '{"type": "module", "private": true}' >"$work/ts/package.json"
  ln -s "$npm_dir/node_modules" "$work/ts/node_modules"
  if step ts-generate "$limit" "$bin/openapi-typescript" "$doc" --output "$work/ts/schema.ts"; then
    if step ts-compile "$limit" bash -c 'set -euo pipefail; ts_lint "$clients/ts/check.ts"; "$1" -p "$work/ts"' _ "$bin/tsc"; then
      step ts-run "$limit" node "$work/ts/out/check.js" "$url" "$cases" || true
    else
      skip ts-run ts-compile
    fi
  else
    skip ts-compile ts-generate
    skip ts-run ts-generate
  fi
else
  skip ts-generate npm-install
  skip ts-compile npm-install
  skip ts-run npm-install
fi

# --- Python: openapi-python-client -----------------------------------------------------------
py_generate() {
  # The generator's post hooks run ruff from the venv; any warning it prints fails the step.
  local out
  out=$(PATH="$venv/bin:$PATH" "$venv/bin/openapi-python-client" generate --path "$1" \
    --output-path "$work/py/head_impact_client" --meta none --config "$clients/py/config.yaml" 2>&1) || {
    echo "$out" >&2
    return 1
  }
  echo "$out"
  if grep -qiE 'warning|error|skipping' <<<"$out"; then
    echo "client-check: openapi-python-client reported problems (above)" >&2
    return 1
  fi
}
export -f py_generate
if $py_ok; then
  mkdir -p "$work/py"
  if step py-generate "$limit" bash -c 'set -euo pipefail; py_generate "$1"' _ "$doc"; then
    step py-run "$limit" "$venv/bin/python" "$clients/py/check.py" \
      --package-dir "$work/py" --base-url "$url" --cases "$cases" || true
  else
    skip py-run py-generate
  fi
else
  skip py-generate py-install
  skip py-run py-install
fi

if ! kill -0 "$server" 2>/dev/null; then
  echo "client-check: the server died during the run; its log:" >&2
  tail -20 "$server_log" >&2
  status=1
fi
if server_logged_errors "$server_log" client-check; then
  status=1
fi
finish
