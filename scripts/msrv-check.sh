#!/usr/bin/env bash
# The crate and its locked dependencies build with the Rust that Cargo.toml's `rust-version`
# names: that toolchain (minimal profile) installed with rustup when missing, then
# `cargo check --all-targets --locked` with it, in a target directory of its own.
#
#   scripts/msrv-check.sh
#
# Bounded by MSRV_CHECK_TIMEOUT seconds (default 600), the download included.
set -euo pipefail
cd "$(dirname "$0")/.."

limit=${MSRV_CHECK_TIMEOUT:-600}
version=$(sed -n 's/^rust-version = "\(.*\)"$/\1/p' Cargo.toml)
if [ -z "$version" ]; then
  echo "msrv-check: no rust-version in Cargo.toml" >&2
  exit 1
fi
if ! rustup run "$version" rustc --version >/dev/null 2>&1; then
  echo "msrv-check: installing Rust $version"
  timeout "$limit" rustup toolchain install "$version" --profile minimal --no-self-update
fi
rustup run "$version" rustc --version
target="${CARGO_TARGET_DIR:-target}/msrv-$version"
CARGO_TARGET_DIR="$target" timeout "$limit" cargo "+$version" check --all-targets --locked
echo "msrv-check: builds with Rust $version"
