#!/usr/bin/env bash
# The attacks of docs/hardening.md against the release binary, bounded in time (about 2
# minutes after the build). Installs requests, httpx and h2 in a private venv.
#
#   scripts/attack-test.sh [ROW ...]     (no rows: every attack)
set -euo pipefail
cd "$(dirname "$0")/.."
target=${CARGO_TARGET_DIR:-target}
cargo build --release --quiet --bin head-impact
venv="${TMPDIR:-/tmp}/head-impact-attack-venv"
if [ ! -x "$venv/bin/python" ] || ! "$venv/bin/python" -c 'import requests, httpx, h2' 2>/dev/null; then
  python3 -m venv "$venv"
  "$venv/bin/pip" install --quiet --disable-pip-version-check 'requests==2.32.*' 'httpx==0.28.*' 'h2==4.*'
fi
timeout 600 "$venv/bin/python" scripts/attack-test.py "$target/release/head-impact" "$@"
