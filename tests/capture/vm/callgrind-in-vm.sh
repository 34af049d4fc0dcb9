#!/usr/bin/env bash
# Instruction counts of the V4L2 backend's per-frame path (dequeue → luma view) against a
# real driver: vivid_bench runs under callgrind inside the vivid-vm guest, for GREY, NV12
# and YUYV at 1920x1080. Prints callgrind's inclusive count of Device::dequeue per frame.
#
#   tests/capture/vm/callgrind-in-vm.sh BUILD_DIR [VIVID_VM_DIR] [FRAMES]
#
# A measurement, not a test (src/capture/README.md, "Measured"). Needs valgrind on the host
# (tools/install-deps.sh); the guest gets a copy of it through the shared payload folder.
set -euo pipefail
build=$(readlink -f "$1")
here=$(cd "$(dirname "$0")" && pwd)
tool=${2:-$here/../../../../shared/tools/vivid-vm}
[ -d "$tool" ] || tool=$here/../../../../../shared/tools/vivid-vm
frames=${3:-6}
bin=$build/tests/capture/vivid_bench
[ -x "$bin" ] || { echo "build $bin first (cmake --build BUILD --target vivid_bench)"; exit 1; }
work=$build/tests/capture/vivid-vm-callgrind
pay=$work/payload
rm -rf "$pay" && mkdir -p "$pay/bin" "$pay/lib" "$pay/valgrind" "$pay/out"
cp "$bin" "$pay/bin/"
cp /usr/bin/valgrind.bin "$pay/bin/valgrind"
cp /usr/libexec/valgrind/callgrind-amd64-linux /usr/libexec/valgrind/vgpreload_core-amd64-linux.so \
   /usr/libexec/valgrind/default.supp "$pay/valgrind/"
for so in $(ldd "$bin" /usr/bin/valgrind.bin | awk '/=> \//{print $3} /ld-linux/{print $1}' | sort -u); do
  cp -L "$so" "$pay/lib/"
done
cat > "$pay/run.sh" <<'RUN'
#!/bin/sh
P=${0%/*}
export LD_LIBRARY_PATH=$P/lib VALGRIND_LIB=$P/valgrind
rc=0
for f in "GREY 1920x1080" "NV12 1920x1080" "YUYV 1920x1080"; do
  set -- $f
  "$P/bin/valgrind" --tool=callgrind --callgrind-out-file="$V4L2VM_OUT/callgrind.$1" \
    "$P/bin/vivid_bench" "$1" "$2" FRAMES || rc=1
done
exit $rc
RUN
sed -i "s/FRAMES/$frames/" "$pay/run.sh"
cache=${TVP_VIVID_CACHE:-${XDG_CACHE_HOME:-$HOME/.cache}/tvp/vivid-vm}  # shared with run-vm-test.sh
mkdir -p "$cache"
[ -e "$work/cache" ] || ln -s "$cache" "$work/cache"
WORK=$work MODE=9p PAYLOAD_DIR=$pay "$tool/run-vivid-test.sh" > "$work/log" 2>&1 || { tail -30 "$work/log"; exit 1; }
grep -a '^BENCH' "$work/run/console.log"
for f in GREY NV12 YUYV; do
  out=$pay/out/callgrind.$f
  ir=$(callgrind_annotate --inclusive=yes --threshold=100 "$out" 2>/dev/null | grep -m1 -E 'Device::dequeue' | awk '{gsub(",","",$1); print $1}')
  echo "callgrind $f 1920x1080: Device::dequeue ${ir:-?} instructions over $frames frames = $(( ${ir:-0} / frames )) per frame"
done
