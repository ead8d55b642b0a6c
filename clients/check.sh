#!/usr/bin/env bash
# The ecosystem checks of the clients, as each ecosystem's users run them; after
# clients/build.sh (it reuses its caches). Prints one line per check and its wall time; exits
# non-zero if any failed.
#
#   clients/check.sh [rust|c|go|typescript]...   default: all four
#
#   rust        cargo fmt --check; cargo clippy -D warnings (every target of the client, the C
#               ABI, the vector runner); cargo package of allocsvc-client (no warning allowed)
#   c           every .c with gcc -std=c11 -Wall -Wextra -Wpedantic -Werror and no defines; the
#               example built through pkg-config against an install (shared and static); the
#               SONAME; the exported symbols are exactly those of allocsvc.map
#   go          gofmt -l, go vet, the module's header is allocsvc.h, `go get` of the module
#               from a local module proxy builds the example in a fresh module
#   typescript  tsc --strict --noEmit, npm pack --dry-run ships exactly dist/src, README, LICENSE
set -uo pipefail

HERE="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
eval "$("$HERE/build.sh" paths)"
LIB="$RUST_BIN"
TMP="$(mktemp -d)"
trap 'rm -rf "$TMP"' EXIT
status=0

check() {  # NAME COMMAND...: run, print "check: NAME ok|FAILED (N s)", keep the output on failure
  local name="$1" start=$SECONDS
  shift
  if "$@" >"$TMP/out" 2>&1; then
    echo "check: $name ok ($((SECONDS - start)) s)"
  else
    echo "check: $name FAILED ($((SECONDS - start)) s)"
    tail -40 "$TMP/out" | sed 's/^/    /'
    status=1
  fi
}

cargo_ws() { CARGO_TARGET_DIR="$(dirname "$RUST_BIN")" "$HERE/cargo-workspace.sh" "$@"; }

RUST_PACKAGES=(-p allocsvc-client -p allocsvc-conformance -p allocsvc-c)

rust_fmt() { cargo_ws fmt --check "${RUST_PACKAGES[@]}"; }

clippy() { cargo_ws clippy --release --locked --all-targets "${RUST_PACKAGES[@]}" -- -D warnings; }

package() {  # cargo package must not warn (metadata, readme, files)
  cargo_ws package --no-verify --locked -p allocsvc-client 2>&1 | tee "$TMP/package"
  ! grep -q '^warning' "$TMP/package"
}

c_strict() {
  local file
  for file in "$HERE"/c/*.c; do
    gcc -std=c11 -Wall -Wextra -Wpedantic -Werror -fsyntax-only -I "$HERE/c/include" \
      -I "$HERE/c" "$file" || return 1
  done
}

c_install() {  # install into a prefix, then build the example as a user would
  local prefix="$TMP/prefix"
  "$HERE/build.sh" install "$prefix" || return 1
  export PKG_CONFIG_PATH="$prefix/lib/pkgconfig"
  # shellcheck disable=SC2046
  gcc -std=c11 -Wall -Wextra -Wpedantic -Werror -o "$TMP/example" "$HERE/c/example.c" \
    $(pkg-config --cflags --libs allocsvc) -Wl,-rpath,"$prefix/lib" || return 1
  readelf -d "$TMP/example" | grep -q 'NEEDED.*\[liballocsvc.so.0\]' || return 1
  # shellcheck disable=SC2046
  gcc -std=c11 -o "$TMP/example-static" "$HERE/c/example.c" \
    $(pkg-config --cflags allocsvc) "$prefix/lib/liballocsvc.a" \
    $(pkg-config --libs-only-l --static allocsvc | sed 's/-lallocsvc//') || return 1
  ! readelf -d "$TMP/example-static" | grep -q liballocsvc
}

c_symbols() {
  readelf -d "$LIB/liballocsvc.so" | grep -q 'SONAME.*\[liballocsvc.so.0\]' || return 1
  diff <(nm -D --defined-only "$LIB/liballocsvc.so" | awk '{print $3}' | sed 's/@.*//' | sort) \
    <(sed -n 's/^ *\(allocsvc_[a-z_]*\);$/\1/p' "$HERE/c/allocsvc.map" | sort)
}

