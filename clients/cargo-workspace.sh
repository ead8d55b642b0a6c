#!/usr/bin/env bash
# Run cargo on a copy of the Rust workspace kept in the cache, so that its builds survive a
# fresh clone.
#
#   clients/cargo-workspace.sh SUBCOMMAND [ARGS]...   e.g. build --release --locked -p allocsvc-c
#   clients/cargo-workspace.sh path                   print the copy's workspace directory
#
# The workspace (clients/Cargo.toml, Cargo.lock, clients/rust, clients/c, deploy/zenohd,
# deploy/zenoh-plugin-remote-api) is copied to $ALLOCSVC_CACHE/src (default
# $HOME/.cache/allocsvc/src), file by file and only where the content differs, and cargo runs
# there with --manifest-path added after SUBCOMMAND. Why not build in the clone: cargo keys
# the artefacts of a path crate by where it lives and rebuilds a file newer than its output
# (every file of a fresh clone is), and the remote-api plugin's version string comes from the
# git-version crate, which runs `git describe` in the crate's directory and makes the build
# depend on that clone's .git/index and .git/logs/HEAD (every commit would rebuild it). The
# copy stays at one place, keeps the times of unchanged files, and is outside any repository
# (GIT_CEILING_DIRECTORIES stops git at the cache), so the plugin reports v1.10.2, as the
# crates.io REST plugin does. Compiler messages name files under $ALLOCSVC_CACHE/src: edit
# them in the clone, the next run copies them over.
#
# One build at a time per cache: the copy and the cargo run hold $ALLOCSVC_CACHE/src.lock (flock).
set -euo pipefail

HERE="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
ROOT="$(cd "$HERE/.." && pwd)"
CACHE="${ALLOCSVC_CACHE:-$HOME/.cache/allocsvc}"
SRC="$CACHE/src"
MEMBERS=(clients/rust clients/c deploy/zenohd deploy/zenoh-plugin-remote-api)
FILES=(clients/Cargo.toml clients/Cargo.lock)

copy_if_changed() {  # relative path: copy ROOT/path to SRC/path unless the content is equal
  local from="$ROOT/$1" to="$SRC/$1"
  if ! cmp -s "$from" "$to"; then
    mkdir -p "$(dirname "$to")"
    cp "$from" "$to"  # a new time only for a changed file: cargo rebuilds only what changed
  fi
}

sync() {
  local member file
  for file in "${FILES[@]}"; do copy_if_changed "$file"; done
  for member in "${MEMBERS[@]}"; do
    [[ -d "$ROOT/$member" ]] || { echo "cargo-workspace.sh: $ROOT/$member missing" >&2; exit 1; }
    while IFS= read -r -d '' file; do
      copy_if_changed "$member/${file#./}"
    done < <(cd "$ROOT/$member" && find . -path ./target -prune -o -type f -print0)
    if [[ -d "$SRC/$member" ]]; then  # files deleted in the clone go from the copy too
      while IFS= read -r -d '' file; do
        [[ -e "$ROOT/$member/${file#./}" ]] || rm -f "$SRC/$member/${file#./}"
      done < <(cd "$SRC/$member" && find . -type f -print0)
    fi
  done
}

case "${1:-}" in
  path) echo "$SRC/clients"; exit 0 ;;
  "" | -*) sed -n '2,6p' "$0" >&2; exit 2 ;;
esac
command -v cargo >/dev/null || { echo "cargo-workspace.sh: cargo not found" >&2; exit 1; }
mkdir -p "$SRC"
exec 9>"$SRC.lock"
if command -v flock >/dev/null; then flock 9; fi
sync
subcommand="$1"
shift
GIT_CEILING_DIRECTORIES="$CACHE${GIT_CEILING_DIRECTORIES:+:$GIT_CEILING_DIRECTORIES}" \
  cargo "$subcommand" --manifest-path "$SRC/clients/Cargo.toml" "$@"
