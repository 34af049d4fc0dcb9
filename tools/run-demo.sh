#!/usr/bin/env bash
# The main job, end to end on a laptop: install the dependencies, build the release
# preset, render a short demo landing with tvp-sim (60 m -> 0.3 m through the big/small
# target switch, 1280x720) unless it is already there, replay it with tvp-replay against
# the renderer's exact truth, and print the accuracy summary and where the plots are.
#
# Usage: tools/run-demo.sh [extra tvp-replay options, e.g. --set smoothing.mode=paper_step]
set -euo pipefail
cd "$(dirname "$0")/.."

tools/install-deps.sh
cmake --preset release
# Only the two programs the demo runs (the tests are the other command's business).
cmake --build --preset release --target tvp-sim tvp-replay

bin=build/release/tools
rec=build/demo/landing
out=build/demo/landing-replay

# .rendered marks a finished render (an interrupted one is rendered again).
if [ ! -f "$rec/.rendered" ]; then
  echo "tvp: rendering the demo landing into $rec (once) ..." >&2
  rm -rf "$rec"
  mkdir -p build/demo
  # 5 s instead of a real minute keeps the render short; --max-supersample 3 is plenty
  # for 1280x720 and makes the close-up frames much cheaper.
  "$bin/tvp-sim/tvp-sim" --scenario landing --start-height-m 60 --end-height-m 0.3 \
    --width 1280 --height 720 --duration-s 5 --max-supersample 3 --seed 4 \
    --threads "$(nproc)" --out "$rec"
  touch "$rec/.rendered"
fi

# The compressed landing descends at up to ~50 m/s high up; the smoother predicts the
# motion (constant-velocity Kalman filter, heading by the FC's yaw change), so the
# defaults follow it.
"$bin/tvp-replay/tvp-replay" "$rec" --reference "$rec/truth.csv" --out "$out" \
  --video-out "$out/annotated.avi" "$@"

echo
echo "plots:    $out/north_east.png $out/error_histogram.png $out/error_vs_height.png"
echo "fixes:    $out/fixes.csv   summary: $out/summary.json ($out/summary.txt)"
echo "serial:   $out/nmea.txt (GPS port) $out/mavlink.bin (telemetry port): the bytes the FC would receive"
echo "video:    $out/annotated.avi"
