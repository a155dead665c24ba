#!/usr/bin/env bash
# The image for real: build the repo's Dockerfile with a Docker engine of this script's own, run
# it as production would (read-only root, no capabilities) and check what it answers.
#
# No registry here reaches Docker Hub, so the two base images the Dockerfile names are made
# locally, under the same tags:
#   debian:bookworm-slim      `debootstrap --variant=minbase bookworm` + `docker import`
#                             (the root filesystem is cached as a tarball under
#                             ${TMPDIR:-/tmp}/head-impact-docker-cache between runs);
#   rust:1.95-slim-bookworm   that + gcc and libc6-dev from Debian + this machine's own Rust
#                             toolchain (`rustc --print sysroot`, without its docs) + this
#                             machine's CA bundle, so cargo inside `docker build` reaches the
#                             crate registry.
# Then `docker build` of the Dockerfile as it is, and a container started with `--read-only
# --cap-drop ALL` and the memory, CPU and cache of deploy/k8s/deployment.yaml, on the host's
# network (no bridge, no iptables: dockerd runs with --bridge=none; the server listens on a free
# loopback port, so all the traffic stays on loopback). Checks:
#   1. GET /health answers 200;
#   2. README's curl example (the same README markers as tests/it/api/readme.rs: the first ```sh
#      block with `curl` and `/impact`, its `-d '...'` body, the ```json excerpt after it) is
#      answered with bytes that begin with the excerpt, and, when target/release/head-impact
#      exists, are exactly the bytes of `head-impact solve` on this machine;
#   3. `docker inspect` health turns `healthy` (the image's HEALTHCHECK, `head-impact health-check`);
#   4. the server process runs as uid 10001 with no effective capabilities, root read-only;
#   5. its logs hold no ANSI escape codes (they go to a pipe, not a terminal);
#   6. a request whose body takes longer than Docker's default stop grace (10 s) to arrive is
#      answered when `docker stop -t 35` is issued in the middle of it (35 s = the 30 s request
#      timeout + 5 s: the grace the Dockerfile's header and deploy/ document); `docker stop`
#      exits 0 and the container's exit code is 0.
# Everything is removed on exit, success or not: containers, images, the engine (dockerd and its
# containerd, stopped), its socket, data root and exec root. Bounded by DOCKER_SMOKE_TIMEOUT
# (1200 s); any failure exits non-zero. Prints the timings and the image size.
#
#   scripts/docker-smoke.sh                            # as .ci/run runs it (root: apt-get, dockerd)
#   DOCKER_SMOKE_REBUILD=1 scripts/docker-smoke.sh     # also times a rebuild after a one-line edit
#   DOCKER_SMOKE_STOP_GRACE=10 scripts/docker-smoke.sh # Docker's default grace: check 6 must fail
set -euo pipefail
cd "$(dirname "$0")/.."

budget="${DOCKER_SMOKE_TIMEOUT:-1200}"
if [ -z "${DOCKER_SMOKE_BOUNDED:-}" ]; then
  # timeout signals the whole process group (docker build included), then this script's EXIT
  # trap cleans up; --kill-after bounds the cleanup too. dockerd runs in a session of its own.
  exec env DOCKER_SMOKE_BOUNDED=1 timeout --kill-after=90 "$budget" "$0" "$@"
fi

say() { printf 'docker-smoke: %s\n' "$*"; }
fail() {
  printf 'docker-smoke: FAIL: %s\n' "$*" >&2
  exit 1
}
started=$SECONDS
phase_start=$SECONDS
phase() {
  say "$1: $((SECONDS - phase_start)) s"
  phase_start=$SECONDS
}

# --- Tools (Debian's packages, installed only when missing) -------------------------------------
missing=()
[ -x /usr/sbin/dockerd ] || missing+=(docker.io)
[ -x /usr/sbin/debootstrap ] || missing+=(debootstrap)
[ -s /etc/ssl/certs/ca-certificates.crt ] || missing+=(ca-certificates)
command -v curl >/dev/null || missing+=(curl)
if [ "${#missing[@]}" -gt 0 ]; then
  say "installing ${missing[*]}"
  apt-get update -qq
  DEBIAN_FRONTEND=noninteractive apt-get install -y -qq -o DPkg::Lock::Timeout=300 \
    --no-install-recommends "${missing[@]}" >/dev/null
