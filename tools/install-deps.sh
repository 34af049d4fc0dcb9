#!/usr/bin/env bash
# Installs every Debian 12 package tvp needs to build, test and benchmark.
# Idempotent: packages already present are left alone. Called by the README
# commands and by .ci/run; run as root or with sudo available.
#   tools/install-deps.sh           the native build, tests and benchmarks
#   tools/install-deps.sh --cross   also the board (aarch64) build: cross compiler,
#                                   qemu-user, mmdebstrap (tools/make-sysroot.sh), lintian
set -euo pipefail

packages=(
  build-essential cmake ninja-build pkg-config git
  libopencv-dev libeigen3-dev libgeographiclib-dev
  libgtest-dev libgmock-dev libbenchmark-dev
  libcli11-dev libtomlplusplus-dev nlohmann-json3-dev
  libsystemd-dev libcamera-dev libapriltag-dev
  # Recordings: FFmpeg's libraries (decode to luma, FFV1/H.264/H.265 encode; libavcodec59
  # brings libx264 and libx265) and zstd for the search-region mode.
  libavformat-dev libavcodec-dev libavutil-dev libzstd-dev
  python3 python3-venv
  gpsd gpsd-clients socat
  clang libclang-rt-14-dev
  valgrind
  # The V4L2 test against the kernel's vivid driver boots a Debian kernel under QEMU
  # (tests/capture/vm; CTest label vm).
  qemu-system-x86 busybox-static cpio xz-utils
)
if [ "${1:-}" = "--cross" ]; then
  packages+=(crossbuild-essential-arm64 qemu-user mmdebstrap lintian)
fi

missing=()
for p in "${packages[@]}"; do
  if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed"; then
    missing+=("$p")
  fi
done

if [ ${#missing[@]} -eq 0 ]; then
  exit 0
fi

SUDO=""
if [ "$(id -u)" -ne 0 ]; then SUDO="sudo"; fi
echo "tvp: installing ${#missing[@]} Debian packages: ${missing[*]}" >&2
export DEBIAN_FRONTEND=noninteractive
$SUDO apt-get update -q
$SUDO apt-get install -y -q --no-install-recommends "${missing[@]}"
# gpsd's package enables a system service; tests start their own gpsd instances.
$SUDO systemctl disable --now gpsd.socket gpsd.service >/dev/null 2>&1 || true
