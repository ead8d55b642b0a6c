#!/usr/bin/env bash
# clients/latency.sh ENDPOINT [N] — round-trip latency of N (default 300) sequential queries per
# client and key (info: the handler's overhead; solve: two arms, cross-checked as every lone
# request is by default), after 20 warm-up queries: p50/p90/p99/max in ms.
#
# Rust, C, Go and Python connect to ENDPOINT directly; "via zenohd" rows, TypeScript and HTTP go
# through a zenohd started on free loopback ports (as clients/conformance.sh does). Uses what
# clients/build.sh built. Numbers depend on the machine's load: print `uptime` with them.
set -uo pipefail

ENDPOINT="${1:-}"
N="${2:-300}"
[[ -n "$ENDPOINT" ]] || { sed -n '2,4p' "$0" >&2; exit 2; }
HERE="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
ROOT="$(cd "$HERE/.." && pwd)"
eval "$("$HERE/build.sh" paths)"
free_port() { python3 -c 'import socket; s=socket.socket(); s.bind(("127.0.0.1", 0)); print(s.getsockname()[1])'; }

tmp="$(mktemp -d)"
export ROUTER_ZENOH="tcp/127.0.0.1:$(free_port)" ROUTER_REST="127.0.0.1:$(free_port)"
export ROUTER_WS="127.0.0.1:$(free_port)" ROUTER_CONNECT="$ENDPOINT"
export ROUTER_PIDFILE="$tmp/router.pid" ROUTER_LOG="$tmp/router.log"
ROUTER_PID="$("$ROOT/deploy/router.sh" start)" || exit 1
trap '"$ROOT/deploy/router.sh" stop "$ROUTER_PID"' EXIT
sleep 1

echo "# $(uptime)"
for key in info solve; do
  "$RUST_BIN/examples/latency" "$ENDPOINT" "$N" "$key"
  "$RUST_BIN/examples/latency" "$ROUTER_ZENOH" "$N" "$key" | sed 's/^rust/rust via zenohd/'
  "$C_BIN/latency" "$ENDPOINT" "$N" "$key"
  (cd "$GO_DIR" && CGO_LDFLAGS="-L$RUST_BIN -Wl,-rpath,$RUST_BIN" ALLOCSVC_CONNECT="$ENDPOINT" \
    go test -run XXX -bench "^Benchmark${key^}\$" -benchtime "${N}x" 2>/dev/null |
    awk -v k="$key" '/^Benchmark/ {printf "go %s: n=%s mean=%.3f ms (go test -bench)\n", k, $2, $3 / 1e6}')
  (cd "$TS_DIR" && node --experimental-websocket --experimental-wasm-modules --no-warnings \
    dist/tools/latency.js "ws/$ROUTER_WS" "$N" "$key")
  python3 - "$ENDPOINT" "$ROUTER_REST" "$N" "$key" <<'EOF'
import http.client, json, sys, time
from allocsvc import Client

endpoint, rest, n, key = sys.argv[1], sys.argv[2], int(sys.argv[3]), sys.argv[4]
request = {} if key == "info" else {
    "load": {"mass": 10, "inertia": [[0.1, 0, 0], [0, 0.2, 0], [0, 0, 0.3]]},
    "arms": [{"name": "left", "grapple": {"position": [0.3, 0, 0]}},
             {"name": "right", "grapple": {"position": [-0.3, 0, 0]}}]}

def report(name, f):
    for _ in range(20):
        f()
    ms = []
    for _ in range(n):
        t = time.perf_counter()
        f()
        ms.append((time.perf_counter() - t) * 1e3)
    ms.sort()
    q = lambda p: ms[round((len(ms) - 1) * p)]
    print(f"{name} {key}: n={n} p50={q(.5):.3f} p90={q(.9):.3f} p99={q(.99):.3f} max={q(1):.3f} ms")

with Client(connect=[endpoint]) as client:
    report("python", lambda: client.query(key, request))
conn = http.client.HTTPConnection(rest.split(":")[0], int(rest.split(":")[1]))
body = json.dumps(request)
def http_get():
    conn.request("GET", f"/allocsvc/{key}", body=body, headers={"Content-Type": "application/json"})
    assert json.loads(conn.getresponse().read())[0]["key"] != "ERROR"
report("http (keep-alive)", http_get)
EOF
done
