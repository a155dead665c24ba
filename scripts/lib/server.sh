# Shared by the scripts that run the release server on loopback; source it after setting
# $server_bin (the built binary).
#
#   start_server LOG [NAME=VALUE ...]   starts `head-impact serve` on a free port with the given
#                                       environment (LOG "-" keeps the script's stdout/stderr),
#                                       waits until it answers health checks; sets $port, $url,
#                                       $server (the PID). The caller's EXIT trap calls stop_server.
#   stop_server                         stops it, if running.
#   server_logged_errors LOG NAME       prints and returns 0 if LOG holds a panic or an ERROR line.

free_port() {
  python3 -c 'import socket; s=socket.socket(); s.bind(("127.0.0.1",0)); print(s.getsockname()[1])'
}

start_server() {
  local log=$1
  shift
  port=$(free_port)
  url="http://127.0.0.1:$port"
  if [ "$log" = "-" ]; then
    env HEAD_IMPACT_SERVER__BIND="127.0.0.1:$port" HEAD_IMPACT_LOG__LEVEL=warn "$@" "$server_bin" serve &
  else
    env HEAD_IMPACT_SERVER__BIND="127.0.0.1:$port" HEAD_IMPACT_LOG__LEVEL=warn "$@" "$server_bin" serve >"$log" 2>&1 &
  fi
  server=$!
  for _ in $(seq 100); do
    "$server_bin" health-check --addr "127.0.0.1:$port" 2>/dev/null && return 0
    sleep 0.1
  done
  # One last probe, with its message.
  "$server_bin" health-check --addr "127.0.0.1:$port"
}

stop_server() {
  if [ -n "${server:-}" ]; then
    kill "$server" 2>/dev/null || true
    wait "$server" 2>/dev/null || true
  fi
}

server_logged_errors() {
  local log=$1 name=$2
  if grep -qiE 'panicked|ERROR' "$log"; then
    echo "$name: the server logged errors ($log):" >&2
    grep -iE 'panicked|ERROR' "$log" | head -20 >&2
    return 0
  fi
  return 1
}
