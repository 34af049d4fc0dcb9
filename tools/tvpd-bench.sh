#!/usr/bin/env bash
# tvpd on a bench without a camera or a flight controller (src/daemon/README.md, "Bench"):
# the file source plays a recording (tvp-sim renders one) at real-time pace, the FC
# simulator (tools/tvp-fc-sim) sits on one end of a socat pty pair as the telemetry port, a
# reader drains the NMEA pty, and after --seconds tvpd gets SIGTERM and prints its exit
# summary (frames, drops, latency exposure -> serial p50/p99/max, CPU per thread, peak RSS).
#
#   tools/tvpd-bench.sh [--build build/ci] [--seconds 20] [--hover-m 50] [--record]
#                       [--set section.key=value ...] RECORDING
#
# The configuration is the recording's config.toml with the file source, the two ptys and
# [daemon] file_clock = "start" (frames stamped as they arrive; the simulator flies a level
# hover at --hover-m on the host's clock), plus --set overrides. --record records into the
# bench's temporary directory ([recording] enabled). Needs socat and the build's pymavlink
# venv (cmake builds it: target tvp_mavlink_python).
set -euo pipefail

build=build/ci
seconds=20
hover_m=50
record=false
sets=()
rec=""
while [ $# -gt 0 ]; do
  case "$1" in
    --build) build=$2; shift 2 ;;
    --seconds) seconds=$2; shift 2 ;;
    --hover-m) hover_m=$2; shift 2 ;;
    --record) record=true; shift ;;
    --set) sets+=(--set "$2"); shift 2 ;;
    -h|--help) sed -n '2,16p' "$0"; exit 0 ;;
    *) rec=$1; shift ;;
  esac
done
[ -n "$rec" ] || { echo "usage: $0 [options] RECORDING (see --help)" >&2; exit 2; }
[ -f "$rec/config.toml" ] || { echo "$rec: no config.toml (not a recording directory)" >&2; exit 2; }
command -v socat >/dev/null || { echo "socat not installed (apt-get install socat)" >&2; exit 2; }
here=$(cd "$(dirname "$0")" && pwd)
tvpd=$build/tools/tvpd/tvpd
python=$build/pyenv/bin/python3
[ -x "$tvpd" ] || { echo "$tvpd: not built (cmake --build --preset ci --target tvpd)" >&2; exit 2; }
[ -x "$python" ] || { echo "$python: no pymavlink venv (cmake --build --preset ci --target tvp_mavlink_python)" >&2; exit 2; }

dir=$(mktemp -d /tmp/tvpd-bench-XXXXXX)
pids=()
cleanup() {
  for p in "${pids[@]}"; do kill "$p" 2>/dev/null || true; done
  wait 2>/dev/null || true
  [ -n "${TVP_KEEP_BENCH:-}" ] || rm -rf "$dir"
}
trap cleanup EXIT

socat pty,raw,echo=0,link="$dir/mav" pty,raw,echo=0,link="$dir/mav-fc" 2>"$dir/socat-mav.err" & pids+=($!)
socat pty,raw,echo=0,link="$dir/gps" pty,raw,echo=0,link="$dir/gps-peer" 2>"$dir/socat-gps.err" & pids+=($!)
for _ in $(seq 100); do [ -e "$dir/mav-fc" ] && [ -e "$dir/gps-peer" ] && break; sleep 0.05; done
cat "$dir/gps-peer" > "$dir/nmea.txt" & pids+=($!)
"$python" "$here/tvp-fc-sim/tvp-fc-sim.py" --port "$dir/mav-fc" --hover-m "$hover_m" --log "$dir/fc.jsonl" \
  >"$dir/fc-sim.out" 2>"$dir/fc-sim.err" & pids+=($!)
sleep 0.5

"$tvpd" --config "$rec/config.toml" \
  --set capture.source=file --set "capture.device=$(cd "$rec" && pwd)" --set capture.file_pace=realtime \
  --set "outputs.nmea.device=$dir/gps" --set "outputs.mavlink.device=$dir/mav" \
  --set daemon.file_clock=start --set recording.enabled=$record --set "recording.directory=$dir/rec" \
  --set recording.min_free_mb=10 "${sets[@]}" 2>"$dir/tvpd.err" &
tvpd_pid=$!
pids+=($tvpd_pid)
sleep "$seconds"
kill -TERM "$tvpd_pid"
rc=0
wait "$tvpd_pid" || rc=$?
grep -E '^<[0-9]>(daemon|serial|recording): ' "$dir/tvpd.err" | grep -Ev ': (tvpd .* starting|ready)' || true
echo "tvpd exit code $rc; NMEA bytes received $(wc -c < "$dir/nmea.txt")"
exit "$rc"
