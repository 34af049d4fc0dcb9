#!/usr/bin/env bash
# Runs a V4L2 test program of ours inside a QEMU guest with the kernel's vivid driver, through
# the vivid-vm tool (../shared/tools/vivid-vm next to the repository: its README).
#
#   run-vm-test.sh TEST_BIN VIVID_VM_DIR WORK_DIR [test arguments]
#
# Exit: the guest program's verdict (0 = every check passed, 1 = a check failed or the guest
# died mid-test), or 77 = skipped, with the reason on stdout: the tool is absent, the host
# cannot run the x86-64 guest, or the VM never reached our program (no QEMU, no network for
# the one-time kernel download). A skip is never a pass: CTest reports it as skipped.
set -uo pipefail
bin=$1 tool=$2 work=$3
shift 3
skip() { echo "SKIP: $*"; exit 77; }

script=$tool/run-vivid-test.sh
[ -x "$script" ] || skip "vivid-vm tool not found at $tool (this checkout has no ../shared/tools)"
[ "$(uname -m)" = x86_64 ] || skip "the vivid VM boots an x86-64 Debian kernel; this host is $(uname -m)"
if ! command -v qemu-system-x86_64 >/dev/null && [ "$(id -u)" -ne 0 ]; then
  skip "qemu-system-x86_64 is not installed and installing it needs root (apt-get install qemu-system-x86)"
fi
[ -x "$bin" ] || { echo "FAIL: test program $bin not built"; exit 1; }

mkdir -p "$work"
# The downloaded kernel (~110 MB) is shared by every build tree of this user.
cache=${TVP_VIVID_CACHE:-${XDG_CACHE_HOME:-$HOME/.cache}/tvp/vivid-vm}
mkdir -p "$cache"
[ -e "$work/cache" ] || ln -s "$cache" "$work/cache"

log=$work/run-vivid-test.log
console=$work/run/console.log
rm -f "$console"
start=$(date +%s)
WORK=$work TEST_BIN=$bin TEST_ARGS="$*" "$script" >"$log" 2>&1
rc=$?
echo "vivid-vm: rc=$rc after $(( $(date +%s) - start )) s (log $log, guest console $console)"

if ! grep -aq V4L2VM_TEST_START "$console" 2>/dev/null; then
  tail -n 15 "$log"
  skip "the VM did not reach the test program (QEMU could not run or the kernel could not be fetched; see above)"
fi
# The guest's own lines: checks, measurements, the capture library's log.
grep -a -E '^(PASS|FAIL|SKIP|  |node |offers:|control:|VIVID_TEST)' "$console"
if ! grep -aq V4L2VM_TEST_END "$console"; then
  echo "FAIL: the guest stopped before the test program finished"
  tail -n 30 "$console"
  exit 1
fi
if [ "$rc" -ne 0 ] || ! grep -aq '^VIVID_TEST PASS' "$console"; then
  echo "FAIL: guest test failed (vivid-vm rc=$rc)"
  grep -a -A40 V4L2VM_TEST_END "$console" | tail -n 40
  exit 1
fi
exit 0
