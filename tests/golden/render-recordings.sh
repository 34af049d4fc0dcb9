#!/usr/bin/env bash
# How the two golden recordings were rendered (run once; the recordings are committed).
# Re-blessing after an intended change of the pipeline or the encoders does NOT need this:
# use tools/bless-golden.sh, which only replays. Re-render only to change the flights
# themselves, and then re-bless.
#
#   tests/golden/render-recordings.sh [BUILD_DIR]      (default build/ci)
#
# Frames are noise-free (--sensor-noise-dn 0) so that lossless FFV1 keeps both recordings
# under 2 MB together; the telemetry keeps the paper's noise model.
set -euo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
build="${1:-$here/../../build/ci}"
sim="$build/tools/tvp-sim/tvp-sim"
[[ -x "$sim" ]] || { echo "render-recordings.sh: $sim not built (cmake --build --preset ci --target tvp-sim)" >&2; exit 1; }
tmp="$(mktemp -d)"
trap 'rm -rf "$tmp"' EXIT

# landing: Zurich, geoid separation 47.4 m, every MAVLink output on; 12 m -> 2 m in 3 s at
# 10 frames/s through the big/small target switch.
cat > "$tmp/landing.toml" <<'TOML'
[survey]
lat_deg = 47.3977419
lon_deg = 8.5455938
alt_m = 535.25
heading_deg = 30.0

[outputs.nmea]
geoid_separation_m = 47.4

[outputs.mavlink]
geoid_separation_m = 47.4
vision_position = true
landing_target = true
TOML
rm -rf "$here/landing"
"$sim" --scenario landing --start-height-m 12 --end-height-m 2 --width 640 --height 360 --duration-s 3 --fps 10 \
  --sensor-noise-dn 0 --max-supersample 3 --seed 801 --config "$tmp/landing.toml" --out "$here/landing"

# leave: the target drifts out of view and back (invalid epochs), at the equator and the
# prime meridian (hemisphere changes), 6 s at 5 frames/s, default outputs.
rm -rf "$here/leave"
"$sim" --scenario leave --height-m 20 --width 640 --height 360 --duration-s 6 --fps 5 \
  --sensor-noise-dn 0 --seed 802 --out "$here/leave"
du -sh "$here/landing" "$here/leave"
