#!/usr/bin/env bash
# The output-side figures of issue 10 with one command: renders the evaluation flights
# with tvp-sim (once; kept in OUT/flights and re-rendered when their command changes),
# replays each with tvp-replay twice — "before" (--set smoothing.mode=paper_step --set
# height.mode=vision_below: the paper's per-frame step and vision height below 40 m,
# byte-identical to the pipeline before issue 10) and "after" (the defaults) — and
# prints heading RMS / p95 / max, horizontal and vertical RMS per height band, the
# horizontal p95 against the telemetry-only floor, σ honesty and false fixes.
#
# Usage: tools/eval-smoothing.sh [--quick] [--only NAME_SUBSTRING] [--out DIR] [-- extra tvp-replay options]
#   --quick: only the flights of the e2e tests (a few minutes); default: all (~30 min of
#   rendering on a 2-core machine the first time, then ~3 min).
# Needs the release preset built (it builds tvp-sim and tvp-replay) and python3.
set -euo pipefail
cd "$(dirname "$0")/.."

quick=0
only=""
out=build/eval-smoothing
extra=()
while [ $# -gt 0 ]; do
  case "$1" in
    --quick) quick=1 ;;
    --only) only="$2"; shift ;;
    --out) out="$2"; shift ;;
    --) shift; extra=("$@"); break ;;
    *) echo "usage: $0 [--quick] [--only NAME] [--out DIR] [-- tvp-replay options]" >&2; exit 2 ;;
  esac
  shift
done

cmake --preset release >/dev/null
cmake --build --preset release --target tvp-sim tvp-replay >/dev/null
sim=build/release/tools/tvp-sim/tvp-sim
replay=build/release/tools/tvp-replay/tvp-replay
threads=$(nproc)