fi
# Debian's client, the engine's own version (another docker on PATH may be newer than the API).
docker_cli=/usr/bin/docker
phase "tools"

# --- An engine of our own ------------------------------------------------------------------------
work="$(mktemp -d "${TMPDIR:-/tmp}/head-impact-docker.XXXXXX")"
sock="$work/docker.sock"
dockerd_pid=""
tag="head-impact:smoke-$$"
container="head-impact-smoke-$$"

docker() { DOCKER_BUILDKIT=0 "$docker_cli" --host "unix://$sock" "$@"; }

cleanup() {
  status=$?
  trap - EXIT INT TERM
  if [ "$status" -ne 0 ] && [ -n "$dockerd_pid" ]; then
    say "failed (status $status); container logs and the engine's last lines:"
    docker logs "$container" 2>&1 | tail -n 20 || true
    tail -n 20 "$work/dockerd.log" 2>/dev/null || true
  fi
  if [ -n "$dockerd_pid" ] && kill -0 "$dockerd_pid" 2>/dev/null; then
    docker rm --force "$container" >/dev/null 2>&1 || true
    docker rmi --force "$tag" "$tag-edited" rust:1.95-slim-bookworm debian:bookworm-slim >/dev/null 2>&1 || true
    local containerd_pid
    containerd_pid="$(cat "$work/exec/containerd/containerd.pid" 2>/dev/null || true)"
    kill -TERM "$dockerd_pid" 2>/dev/null || true
    for _ in $(seq 1 60); do
      kill -0 "$dockerd_pid" 2>/dev/null || break
      sleep 0.5
    done
    kill -KILL "$dockerd_pid" 2>/dev/null || true
    if [ -n "$containerd_pid" ] && kill -0 "$containerd_pid" 2>/dev/null; then
      sleep 2
      kill -KILL "$containerd_pid" 2>/dev/null || true
    fi
  fi
  # Anything the engine left mounted under its roots, deepest first, then the roots themselves.
  awk -v root="$work" 'index($2, root) == 1 { print $2 }' /proc/self/mounts | sort -r |
    while read -r mount; do umount -l "$mount" 2>/dev/null || true; done
  rm -rf "$work"
  say "total: $((SECONDS - started)) s (status $status)"
  exit "$status"
}
trap cleanup EXIT
trap 'exit 124' INT TERM

mkdir -p "$work/data" "$work/exec"
setsid /usr/sbin/dockerd \
  --host "unix://$sock" \
  --data-root "$work/data" \
  --exec-root "$work/exec" \
  --pidfile "$work/dockerd.pid" \
  --bridge=none --iptables=false --ip6tables=false \
  >"$work/dockerd.log" 2>&1 </dev/null &
dockerd_pid=$!
for _ in $(seq 1 60); do
  docker version >/dev/null 2>&1 && break
  kill -0 "$dockerd_pid" 2>/dev/null || fail "dockerd exited: $(tail -n 5 "$work/dockerd.log")"
  sleep 0.5
done
docker version >/dev/null 2>&1 || fail "dockerd did not answer on $sock within 30 s"
say "dockerd $(docker version --format '{{.Server.Version}}') on $sock ($(docker info --format '{{.Driver}}'))"
phase "engine"

