#!/usr/bin/env bash
# CI stage for the board (aarch64), called by .ci/run after the native tests:
#   1. the Debian 12 arm64 sysroot (tools/make-sysroot.sh; cached between runs),
#   2. the whole project cross-built with the `aarch64` preset,
#   3. its tests run under qemu-aarch64 (`ctest --preset aarch64`; the labels it leaves
#      out, and why, are in the README, "Running on the board"),
#   4. flights rendered by the native tvp-sim, replayed by the native and by the aarch64
#      tvp-replay: fixes.csv, nmea.txt and mavlink.bin are compared; each file's identity
#      is printed, and any difference must be within tools/compare-replays.py's
#      tolerances with the same discrete decisions (README, "Tests under emulation"),
#   5. the arm64 .deb: built by CPack (dependencies from dpkg-shlibdeps), lintian without
#      errors, installed with `dpkg --root` into a copy of the sysroot, and its programs
#      run from there under qemu; the amd64 .deb from build/ci, lintian without errors.
# Prints the time of each step. Needs build/ci (tools/run-tests.sh) for step 4.
set -euo pipefail
cd "$(dirname "$0")/.."
tools/install-deps.sh --cross

t0=$(date +%s)
lap() { echo "=== aarch64: $1 took $(( $(date +%s) - t0 )) s"; t0=$(date +%s); }

TVP_SYSROOT=$(tools/make-sysroot.sh)
export TVP_SYSROOT
lap "sysroot ($TVP_SYSROOT)"

cmake --preset aarch64
cmake --build --preset aarch64
lap "cross build"

ctest --preset aarch64
lap "tests under qemu-aarch64"

# Same recordings, two builds. Rendered natively (rendering under emulation takes
# minutes per flight and would test the renderer, not the product).
qemu=(qemu-aarch64 -L "$TVP_SYSROOT")
sim=build/ci/tools/tvp-sim/tvp-sim
replay_native=build/ci/tools/tvp-replay/tvp-replay
replay_arm=build/aarch64/tools/tvp-replay/tvp-replay
[ -x "$sim" ] && [ -x "$replay_native" ] || { cmake --preset ci >/dev/null && cmake --build --preset ci --target tvp-sim tvp-replay; }
work=build/aarch64/cross-replay
rm -rf "$work"
mkdir -p "$work"
flights=(
  "landing|--scenario landing --start-height-m 60 --end-height-m 0.3 --width 640 --height 360 --duration-s 6 --max-supersample 3 --noise-model paper --seed 14|--set smoothing.step_v_m=2.0"
  "leave|--scenario leave --height-m 20 --width 320 --height 180 --duration-s 12 --seed 16|"
  "hover220|--scenario hover --height-m 220 --width 1920 --height 1080 --duration-s 1 --noise-model paper --rock-deg 2 --rock-hz 0.3 --seed 12|--set outputs.mavlink.vision_position=true"
)
status=0
for f in "${flights[@]}"; do
  IFS='|' read -r name sim_args replay_args <<<"$f"
  # shellcheck disable=SC2086  # the argument strings are word lists
  "$sim" $sim_args --out "$work/$name" > "$work/$name.sim.log" 2>&1
  # shellcheck disable=SC2086
  "$replay_native" "$work/$name" --out "$work/$name.x86_64" --quiet $replay_args
  # shellcheck disable=SC2086
  "${qemu[@]}" "$replay_arm" "$work/$name" --out "$work/$name.aarch64" --quiet $replay_args
  echo "$name: x86-64 vs aarch64"
  python3 tools/compare-replays.py --tolerant "$work/$name.x86_64" "$work/$name.aarch64" || status=1
done
[ "$status" -eq 0 ] || { echo "aarch64: replays differ from x86-64 beyond the tolerances (see above)"; exit 1; }
lap "replays x86-64 vs aarch64"

# The packages. deb_of BUILD_DIR ARCH: builds BUILD_DIR/tvp_*_ARCH.deb with CPack, prints
# its Depends, checks it with lintian (no errors), and prints its path last.
deb_of() {
  rm -f "$1"/tvp_*.deb
  (cd "$1" && cpack -G DEB > cpack.log 2>&1) || { cat "$1/cpack.log" >&2; return 1; }
  local deb
  deb=$(ls "$1"/tvp_*_"$2".deb) || return 1
  echo "$deb: Depends: $(dpkg-deb -f "$deb" Depends)" >&2
  # Every program links libc and OpenCV: an empty Depends means dpkg-shlibdeps found
  # nothing (CPack passes --ignore-missing-info), not that nothing is needed.
  dpkg-deb -f "$deb" Depends | grep -q "libc6" || { echo "$deb: no computed Depends" >&2; return 1; }
  # (set -e does not reach into $(...): each failure returns explicitly)
  lintian --fail-on error --suppress-tags no-manual-page "$deb" >&2 || return 1
  echo "$deb"
}
deb=$(deb_of build/aarch64 arm64)
# dpkg --root into a hard-linked copy of the sysroot (dpkg replaces files by rename, so
# the cached sysroot is not modified): checks the Depends against what the sysroot holds.
root=$(mktemp -d "$(dirname "$TVP_SYSROOT")/.deb-check.XXXXXX")
trap 'rm -rf "$root"' EXIT
cp -al "$TVP_SYSROOT/." "$root/"
# The maintainer scripts run on the host with DPKG_ROOT set (an arm64 /bin/sh cannot run
# here); the postinst honours it.
dpkg --root="$root" --force-not-root --force-script-chrootless --log=/dev/null -i "$deb"
dpkg --root="$root" -s tvp | grep -q "^Status: install ok installed"
dpkg-deb -I "$deb" conffiles | grep -qx /etc/tvp/tvpd.toml
for prog in tvp-replay tvp-sim tvp-target tvp-budget; do
  qemu-aarch64 -L "$root" "$root/usr/bin/$prog" --help > /dev/null
done
qemu-aarch64 -L "$root" "$root/usr/bin/tvp-budget" --json > /dev/null
lap "arm64 package (lintian, dpkg --root, programs run from it)"

# The amd64 package from the native build: the same rules.
deb_of build/ci amd64 > /dev/null
lap "amd64 package (lintian)"