# name | tvp-sim options. "e2e:" flights are the existing end-to-end flights
# (tests/tools/test_tvp_replay_e2e.cpp, same commands) and the new ones of issue 10.
flights=(
  # --- the existing e2e flights (must not get worse) ---
  "e2e:hover220_exact|--scenario hover --height-m 220 --width 1920 --height 1080 --duration-s 1 --noise-model none --seed 11"
  "e2e:hover220_noise|--scenario hover --height-m 220 --width 1920 --height 1080 --duration-s 1 --noise-model paper --seed 12"
  "e2e:hover320_noise|--scenario hover --height-m 320 --width 1920 --height 1080 --duration-s 1 --noise-model paper --seed 13"
  "e2e:landing|--scenario landing --start-height-m 60 --end-height-m 0.3 --width 640 --height 360 --duration-s 6 --max-supersample 3 --seed 14"
  "e2e:rocking220|--scenario hover --height-m 220 --width 1280 --height 720 --duration-s 2 --rock-deg 5 --rock-hz 0.5 --noise-model none --seed 15"
  "e2e:leave|--scenario leave --height-m 20 --width 320 --height 180 --duration-s 12 --seed 16"
  "e2e:no_target|--scenario no-target --height-m 30 --width 320 --height 180 --duration-s 60 --fps 15 --seed 17"
  # --- the issue-10 e2e flights (tests/tools/test_tvp_replay_smoothing_e2e.cpp, same commands) ---
  "e2e:fast_yaw_landing|--scenario landing --start-height-m 40 --end-height-m 0.5 --width 640 --height 360 --duration-s 8 --yaw-sweep-deg 124 --yaw-rate-deg-s 200 --yaw-dwell-s 0.5 --yaw-sweep-start-s 0.5 --max-supersample 3 --seed 21"
  "e2e:climb_8ms|--scenario climb --start-height-m 10 --end-height-m 30 --climb-rate-m-s 8 --climb-accel-m-s2 4 --width 640 --height 360 --duration-s 13 --fps 15 --max-supersample 3 --seed 22"
  "e2e:hover220_heading|--scenario hover --height-m 220 --width 1920 --height 1080 --duration-s 3 --fps 15 --seed 23"
  "e2e:hover50_height|--scenario hover --height-m 50 --width 960 --height 540 --duration-s 4 --fps 15 --rock-deg 10 --rock-hz 0.25 --seed 30"
  # --- longer flights: yaw sweeps 30–200°/s, climbs 1–8 m/s, the border hand-off, 15 and 30 fps ---
  "landing100_yaw150_30fps|--scenario landing --start-height-m 100 --end-height-m 0.3 --width 1280 --height 720 --duration-s 30 --yaw-sweep-deg 124 --yaw-rate-deg-s 150 --yaw-dwell-s 1.5 --seed 503 --max-supersample 3"
  "landing100_yaw150_15fps|--scenario landing --start-height-m 100 --end-height-m 0.3 --width 1280 --height 720 --duration-s 30 --fps 15 --yaw-sweep-deg 124 --yaw-rate-deg-s 150 --yaw-dwell-s 1.5 --seed 504 --max-supersample 3"
  "yaw30_h50_30fps|--scenario hover --height-m 50 --width 1280 --height 720 --duration-s 12 --yaw-sweep-deg 124 --yaw-rate-deg-s 30 --yaw-dwell-s 0.5 --seed 505 --max-supersample 3"
  "yaw90_h50_15fps|--scenario hover --height-m 50 --width 1280 --height 720 --duration-s 12 --fps 15 --yaw-sweep-deg -124 --yaw-rate-deg-s 90 --seed 506 --max-supersample 3"
  "yaw200_h50_30fps|--scenario hover --height-m 50 --width 1280 --height 720 --duration-s 10 --yaw-sweep-deg 124 --yaw-rate-deg-s 200 --yaw-dwell-s 0.5 --seed 507 --max-supersample 3"
  "yaw200_h10_15fps|--scenario hover --height-m 10 --width 1280 --height 720 --duration-s 10 --fps 15 --yaw-deg 170 --yaw-sweep-deg 200 --yaw-rate-deg-s 200 --seed 508 --max-supersample 3"
  "yaw200_h220_30fps|--scenario hover --height-m 220 --width 1920 --height 1080 --duration-s 6 --yaw-sweep-deg 124 --yaw-rate-deg-s 200 --yaw-dwell-s 0.5 --seed 509"
  "climb_1ms_15fps|--scenario climb --start-height-m 20 --end-height-m 25 --climb-rate-m-s 1 --climb-accel-m-s2 1 --width 1280 --height 720 --duration-s 18 --fps 15 --seed 510 --max-supersample 3"
  "climb_4ms_30fps|--scenario climb --start-height-m 20 --end-height-m 40 --climb-rate-m-s 4 --climb-accel-m-s2 2 --width 1280 --height 720 --duration-s 20 --seed 511 --max-supersample 3"
  "climb_8ms_15fps|--scenario climb --start-height-m 60 --end-height-m 20 --climb-rate-m-s 8 --climb-accel-m-s2 2 --width 1280 --height 720 --duration-s 26 --fps 15 --seed 512 --max-supersample 3"
  "hover50_tilt20_30fps|--scenario hover --height-m 50 --width 1280 --height 720 --duration-s 10 --rock-deg 20 --rock-hz 0.2 --seed 501 --max-supersample 3"
  "hover50_1080p_15fps|--scenario hover --height-m 50 --width 1920 --height 1080 --duration-s 10 --fps 15 --rock-deg 10 --rock-hz 0.3 --seed 513"
  "hover220_yawdrift_15fps|--scenario hover --height-m 220 --width 1920 --height 1080 --duration-s 20 --fps 15 --fc-yaw-drift-deg-s 0.3 --seed 520"
  "hover220_shadow_30fps|--scenario hover --height-m 220 --width 1920 --height 1080 --duration-s 10 --shadow-on-target --seed 502"
  "hover220_15fps|--scenario hover --height-m 220 --width 1920 --height 1080 --duration-s 10 --fps 15 --rock-deg 2 --rock-hz 0.3 --seed 514"
  "hover320_15fps|--scenario hover --height-m 320 --width 1920 --height 1080 --duration-s 10 --fps 15 --rock-deg 2 --rock-hz 0.3 --seed 515"
  "handoff_h10_up_2ms_30fps|--scenario handoff --height-m 10 --width 1920 --height 1080 --duration-s 10 --handoff-dir-deg 0 --handoff-speed-m-s 2 --handoff-accel-m-s2 2 --seed 516"
  "handoff_h10_diag_1ms_15fps|--scenario handoff --height-m 10 --width 1920 --height 1080 --duration-s 18 --fps 15 --yaw-deg 200 --handoff-dir-deg 135 --handoff-speed-m-s 1 --seed 517"
  "handoff_h14_left_3ms_30fps|--scenario handoff --height-m 14 --width 1920 --height 1080 --duration-s 15 --yaw-deg 75 --handoff-dir-deg 250 --handoff-speed-m-s 3 --handoff-accel-m-s2 2 --seed 518"
)