# --- Base images ---------------------------------------------------------------------------------
cache="${TMPDIR:-/tmp}/head-impact-docker-cache"
rootfs_tar="$cache/debian-bookworm-minbase.tar"
if [ ! -s "$rootfs_tar" ]; then
  say "debootstrap --variant=minbase bookworm (cached afterwards in $rootfs_tar)"
  mkdir -p "$cache"
  rootfs="$work/rootfs"
  debootstrap --variant=minbase bookworm "$rootfs" http://deb.debian.org/debian \
    >"$work/debootstrap.log" 2>&1 || fail "debootstrap: $(tail -n 5 "$work/debootstrap.log")"
  # What the slim image leaves out too: package caches and lists, documentation, locales.
  rm -rf "$rootfs"/var/cache/apt/* "$rootfs"/var/lib/apt/lists/* \
    "$rootfs"/usr/share/doc/* "$rootfs"/usr/share/man/* "$rootfs"/usr/share/info/* \
    "$rootfs"/usr/share/locale/*
  tar --numeric-owner -C "$rootfs" -cf "$rootfs_tar.partial" .
  mv "$rootfs_tar.partial" "$rootfs_tar"
  rm -rf "$rootfs"
fi
docker import --change 'CMD ["bash"]' "$rootfs_tar" debian:bookworm-slim >/dev/null
phase "debian:bookworm-slim"

sysroot="$(rustc --print sysroot)"
[ -x "$sysroot/bin/cargo" ] || fail "no cargo in $sysroot/bin (rustup which cargo: $(rustup which cargo 2>&1))"
rust_version="$("$sysroot/bin/rustc" --version)"
case "$rust_version" in
  "rustc 1.95."*) ;;
  *) fail "the image is tagged rust:1.95 but this machine's toolchain is $rust_version" ;;
esac
ctx="$work/rust-context"
mkdir -p "$ctx/rust"
for part in bin lib libexec etc; do
  [ -e "$sysroot/$part" ] || continue
  # Hard links when the toolchain is on the same filesystem (no copy of ~600 MB), else a copy.
  cp -al "$sysroot/$part" "$ctx/rust/" 2>/dev/null || cp -a "$sysroot/$part" "$ctx/rust/"
done
cp /etc/ssl/certs/ca-certificates.crt "$ctx/ca-certificates.crt"
cat >"$ctx/Dockerfile" <<'EOF'
FROM debian:bookworm-slim
RUN apt-get update -qq \
    && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq --no-install-recommends gcc libc6-dev \
    && rm -rf /var/lib/apt/lists/*
COPY ca-certificates.crt /etc/ssl/certs/ca-certificates.crt
COPY rust /usr/local/rust
ENV CARGO_HOME=/usr/local/cargo \
    PATH=/usr/local/cargo/bin:/usr/local/rust/bin:/usr/local/sbin:/usr/local/bin:/usr/sbin:/usr/bin:/sbin:/bin \
    SSL_CERT_FILE=/etc/ssl/certs/ca-certificates.crt \
    CARGO_HTTP_CAINFO=/etc/ssl/certs/ca-certificates.crt
EOF
docker build --quiet --network host -t rust:1.95-slim-bookworm "$ctx" >/dev/null
rm -rf "$ctx"
say "rust:1.95-slim-bookworm: $rust_version"
phase "rust:1.95-slim-bookworm"

# --- The image -----------------------------------------------------------------------------------
docker build --network host -t "$tag" . >"$work/build.log" 2>&1 ||
  fail "docker build: $(tail -n 30 "$work/build.log")"
size_bytes="$(docker image inspect --format '{{.Size}}' "$tag")"
say "image $tag: $((size_bytes / 1000000)) MB ($size_bytes bytes)"
phase "docker build"

# By hand (DOCKER_SMOKE_REBUILD=1): the rebuild after a one-line edit of src/main.rs, in a copy of
# the build context; the dependency layer must come from the cache and cargo compile one crate.
if [ -n "${DOCKER_SMOKE_REBUILD:-}" ]; then
  edited="$work/edited-context"
  mkdir -p "$edited"
  cp -a Cargo.toml Cargo.lock assets benches config src Dockerfile .dockerignore "$edited/"
  printf '// docker-smoke: a one-line edit\n' >>"$edited/src/main.rs"
  rebuild_start=$SECONDS
  docker build --network host -t "$tag-edited" "$edited" >"$work/rebuild.log" 2>&1 ||
    fail "the rebuild: $(tail -n 30 "$work/rebuild.log")"
  rebuild_took=$((SECONDS - rebuild_start))
  say "rebuild after a one-line edit of src/main.rs: $rebuild_took s"
  # The legacy builder colours the build's stderr (cargo's lines) red.
  sed -i 's/\x1b\[[0-9;]*m//g' "$work/rebuild.log"
  grep -A 1 'RUN mkdir -p src benches' "$work/rebuild.log" | grep -q 'Using cache' ||
    fail "the rebuild did not take the dependencies from the cache: $(head -n 40 "$work/rebuild.log")"
  compiled="$(grep -c '^ *Compiling ' "$work/rebuild.log" || true)"
  [ "$compiled" = 1 ] || fail "the rebuild compiled $compiled crates: $(grep 'Compiling' "$work/rebuild.log")"
  say "rebuild: the dependencies from the cache, 1 crate compiled ($(grep -m 1 'Finished' "$work/rebuild.log" | sed 's/^ *//'))"
  docker rmi "$tag-edited" >/dev/null
  rm -rf "$edited"
  phase_start=$SECONDS
