#!/usr/bin/env bash
# clients/conformance.sh ENDPOINT — every client's run of the shared vectors against a live
# allocsvc, one line per language ending in "N passed, M failed"; exit non-zero if any failed.
#
#   ENDPOINT   the service's Zenoh endpoint, e.g. tcp/127.0.0.1:7447 (its --listen)
#
# Rust, C and Go (cgo over the C ABI) connect to ENDPOINT directly. TypeScript (zenoh-ts over
# the remote-api WebSocket) and HTTP (the REST plugin) go through a zenohd that this script
# starts on free loopback ports, connected to ENDPOINT, and stops at the end. Builds what is
# missing first (clients/build.sh; caches under ${ALLOCSVC_CACHE:-$HOME/.cache/allocsvc}).
# CONFORMANCE_SKIP_BUILD=1 uses what is built; CONFORMANCE_LANGS="rust c go typescript http"
# chooses the languages.
set -uo pipefail

ENDPOINT="${1:-}"
[[ -n "$ENDPOINT" ]] || { sed -n '2,4p' "$0" >&2; exit 2; }
HERE="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
ROOT="$(cd "$HERE/.." && pwd)"
LANGS="${CONFORMANCE_LANGS:-rust c go typescript http}"
VECTORS="$ROOT/schemas/vectors"

if [[ "${CONFORMANCE_SKIP_BUILD:-0}" != 1 ]]; then
  steps=()
  for lang in $LANGS; do
    case "$lang" in
      rust) steps+=(rust) ;;
      c) steps+=(rust c) ;;
      go) steps+=(rust go) ;;
      typescript) steps+=(typescript router) ;;
      http) steps+=(router) ;;
    esac
  done
  # Each step once, in a working order.
  wanted=()
  for step in rust c go typescript router; do
    [[ " ${steps[*]} " == *" $step "* ]] && wanted+=("$step")
  done
  "$HERE/build.sh" "${wanted[@]}" >/dev/null || { echo "conformance: build failed" >&2; exit 1; }
fi
eval "$("$HERE/build.sh" paths)"

free_port() { python3 -c 'import socket; s=socket.socket(); s.bind(("127.0.0.1", 0)); print(s.getsockname()[1])'; }

ROUTER_PID=""
cleanup() { [[ -n "$ROUTER_PID" ]] && "$ROOT/deploy/router.sh" stop "$ROUTER_PID"; }
trap cleanup EXIT

start_router() {
  [[ -n "$ROUTER_PID" ]] && return 0
  local tmp
  tmp="$(mktemp -d)"
  export ROUTER_ZENOH="tcp/127.0.0.1:$(free_port)" ROUTER_REST="127.0.0.1:$(free_port)"
  export ROUTER_WS="127.0.0.1:$(free_port)" ROUTER_CONNECT="$ENDPOINT"
  export ROUTER_PIDFILE="$tmp/router.pid" ROUTER_LOG="$tmp/router.log"
  ROUTER_PID="$("$ROOT/deploy/router.sh" start)" || { echo "conformance: router did not start" >&2; return 1; }
  # The service's queryables reach the router's tables shortly after the connection: wait for
  # info to answer through REST before running anything.
  local i
  for ((i = 0; i < 50; i++)); do
    curl -sf -X GET -d '{}' "http://$ROUTER_REST/allocsvc/info" | grep -q '"instance_id"' && return 0
    sleep 0.2
  done
  echo "conformance: the service is not reachable through the router" >&2
  return 1
}

status=0
summary() {  # LANG OUTPUT RC: print LANG's closing line, or a failure line if it printed none
  local lang="$1" out="$2" rc="$3" line
  line="$(grep -E "^$lang: [0-9]+ passed, [0-9]+ failed" <<<"$out" | tail -1)"
  grep '^FAIL ' <<<"$out" >&2
  if [[ -z "$line" ]]; then
    echo "$out" | tail -5 >&2
    line="$lang: 0 passed, 1 failed"
  fi
  echo "$line"
  [[ "$rc" == 0 && "$line" == *" 0 failed"* ]] || status=1
}

for lang in $LANGS; do
  case "$lang" in
    rust)
      out="$("$ALLOCSVC_VECTORS_BIN" --connect "$ENDPOINT" --dir "$VECTORS" --label rust 2>/dev/null)"
      summary rust "$out" $?
      ;;
    c)
      out="$("$C_BIN/allocsvc_vectors_c" "$ENDPOINT" "$VECTORS" 2>/dev/null)"
      summary c "$out" $?
      ;;
    go)
      out="$("$GO_VECTORS_BIN" "$ENDPOINT" "$VECTORS" 2>/dev/null)"
      summary go "$out" $?
      ;;
    typescript)
      if start_router; then
        out="$(cd "$TS_DIR" && ALLOCSVC_VECTORS="$VECTORS" node --experimental-websocket \
          --experimental-wasm-modules --no-warnings dist/tools/vectors-cli.js \
          --locator "ws/$ROUTER_WS" 2>/dev/null)"
        summary typescript "$out" $?
      else
        summary typescript "" 1
      fi
      ;;
    http)
      if start_router; then
        out="$(cd "$ROOT" && python3 -m tests.clients.http_vectors "http://$ROUTER_REST" 2>/dev/null)"
        summary http "$out" $?
      else
        summary http "" 1
      fi
      ;;
    *) echo "conformance: unknown language $lang" >&2; status=1 ;;
  esac
done
exit $status