mkdir -p "$out/flights" "$out/runs"
names=()
for f in "${flights[@]}"; do
  name=${f%%|*}
  args=${f#*|}
  short=${name#e2e:}
  [ $quick -eq 1 ] && [ "$name" = "$short" ] && continue
  [ -n "$only" ] && [[ "$short" != *"$only"* ]] && continue
  names+=("$short")
  rec="$out/flights/$short"
  stamp="$args"
  if [ ! -f "$rec/.rendered" ] || [ "$(cat "$rec/.rendered")" != "$stamp" ]; then
    echo "tvp: rendering $short" >&2
    rm -rf "$rec"
    "$sim" --out "$rec" $args --threads "$threads" > "$out/flights/$short.sim.log" 2>&1 ||
      { echo "tvp-sim failed for $short: see $out/flights/$short.sim.log" >&2; exit 1; }
    printf '%s' "$stamp" > "$rec/.rendered"
  fi
  for mode in before after; do
    set_args=()
    [ $mode = before ] && set_args=(--set smoothing.mode=paper_step --set height.mode=vision_below)
    "$replay" "$rec" --reference "$rec/truth.csv" --out "$out/runs/$mode/$short" --quiet "${set_args[@]}" "${extra[@]}" ||
      { echo "tvp-replay failed for $short ($mode)" >&2; exit 1; }
  done
done

python3 - "$out" "${names[@]}" <<'EOF'
import json, sys, math
out, names = sys.argv[1], sys.argv[2:]
def load(mode, n):
    return json.load(open(f"{out}/runs/{mode}/{n}/summary.json"))
def band(s, lo, what, stat="rms"):
    for b in s.get("reference", {}).get("height_bands", []):
        if b["lo_m"] == lo and b[what]["count"] > 0:
            return b[what][stat]
    return None
def f(v, fmt="%.3f"):
    return "–" if v is None else fmt % v
bands = [0.0, 5.0, 40.0, 150.0]
print("| flight | | avail. | heading RMS / p95 / max ° | horiz. RMS m, bands 0–5 / 5–40 / 40–150 / ≥150 | vert. RMS m, same bands | horiz. p95 / floor p95 (≥150 m) | within 3σ h / v / yaw | false fixes |")
print("|---|---|---|---|---|---|---|---|---|")
for n in names:
    for mode in ("before", "after"):
        s = load(mode, n)
        r = s.get("reference", {})
        y = r.get("heading_deg", {})
        hb = " / ".join(f(band(s, lo, "horizontal_m")) for lo in bands)
        vb = " / ".join(f(band(s, lo, "vertical_m")) for lo in bands)
        p95 = band(s, 150.0, "horizontal_m", "p95")
        floor = None
        for b in r.get("height_bands", []):
            if b["lo_m"] == 150.0 and "horizontal_floor_m" in b and b["horizontal_floor_m"]["count"] > 0:
                floor = b["horizontal_floor_m"]["p95"]
        ratio = f"{p95:.3f} / {floor:.3f} ({p95 / floor:.2f}×)" if p95 is not None and floor else "–"
        vis = s.get("visibility", {})
        false_fixes = vis.get("valid_fixes_target_invisible_beyond_hold", 0)
        if n == "no_target":
            false_fixes = s["valid_fixes"]
        honest = "%s / %s / %s" % (f(r.get("within_3sigma"), "%.3f"), f(r.get("within_3sigma_v"), "%.3f"), f(r.get("within_3sigma_yaw"), "%.3f"))
        heading = "%s / %s / %s" % (f(y.get("rms"), "%.2f"), f(y.get("p95"), "%.2f"), f(y.get("max"), "%.2f")) if y.get("count") else "–"
        print(f"| {n if mode == 'before' else ''} | {mode} | {100 * s['availability']:.1f} % | {heading} | {hb} | {vb} | {ratio} | {honest if r else '–'} | {false_fixes} |")
EOF
echo "runs: $out/runs/{before,after}/<flight>/summary.json" >&2
