#!/usr/bin/env bash
# The fit's peer (docs/fit.md#the-peer-lmfit): head_impact.fit against lmfit on the same
# noisy rigid pulses (benches/peer/fit_peer.py), one table of coverages, widths and times.
#
#   benches/peer/fit.sh [SCENARIOS] [SEED]   (default 50 scenarios, seed 20261224)
#
# Builds the wheel with maturin into a private venv (target/fit-peer-venv) with lmfit pinned.
set -euo pipefail
cd "$(dirname "$0")/../.."
venv=target/fit-peer-venv
if [ ! -x "$venv/bin/maturin" ]; then
  python3 -m venv "$venv"
  "$venv/bin/pip" install --quiet --disable-pip-version-check 'maturin==1.16.0' 'lmfit==1.3.4'
fi
rm -rf target/fit-peer-wheels
"$venv/bin/maturin" build --quiet --release --strip -m python/Cargo.toml -o target/fit-peer-wheels
"$venv/bin/pip" install --quiet --disable-pip-version-check --force-reinstall --no-deps \
  target/fit-peer-wheels/head_impact-*.whl
"$venv/bin/pip" install --quiet --disable-pip-version-check 'numpy' 'pandas'
taskset -c 0 "$venv/bin/python" benches/peer/fit_peer.py "$@"
