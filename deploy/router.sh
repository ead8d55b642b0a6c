#!/usr/bin/env bash
# zenohd with the REST and remote-api plugins, for allocsvc.
#
#   deploy/router.sh build          build (or find) zenohd + plugins; prints the bin directory
#   deploy/router.sh start          start a router on loopback in the background; prints its pid
#   deploy/router.sh stop [PID]     stop the router started by `start` (or PID)
#   deploy/router.sh smoke          check that the running router loaded both plugins
#   deploy/router.sh paths          print ZENOHD=... and PLUGIN_DIR=... (no build)
#
# Environment (all optional):
#   ALLOCSVC_CACHE       cache root outside the clone        default $HOME/.cache/allocsvc
#   ALLOCSVC_ROUTER_TARGET  cargo target dir of the router   default $ALLOCSVC_CACHE/router-target
#   ZENOHD, ZENOH_PLUGIN_DIR  use this zenohd and plugin directory instead of building
#   ROUTER_ZENOH         Zenoh listen endpoint               default tcp/127.0.0.1:7448
#   ROUTER_REST          REST plugin HTTP address            default 127.0.0.1:8000
#   ROUTER_WS            remote-api WebSocket address        default 127.0.0.1:10000
#   ROUTER_CONNECT       endpoint(s) to connect to, comma-separated (e.g. a service's --listen)
#   ROUTER_CONFIG        base JSON5 config                   default deploy/router.json5
#   ROUTER_PIDFILE       where `start` writes the pid        default $ALLOCSVC_CACHE/router.pid
#   ROUTER_LOG           router's stdout/stderr              default $ALLOCSVC_CACHE/router.log
#
# The three artefacts are built in ONE cargo invocation from the workspace in clients/ (one
# Cargo.lock): cargo then compiles zenoh once with the union of the features the three ask for,
# which is what makes the plugins loadable ("Incompatible Zenoh feature sets" otherwise). cargo
# runs on a copy of that workspace under $ALLOCSVC_CACHE/src (clients/cargo-workspace.sh), so a
# fresh clone or a new commit does not rebuild a router whose sources did not change.
set -euo pipefail

HERE="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
ROOT="$(cd "$HERE/.." && pwd)"
CACHE="${ALLOCSVC_CACHE:-$HOME/.cache/allocsvc}"
TARGET="${ALLOCSVC_ROUTER_TARGET:-$CACHE/router-target}"
ROUTER_ZENOH="${ROUTER_ZENOH:-tcp/127.0.0.1:7448}"
ROUTER_REST="${ROUTER_REST:-127.0.0.1:8000}"
ROUTER_WS="${ROUTER_WS:-127.0.0.1:10000}"
ROUTER_CONFIG="${ROUTER_CONFIG:-$HERE/router.json5}"
PIDFILE="${ROUTER_PIDFILE:-$CACHE/router.pid}"
LOG="${ROUTER_LOG:-$CACHE/router.log}"

die() { echo "router.sh: $*" >&2; exit 1; }

paths() {
  if [[ -n "${ZENOHD:-}" ]]; then
    echo "ZENOHD=$ZENOHD"
    echo "PLUGIN_DIR=${ZENOH_PLUGIN_DIR:-$(dirname "$ZENOHD")}"
  else
    echo "ZENOHD=$TARGET/release/zenohd"
    echo "PLUGIN_DIR=$TARGET/release"
  fi
}

built() {
  local dir="$1"
  [[ -x "$dir/zenohd" && -f "$dir/libzenoh_plugin_rest.so" && -f "$dir/libzenoh_plugin_remote_api.so" ]]
}

build() {
  if [[ -n "${ZENOHD:-}" ]]; then
    built "${ZENOH_PLUGIN_DIR:-$(dirname "$ZENOHD")}" || die "ZENOHD=$ZENOHD: plugins not beside it"
    paths
    return
  fi
  if ! command -v cargo >/dev/null; then
    built "$TARGET/release" || die "cargo not found and no cached build in $TARGET/release"
  else
    mkdir -p "$CACHE"
    local start=$SECONDS
    # One invocation, three packages: one zenoh feature set (see the header). It runs on the
    # cache's copy of the workspace, so that a fresh clone finds the build current.
    CARGO_TARGET_DIR="$TARGET" "$ROOT/clients/cargo-workspace.sh" build --release --locked \
      -p allocsvc-zenohd -p zenoh-plugin-rest -p zenoh-plugin-remote-api >&2
    echo "router.sh: build took $((SECONDS - start)) s" >&2
  fi
  paths
}

