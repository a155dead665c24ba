#!/usr/bin/env bash
# The Python module (python/): its abi3 wheel built with maturin, installed into a fresh venv
# with python/requirements-test.txt, and the pytest suite (the reference cases, the command
# line's answers and tables, the problems, and a 20,000-row study on a Dask LocalCluster of two
# worker processes) against the binary of this build. Every step is bounded in time.
set -euo pipefail
cd "$(dirname "$0")/.."
root="${TMPDIR:-/tmp}/head-impact-python"
mkdir -p "$root"

build_venv="$root/build-venv"
if [ ! -x "$build_venv/bin/maturin" ]; then
  python3 -m venv "$build_venv"
  "$build_venv/bin/pip" install --quiet --disable-pip-version-check 'maturin==1.16.0'
fi
rm -rf "$root/wheels"
timeout 1200 "$build_venv/bin/maturin" build --quiet --release --strip \
  -m python/Cargo.toml -o "$root/wheels"
wheel=$(ls "$root"/wheels/head_impact-*-abi3-*.whl)
echo "python-test: built $(basename "$wheel") ($(du -k "$wheel" | cut -f1) KiB)"

# A fresh venv: the wheel and what the tests need, nothing else.
test_venv="$root/test-venv"
rm -rf "$test_venv"
python3 -m venv "$test_venv"
timeout 600 "$test_venv/bin/pip" install --quiet --disable-pip-version-check \
  "$wheel" -r python/requirements-test.txt

timeout 600 cargo build --release --quiet --bin head-impact
CLI_BINARY="$PWD/target/release/head-impact" timeout 900 \
  "$test_venv/bin/python" -m pytest -q -s -p no:cacheprovider python/tests