fi

# --- Run it as production would ------------------------------------------------------------------
port="$(python3 -c 'import socket; s = socket.socket(); s.bind(("127.0.0.1", 0)); print(s.getsockname()[1])')"
base="http://127.0.0.1:$port"
docker run --detach --name "$container" --network host \
  --read-only --cap-drop ALL --security-opt no-new-privileges \
  --memory 192m --memory-swap 192m --cpus 2 \
  --env "HEAD_IMPACT_SERVER__BIND=127.0.0.1:$port" \
  --env HEAD_IMPACT_CACHE__MAX_BYTES=67108864 \
  "$tag" >/dev/null

for _ in $(seq 1 60); do
  curl -fsS -o /dev/null "$base/health" 2>/dev/null && break
  [ "$(docker inspect --format '{{.State.Running}}' "$container")" = true ] || fail "the container stopped"
  sleep 0.5
done
health_status="$(curl -sS -o /dev/null -w '%{http_code}' "$base/health")"
[ "$health_status" = 200 ] || fail "GET /health answered $health_status"
say "1. GET /health: 200"

# README's example, found by the markers tests/it/api/readme.rs uses.
python3 - "$base" "$work" <<'EOF'
import re, subprocess, sys, urllib.request, os
base, work = sys.argv[1], sys.argv[2]
blocks, current = [], None
for line in open("README.md", encoding="utf-8").read().splitlines():
    if current is None and line.startswith("```"):
        current = (line[3:].strip(), [])
    elif current is not None and line.startswith("```") and not line[3:].strip():
        blocks.append((current[0], "\n".join(current[1]) + "\n"))
        current = None
    elif current is not None:
        current[1].append(line)
at = next(i for i, (info, body) in enumerate(blocks)
          if info == "sh" and "curl" in body and "/impact" in body)
command = blocks[at][1]
start = command.index("-d '") + len("-d '")
body = command[start:command.index("'", start)]
url = command[command.index("http://") + len("http://"):]
path = re.match(r"[^/]*(/[^\s'\"]*)", url).group(1)
info, excerpt = blocks[at + 1]
assert info == "json", f"the block after the curl example is ```{info}"
excerpt = excerpt.strip()
request = urllib.request.Request(base + path, data=body.encode(),
                                 headers={"content-type": "application/json"})
with urllib.request.urlopen(request, timeout=30) as response:
    status, answer = response.status, response.read()
assert status == 200, f"POST {path}: {status}"
# "The answer begins with these figures": the excerpt without its closing brace, then a comma.
prefix = excerpt[:-1].encode() + b","
assert answer.startswith(prefix), f"POST {path} begins {answer[:len(prefix)]!r}, README {prefix!r}"
line = f"2. POST {path} of README's body: 200, {len(answer)} bytes beginning with README's excerpt"
host = "target/release/head-impact"
if os.access(host, os.X_OK):
    solved = subprocess.run([host, "solve", "-"], input=body.encode(), capture_output=True,
                            check=True).stdout
    assert solved == answer, f"the image's answer differs from {host} solve ({len(solved)} bytes)"
    line += f", identical to {host} solve"
open(os.path.join(work, "body.json"), "w").write(body)
print("docker-smoke: " + line)
EOF