go_fmt() { [[ -z "$(cd "$HERE/go" && gofmt -l .)" ]] || { (cd "$HERE/go" && gofmt -l .); return 1; }; }
go_vet() { (cd "$HERE/go" && PKG_CONFIG_PATH="$PKG_CONFIG_DIR" go vet ./...); }
go_header() { cmp "$HERE/c/include/allocsvc.h" "$HERE/go/allocsvc/allocsvc.h"; }

go_get() {  # the module through a file:// proxy, as `go get` fetches it, into a fresh module
  local module version=v0.1.0 proxy="$TMP/goproxy"
  module="$(sed -n 's/^module //p' "$HERE/go/go.mod")"
  mkdir -p "$proxy/$module/@v" "$TMP/user"
  python3 - "$HERE/go" "$proxy/$module/@v/$version.zip" "$module@$version" <<'PY' || return 1
import pathlib, sys, zipfile
root, out, prefix = pathlib.Path(sys.argv[1]), sys.argv[2], sys.argv[3]
with zipfile.ZipFile(out, "w") as z:
    for path in sorted(root.rglob("*")):
        if path.is_file():
            z.write(path, f"{prefix}/{path.relative_to(root)}")
PY
  cp "$HERE/go/go.mod" "$proxy/$module/@v/$version.mod"
  echo "{\"Version\":\"$version\",\"Time\":\"2026-01-01T00:00:00Z\"}" >"$proxy/$module/@v/$version.info"
  echo "$version" >"$proxy/$module/@v/list"
  sed -n '/^func Example()/,/^}/p' "$HERE/go/allocsvc/example_test.go" |
    sed 's/^func Example()/func main()/' >"$TMP/body.go"
  { printf 'package main\n\nimport (\n\t"context"\n\t"errors"\n\t"fmt"\n\n\t"%s/allocsvc"\n)\n\n' "$module"
    cat "$TMP/body.go"; } >"$TMP/user/main.go"
  (cd "$TMP/user" && go mod init example.com/user >/dev/null 2>&1 &&
    GOPROXY="file://$proxy" GOSUMDB=off GOFLAGS=-mod=mod GONOSUMDB="*" \
      PKG_CONFIG_PATH="$PKG_CONFIG_DIR" go get "$module/allocsvc@$version" &&
    PKG_CONFIG_PATH="$PKG_CONFIG_DIR" GOFLAGS=-mod=mod go build -o "$TMP/user/example" .)
}

ts_strict() { (cd "$TS_DIR" && npx --no-install tsc -p . --strict --noEmit); }

ts_pack() {  # the files npm would publish: the compiled library, README, LICENSE, package.json
  (cd "$TS_DIR" && npm pack --dry-run --json --ignore-scripts 2>/dev/null) |
    python3 -c '
import json, sys
files = sorted(f["path"] for f in json.load(sys.stdin)[0]["files"])
bad = [f for f in files if not (f.startswith("dist/src/") or f in ("README.md", "LICENSE", "package.json"))]
need = {"README.md", "LICENSE", "package.json", "dist/src/index.js", "dist/src/index.d.ts"}
print("\n".join(files))
sys.exit(1 if bad or not need <= set(files) else 0)'
}

steps=("$@")
[[ ${#steps[@]} -gt 0 ]] || steps=(rust c go typescript)
total=$SECONDS
for step in "${steps[@]}"; do
  case "$step" in
    rust)
      check "rust cargo fmt --check" rust_fmt
      check "rust clippy -D warnings" clippy
      check "rust cargo package" package
      ;;
    c)
      check "c -std=c11 -Wall -Wextra -Wpedantic" c_strict
      check "c SONAME and symbol list" c_symbols
      check "c install, pkg-config, shared and static" c_install
      ;;
    go)
      check "go gofmt -l" go_fmt
      check "go vet" go_vet
      check "go header is allocsvc.h" go_header
      check "go get from a module proxy" go_get
      ;;
    typescript | ts) check "typescript tsc --strict" ts_strict; check "typescript npm pack files" ts_pack ;;
    *) sed -n '2,16p' "$0" >&2; exit 2 ;;
  esac
done
echo "check: all took $((SECONDS - total)) s"
exit $status
