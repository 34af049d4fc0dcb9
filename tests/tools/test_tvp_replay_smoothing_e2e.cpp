// End-to-end bars of issue 10 (the output side: smoothing with prediction, heading filter,
// fused height), through the real tvp-sim and tvp-replay command lines. Each flight is
// also replayed with the paper's per-frame step and vision height below 40 m
// (--set smoothing.mode=paper_step --set height.mode=vision_below, the pipeline before
// issue 10), to show what the bar measures. The flights are the issue's, made small
// enough for CI (640×360 or a few seconds at 1920×1080; the landing is compressed into
// 8 s, so it descends at up to 25 m/s); tools/eval-smoothing.sh runs the same flights and
// longer ones.

#include <string>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "e2e_cli.hpp"

namespace {

using namespace tvp::e2e;

const std::string kBefore = "--set smoothing.mode=paper_step --set height.mode=vision_below";

double stat(const json& s, const char* what, const char* which) {
  return s.at("reference").at(what).at(which).get<double>();
}

/// Renders the flight and replays it with the defaults (after) and as before issue 10.
struct Replays {
  json after, before;
};
Replays replay_both(const std::string& name, const std::string& sim_args) {
  const fs::path rec = render(name, sim_args);
  Replays r{replay(rec, name + ".out", "--quiet"), replay(rec, name + ".before", "--quiet " + kBefore)};
  if (!r.after.is_null()) {
    EXPECT_GE(r.after["availability"].get<double>(), 0.99) << name;
  }
  return r;
}

const json& band(const json& s, double lo_m) {
  for (const json& b : s.at("reference").at("height_bands"))
    if (b.at("lo_m").get<double>() == lo_m) return b;
  throw std::runtime_error("no height band from " + std::to_string(lo_m) + " m");
}

TEST(SmoothingE2E, LandingWithFastYaw) {
  // 40 m → 0.5 m with 124° yaw sweeps at 200°/s (ArduPilot's default pilot yaw rate)
  // through the big/small switch: the heading is predicted by the FC's yaw change.
  const auto [s, before] = replay_both("fast_yaw_landing",
                                       "--scenario landing --start-height-m 40 --end-height-m 0.5 --width 640 "
                                       "--height 360 --duration-s 8 --yaw-sweep-deg 124 --yaw-rate-deg-s 200 "
                                       "--yaw-dwell-s 0.5 --yaw-sweep-start-s 0.5 --max-supersample 3 --seed 21");
  ASSERT_FALSE(s.is_null() || before.is_null());
  EXPECT_LE(stat(s, "heading_deg", "rms"), 0.5);  // the bar
  EXPECT_LT(stat(s, "heading_deg", "max"), 1.0);  // 200°/s followed with < 1° lag
  EXPECT_GE(s["reference"]["within_3sigma_yaw"].get<double>(), 0.95);
  // The paper's 3° per frame lags such a yaw by tens of degrees.
  EXPECT_GT(stat(before, "heading_deg", "max"), 10.0);
  // Position near the platform as good as before (< 5 m: 0.05 m bar of issue 4).
  EXPECT_LE(band(s, 0.0)["horizontal_m"]["rms"].get<double>(), 0.05);
  EXPECT_LE(band(s, 0.0)["horizontal_m"]["rms"].get<double>(),
            1.1 * band(before, 0.0)["horizontal_m"]["rms"].get<double>() + 0.002);
}

TEST(SmoothingE2E, ClimbAndDescentAt8MetresPerSecond) {
  // 10 → 30 → 10 m at 8 m/s (4 m/s²), 15 frames/s: the paper's 0.4 m per frame allows
  // only 6 m/s at this frame rate; the prediction follows any rate.
  const auto [s, before] = replay_both("climb_8ms",
                                       "--scenario climb --start-height-m 10 --end-height-m 30 --climb-rate-m-s 8 "
                                       "--climb-accel-m-s2 4 --width 640 --height 360 --duration-s 13 --fps 15 "
                                       "--max-supersample 3 --seed 22");
  ASSERT_FALSE(s.is_null() || before.is_null());
  EXPECT_LE(stat(s, "vertical_m", "rms"), 0.1);
  EXPECT_LE(stat(s, "vertical_m", "max"), 0.3);
  EXPECT_GE(s["reference"]["within_3sigma_v"].get<double>(), 0.95);
  EXPECT_GT(stat(before, "vertical_m", "max"), 1.0);  // the per-frame step lags
  EXPECT_LE(stat(s, "horizontal_m", "rms"), 1.1 * stat(before, "horizontal_m", "rms") + 0.002);
}

TEST(SmoothingE2E, HeadingNoiseAt220m) {
  // 1920×1080 at 220 m: a 19-px target whose angle alone is ~0.6° noisy per frame.
  const auto [s, before] = replay_both("hover220_heading",
                                       "--scenario hover --height-m 220 --width 1920 --height 1080 --duration-s 3 "
                                       "--fps 15 --seed 23");
  ASSERT_FALSE(s.is_null() || before.is_null());
  EXPECT_LE(stat(s, "heading_deg", "rms"), 0.3);  // the bar
  EXPECT_LT(stat(s, "heading_deg", "rms"), 0.6 * stat(before, "heading_deg", "rms"));
  EXPECT_GE(s["reference"]["within_3sigma_yaw"].get<double>(), 0.95);
  // Horizontal p95 within 1.10× the telemetry-only floor (a perfect detector's error).
  const double floor_p95 = band(s, 150.0)["horizontal_floor_m"]["p95"].get<double>();
  EXPECT_LE(band(s, 150.0)["horizontal_m"]["p95"].get<double>(), 1.10 * floor_p95);
}

TEST(SmoothingE2E, HeadingUnderAMastShadowAt220m) {
  // The same 19-px target with a mast's shadow over a quarter of it (this seed: across
  // the arrow's side). The band pulled the centre and size estimates and with them the
  // rotation: a −2.5° bias for the whole hover, which no filter averages out, with a σ of
  // 0.65° (4 % of the headings within 3σ) and the horizontal p95 at 1.13× the floor. The
  // detector now refines such a pose by the clipped correlation (src/detector/README.md,
  // part F).
  const fs::path rec = render("hover220_shadow",
                              "--scenario hover --height-m 220 --width 1920 --height 1080 --duration-s 2 --fps 15 "
                              "--shadow-on-target --seed 502");
  const json s = replay(rec, "hover220_shadow.out", "--quiet");
  ASSERT_FALSE(s.is_null());
  EXPECT_GE(s["availability"].get<double>(), 0.99);
  EXPECT_LE(stat(s, "heading_deg", "rms"), 0.3);  // the bar at 220 m
  EXPECT_GE(s["reference"]["within_3sigma_yaw"].get<double>(), 0.95);
  EXPECT_GE(s["reference"]["within_3sigma"].get<double>(), 0.95);
  const double floor_p95 = band(s, 150.0)["horizontal_floor_m"]["p95"].get<double>();
  EXPECT_LE(band(s, 150.0)["horizontal_m"]["p95"].get<double>(), 1.10 * floor_p95);
}

TEST(SmoothingE2E, HeightAt50mFromBaroAndVision) {
  // 50 m with ±10° rocking; the paper's baro model is ±2.3 m here (this seed: ~1 m RMS),
  // the target (41 px at 960×540) measures the height to ~0.1 %.
  const auto [s, before] = replay_both("hover50_height",
                                       "--scenario hover --height-m 50 --width 960 --height 540 --duration-s 4 "
                                       "--fps 15 --rock-deg 10 --rock-hz 0.25 --seed 30");
  ASSERT_FALSE(s.is_null() || before.is_null());
  EXPECT_LE(stat(s, "vertical_m", "rms"), 0.2);  // the bar
  EXPECT_GT(stat(before, "vertical_m", "rms"), 0.5);  // the baro alone
  EXPECT_GE(s["reference"]["within_3sigma_v"].get<double>(), 0.95);
  EXPECT_LE(stat(s, "horizontal_m", "rms"), 1.1 * stat(before, "horizontal_m", "rms") + 0.002);
}

}  // namespace