health=""
for _ in $(seq 1 60); do
  health="$(docker inspect --format '{{.State.Health.Status}}' "$container")"
  [ "$health" = healthy ] && break
  [ "$health" = unhealthy ] && fail "docker inspect: unhealthy: $(docker inspect --format '{{json .State.Health}}' "$container")"
  sleep 1
done
[ "$health" = healthy ] || fail "health is still '$health' after 60 s"
say "3. docker inspect health: healthy"

pid="$(docker inspect --format '{{.State.Pid}}' "$container")"
uid="$(awk '/^Uid:/ { print $2 }' "/proc/$pid/status")"
cap_eff="$(awk '/^CapEff:/ { print $2 }' "/proc/$pid/status")"
read_only="$(docker inspect --format '{{.HostConfig.ReadonlyRootfs}}' "$container")"
[ "$uid" = 10001 ] || fail "the server runs as uid $uid, not 10001"
[ "$cap_eff" = 0000000000000000 ] || fail "effective capabilities $cap_eff"
[ "$read_only" = true ] || fail "the root filesystem is not read-only"
say "4. $(tr '\0' ' ' <"/proc/$pid/cmdline")runs as uid $uid, CapEff $cap_eff, read-only root"
# The spool directory (server.spool_dir, the image's /spool volume) is writable by the server's uid.
docker exec --user 10001:10001 "$container" sh -c 'touch /spool/probe && rm /spool/probe' \
  || fail "/spool is not writable by uid 10001"
say "4b. /spool (server.spool_dir) is writable under the read-only root"

logs="$(docker logs "$container" 2>&1)"
[ -n "$logs" ] || fail "the container logged nothing"
if printf '%s' "$logs" | grep -q $'\x1b'; then
  fail "the logs hold ANSI escape codes: $(printf '%s' "$logs" | grep -m 1 $'\x1b' | cat -v)"
fi
say "5. logs: $(printf '%s\n' "$logs" | wc -l) lines, no ANSI escape codes"

# A request slower than Docker's default grace (its body dribbles in over 14 s), then a stop in
# its middle: with `-t 35` the server answers it and exits 0; with the default 10 s it is killed.
grace="${DOCKER_SMOKE_STOP_GRACE:-35}"
python3 - "$port" "$work/body.json" >"$work/slow.out" 2>&1 <<'EOF' &
import socket, sys, time
port, body = int(sys.argv[1]), open(sys.argv[2], "rb").read()
s = socket.create_connection(("127.0.0.1", port), timeout=60)
s.sendall(b"POST /impact HTTP/1.1\r\nhost: smoke\r\ncontent-type: application/json\r\n"
          b"content-length: %d\r\nconnection: close\r\n\r\n" % len(body))
pieces = 14
for i in range(pieces):
    s.sendall(body[i * len(body) // pieces:(i + 1) * len(body) // pieces])
    time.sleep(1)
s.sendall(body[pieces * len(body) // pieces:])
answer = b""
while chunk := s.recv(65536):
    answer += chunk
print(answer.split(b"\r\n", 1)[0].decode(), len(answer))
EOF
slow_pid=$!
sleep 2
stop_start=$SECONDS
stop_status=0
docker stop -t "$grace" "$container" >/dev/null || stop_status=$?
stop_took=$((SECONDS - stop_start))
slow_status=0
wait "$slow_pid" || slow_status=$?
exit_code="$(docker inspect --format '{{.State.ExitCode}}' "$container")"
if [ "$stop_status" -ne 0 ] || [ "$slow_status" -ne 0 ] || [ "$exit_code" != 0 ] ||
  ! grep -q '^HTTP/1.1 200 OK' "$work/slow.out"; then
  fail "docker stop -t $grace during a 14 s request: stop exited $stop_status after $stop_took s," \
    "the container $exit_code, the request: $(tail -n 1 "$work/slow.out")"
fi
say "6. docker stop -t $grace during a 14 s request: $stop_took s, the request answered ($(cat "$work/slow.out")), exit code 0"
phase "smoke checks"
say "passed"
