#!/usr/bin/env bash
# Build the allocsvc clients (and the router) with caches outside the clone.
#
#   clients/build.sh [all|rust|c|go|typescript|router]...   default: all
#   clients/build.sh paths                               print NAME=path lines, build nothing
#   clients/build.sh install PREFIX                      install the C library (DESTDIR honoured)
#
#   rust        allocsvc-query, allocsvc-vectors, liballocsvc.so.0 and .a, allocsvc.pc
#               (cargo, release, --locked)
#   c           the C example, test and vector runner over liballocsvc.so (gcc, plain C11)
#   go          the Go package (cgo over liballocsvc.so) and its vector runner
#   typescript  npm ci + tsc in clients/typescript
#   router      zenohd + REST and remote-api plugins (deploy/router.sh build)
#
# Caches: ALLOCSVC_CACHE (default $HOME/.cache/allocsvc) holds the cargo target directories
# (clients-target/, router-target/) and the C binaries; a second run only relinks what changed.
# cargo builds a copy of the workspace kept in $ALLOCSVC_CACHE/src (clients/cargo-workspace.sh):
# a fresh clone, or a commit that leaves the Rust sources alone, rebuilds nothing.
# Each step prints its wall time on stderr.
set -euo pipefail

HERE="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
ROOT="$(cd "$HERE/.." && pwd)"
CACHE="${ALLOCSVC_CACHE:-$HOME/.cache/allocsvc}"
TARGET="${ALLOCSVC_CLIENTS_TARGET:-$CACHE/clients-target}"
CBIN="$TARGET/c"

paths() {
  echo "RUST_BIN=$TARGET/release"
  echo "ALLOCSVC_QUERY=$TARGET/release/allocsvc-query"
  echo "ALLOCSVC_VECTORS_BIN=$TARGET/release/allocsvc-vectors"
  echo "LIBALLOCSVC=$TARGET/release/liballocsvc.so"
  echo "PKG_CONFIG_DIR=$TARGET/release/pkgconfig"
  echo "C_BIN=$CBIN"
  echo "C_VECTORS_BIN=$CBIN/allocsvc_vectors_c"
  echo "GO_VECTORS_BIN=$TARGET/go/allocsvc-vectors-go"
  echo "GO_DIR=$HERE/go"
  echo "TS_DIR=$HERE/typescript"
  echo "TS_VECTORS_JS=$HERE/typescript/dist/tools/vectors-cli.js"
  "$ROOT/deploy/router.sh" paths
}

timed() {
  local name="$1" start=$SECONDS
  shift
  "$@"
  echo "build.sh: $name took $((SECONDS - start)) s" >&2
}

build_rust() {
  command -v cargo >/dev/null || { echo "build.sh: cargo not found" >&2; return 1; }
  # One invocation: the C ABI crate links the same allocsvc-client build; --all-targets also
  # builds the examples (latency, solve) and the unit-test binary tests/clients runs.
  CARGO_TARGET_DIR="$TARGET" "$HERE/cargo-workspace.sh" build --release --locked --all-targets \
    -p allocsvc-client -p allocsvc-conformance -p allocsvc-c >&2
  # The loader looks for the SONAME; pkg-config finds the build tree through PKG_CONFIG_DIR.
  # The header is copied beside the library it was built with, so the cache's allocsvc.pc
  # names no clone (a clone that built it may be gone, or another clone may use the cache).
  ln -sfn liballocsvc.so "$TARGET/release/liballocsvc.so.$(c_version major)"
  install -d "$TARGET/release/include"
  install -m 644 "$HERE/c/include/allocsvc.h" "$TARGET/release/include/allocsvc.h"
  write_pc "$TARGET/release" "$TARGET/release/include" "$TARGET/release/pkgconfig/allocsvc.pc"
}

c_version() {  # [major]: the version include/allocsvc.h states (build.rs checks Cargo's agrees)
  local version
  version="$(sed -n 's/^#define ALLOCSVC_VERSION "\(.*\)"$/\1/p' "$HERE/c/include/allocsvc.h")"
  [[ "${1:-}" == major ]] && version="${version%%.*}"
  echo "$version"
}

write_pc() {  # LIBDIR INCLUDEDIR OUT: allocsvc.pc from c/allocsvc.pc.in
  mkdir -p "$(dirname "$3")"
  sed -e "s|@PREFIX@|$(dirname "$1")|" -e "s|@LIBDIR@|$1|" -e "s|@INCLUDEDIR@|$2|" \
    -e "s|@VERSION@|$(c_version)|" "$HERE/c/allocsvc.pc.in" >"$3"
}

