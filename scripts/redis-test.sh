#!/usr/bin/env bash
# The tests of the Redis tier of the response cache (cache.redis_url) against a real
# redis-server: two replicas sharing one Redis, Redis killed under load, Redis restarted on its
# port (tests/it/api/redis.rs). `cargo test` skips them (they are #[ignore]d, so that the
# README's test command passes on a machine without Redis); this script runs them.
#
#   scripts/redis-test.sh
#
# Installs Debian's redis-server with apt-get when it is missing (the tests start their own
# servers on free loopback ports, with no persistence, and stop them; the packaged service is
# not used). Bounded by REDIS_TEST_TIMEOUT seconds (default 300), the build included.
set -euo pipefail
cd "$(dirname "$0")/.."

limit=${REDIS_TEST_TIMEOUT:-300}

if ! command -v redis-server >/dev/null; then
  echo "redis-test: installing redis-server"
  apt-get update -qq
  DEBIAN_FRONTEND=noninteractive apt-get install -y -qq --no-install-recommends redis-server >/dev/null
fi
redis-server --version

timeout "$limit" cargo test --release --test it redis -- --ignored