json_list() {  # "a,b" -> ["a","b"]
  local IFS=, out="" item
  for item in $1; do out+="${out:+,}\"$item\""; done
  echo "[$out]"
}

launch() {  # one attempt: start zenohd, wait until both plugins run and REST answers
  nohup "$ZENOHD" "${args[@]}" >"$LOG" 2>&1 </dev/null &
  local pid=$! i
  echo "$pid" >"$PIDFILE"
  for ((i = 0; i < 60; i++)); do  # up to ~15 s
    kill -0 "$pid" 2>/dev/null || return 1
    if grep -q 'Successfully started plugin rest' "$LOG" &&
      grep -q 'Successfully started plugin remote_api' "$LOG" &&
      curl -sf --max-time 2 -o /dev/null "http://$ROUTER_REST/@/*/router"; then
      echo "$pid"
      return 0
    fi
    sleep 0.25
  done
  kill -9 "$pid" 2>/dev/null || true
  wait "$pid" 2>/dev/null || true
  return 1
}

start() {
  eval "$(paths)"
  built "$PLUGIN_DIR" || die "no router build in $PLUGIN_DIR: run '$0 build' first"
  mkdir -p "$(dirname "$PIDFILE")" "$(dirname "$LOG")"
  args=(-c "$ROUTER_CONFIG" --plugin-search-dir "$PLUGIN_DIR"
    --cfg "listen/endpoints:$(json_list "$ROUTER_ZENOH")"
    --cfg "plugins/rest/http_port:\"$ROUTER_REST\""
    --cfg "plugins/remote_api/websocket_port:\"$ROUTER_WS\"")
  if [[ -n "${ROUTER_CONNECT:-}" ]]; then
    args+=(--cfg "connect/endpoints:$(json_list "$ROUTER_CONNECT")")
  fi
  # Readiness is read from the log first, and only then asked over HTTP: an admin-space GET
  # that reaches the REST plugin while zenohd is still inside the plugin's start() deadlocks
  # zenohd 1.10.2 (gdb: the main thread blocks in RestPlugin::start waiting on the plugin's
  # runtime, whose worker blocks in Session::query on a lock the starting thread holds). Any
  # start that is still not ready after ~15 s is killed and retried.
  local attempt
  for attempt in 1 2 3; do
    if launch; then
      return 0
    fi
    echo "router.sh: zenohd not ready (attempt $attempt), log tail:" >&2
    tail -5 "$LOG" >&2
  done
  die "zenohd did not start with both plugins on http://$ROUTER_REST"
}

stop() {
  local pid="${1:-}"
  [[ -n "$pid" ]] || pid="$(cat "$PIDFILE" 2>/dev/null || true)"
  [[ -n "$pid" ]] || die "no pid given and no $PIDFILE"
  kill "$pid" 2>/dev/null || true
  local i
  for ((i = 0; i < 50; i++)); do
    kill -0 "$pid" 2>/dev/null || break
    sleep 0.1
  done
  kill -9 "$pid" 2>/dev/null || true
  [[ "$(cat "$PIDFILE" 2>/dev/null || true)" == "$pid" ]] && rm -f "$PIDFILE"
  return 0
}

smoke() {
  # The admin space lists the plugins the router really loaded, one entry per plugin at
  # @/<zid>/router/plugins/<name> with its "state" ("Started" once running) and library path.
  local url="http://$ROUTER_REST/@/*/router/plugins/*" body
  body="$(curl -sf "$url")" || die "GET $url failed"
  python3 -c '
import json, sys
states = {e["key"].rsplit("/", 1)[1]: e["value"] for e in json.loads(sys.argv[1])}
bad = 0
for name in ("rest", "remote_api"):
    plugin = states.get(name)
    if plugin and plugin.get("state") == "Started":
        version, path = plugin.get("version"), plugin.get("path")
        print(f"router.sh: plugin {name} loaded: {version} from {path}")
    else:
        print(f"router.sh: plugin {name} NOT loaded: {plugin}", file=sys.stderr)
        bad = 1
sys.exit(bad)
' "$body" || die "smoke test failed: $body"
  echo "router.sh: smoke test passed"
}

case "${1:-}" in
  build) build ;;
  start) start ;;
  stop) shift; stop "${1:-}" ;;
  smoke) smoke ;;
  paths) paths ;;
  *) sed -n '2,9p' "$0" >&2; exit 2 ;;
esac