install_c() {  # PREFIX: lib/liballocsvc.so.X.Y.Z (+ .so.X, .so), lib/liballocsvc.a, header, .pc
  local prefix="${1:?install needs a PREFIX}" version major lib="$TARGET/release"
  [[ -f "$lib/liballocsvc.so" && -f "$lib/liballocsvc.a" ]] || build_rust
  version="$(c_version)" major="$(c_version major)"
  local libdir="${DESTDIR:-}$prefix/lib" includedir="${DESTDIR:-}$prefix/include"
  install -d "$libdir/pkgconfig" "$includedir"
  install -m 755 "$lib/liballocsvc.so" "$libdir/liballocsvc.so.$version"
  ln -sfn "liballocsvc.so.$version" "$libdir/liballocsvc.so.$major"
  ln -sfn "liballocsvc.so.$major" "$libdir/liballocsvc.so"
  install -m 644 "$lib/liballocsvc.a" "$libdir/liballocsvc.a"
  install -m 644 "$HERE/c/include/allocsvc.h" "$includedir/allocsvc.h"
  write_pc "$prefix/lib" "$prefix/include" "$libdir/pkgconfig/allocsvc.pc"
  echo "build.sh: installed liballocsvc $version under ${DESTDIR:-}$prefix" >&2
}

build_c() {
  command -v gcc >/dev/null || { echo "build.sh: gcc not found" >&2; return 1; }
  [[ -f "$TARGET/release/liballocsvc.so" ]] || build_rust
  mkdir -p "$CBIN"
  local lib="$TARGET/release" src="$HERE/c"
  # Plain C11, no feature-test macros: what a user's strict build sees.
  local cc=(gcc -std=c11 -O2 -Wall -Wextra -Wpedantic -Werror -I "$src/include" -I "$src")
  local link=(-L "$lib" -Wl,-rpath,"$lib" -lallocsvc -lm)
  "${cc[@]}" -o "$CBIN/example" "$src/example.c" "${link[@]}"
  "${cc[@]}" -o "$CBIN/test_allocsvc" "$src/test_allocsvc.c" "$src/json.c" "${link[@]}"
  "${cc[@]}" -o "$CBIN/allocsvc_vectors_c" "$src/vectors.c" "$src/json.c" "${link[@]}"
  "${cc[@]}" -o "$CBIN/latency" "$src/latency.c" "${link[@]}"
}

build_go() {
  command -v go >/dev/null || { echo "build.sh: go not found" >&2; return 1; }
  [[ -f "$TARGET/release/pkgconfig/allocsvc.pc" ]] || build_rust
  local lib="$TARGET/release"
  mkdir -p "$TARGET/go"
  # pkg-config finds liballocsvc (the build tree's allocsvc.pc); the rpath finds it at run time.
  (cd "$HERE/go" && CGO_ENABLED=1 PKG_CONFIG_PATH="$lib/pkgconfig" CGO_LDFLAGS="-Wl,-rpath,$lib" \
    go build -o "$TARGET/go/allocsvc-vectors-go" ./cmd/allocsvc-vectors-go)
}

build_typescript() {
  command -v npm >/dev/null || { echo "build.sh: npm not found" >&2; return 1; }
  cd "$HERE/typescript"
  if [[ ! -d node_modules || package-lock.json -nt node_modules ]]; then
    npm ci --no-audit --no-fund --prefer-offline >&2
    touch node_modules
  fi
  rm -rf dist  # tsc leaves the outputs of deleted sources behind
  npx --no-install tsc -p . >&2
  cd - >/dev/null
}

build_router() {
  "$ROOT/deploy/router.sh" build >/dev/null
}

steps=("$@")
[[ ${#steps[@]} -gt 0 ]] || steps=(all)
for step in "${steps[@]}"; do
  case "$step" in
    all)
      timed rust build_rust
      timed c build_c
      timed go build_go
      timed typescript build_typescript
      timed router build_router
      ;;
    rust) timed rust build_rust ;;
    c) timed c build_c ;;
    go) timed go build_go ;;
    typescript | ts) timed typescript build_typescript ;;
    router) timed router build_router ;;
    paths) paths ;;
    install) install_c "${steps[1]:-}"; break ;;
    *) sed -n '2,13p' "$0" >&2; exit 2 ;;
  esac
done
