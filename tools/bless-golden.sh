#!/usr/bin/env bash
# Re-bless the golden byte streams after an intended change: replays every recording under
# tests/golden/ with the real tvp-replay (nothing is re-rendered) and overwrites its
# expected/fixes.csv, nmea.txt and mavlink.bin. Commit the resulting diff together with the
# change that caused it, so that the history shows what the flight controller now receives.
#
#   tools/bless-golden.sh [BUILD_DIR]        (default build/ci; tvp-replay is built first)
set -euo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
build="${1:-$root/build/ci}"
if [[ ! -f "$build/CMakeCache.txt" ]]; then
  echo "bless-golden.sh: $build is not a configured build directory (cmake --preset ci)" >&2
  exit 1
fi
cmake --build "$build" --target tvp-replay -j 2 >/dev/null
replay="$build/tools/tvp-replay/tvp-replay"
tmp="$(mktemp -d)"
trap 'rm -rf "$tmp"' EXIT
for rec in "$root"/tests/golden/*/; do
  rec="${rec%/}"
  [[ -f "$rec/frames.csv" ]] || continue
  name="$(basename "$rec")"
  "$replay" "$rec" --quiet --out "$tmp/$name"
  mkdir -p "$rec/expected"
  for f in fixes.csv nmea.txt mavlink.bin; do cp "$tmp/$name/$f" "$rec/expected/$f"; done
  echo "blessed $name: $(wc -l < "$rec/expected/fixes.csv") fixes.csv lines, $(stat -c %s "$rec/expected/nmea.txt") nmea.txt bytes, $(stat -c %s "$rec/expected/mavlink.bin") mavlink.bin bytes"
done
if git -C "$root" rev-parse --is-inside-work-tree >/dev/null 2>&1; then
  git -C "$root" --no-pager diff --stat -- tests/golden
fi
