// Flights: frame timing, telemetry rates and error model, scenarios, truth.

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <numbers>

#include <unistd.h>

#include <gtest/gtest.h>

#include "tvp/geometry/locate.hpp"
#include "tvp/sim/flight.hpp"

namespace tvp::sim {
namespace {

constexpr double kDeg = M_PI / 180.0;

geometry::CameraModel camera() { return geometry::CameraModel::from_fov(1280, 720, 70.0 * kDeg); }

TEST(Flight, FrameTimesAreMidpointsAtTheFrameRateWithSmallJitter) {
  TimingSpec timing;
  const auto t = frame_times_ns(timing, 10.0, 5);
  ASSERT_EQ(t.size(), 300u);
  for (std::size_t k = 1; k < t.size(); ++k) {
    const double dt_ms = (t[k] - t[k - 1]) * 1e-6;
    EXPECT_GT(dt_ms, 33.3333 - 6 * timing.frame_jitter_ms);
    EXPECT_LT(dt_ms, 33.3333 + 6 * timing.frame_jitter_ms);
  }
  // The mean period is exact; the jitter is there (not a fixed grid).
  EXPECT_NEAR((t.back() - t.front()) / 299.0, 1e9 / 30.0, 2e4);
  int off_grid = 0;
  for (std::size_t k = 0; k < t.size(); ++k)
    off_grid += std::llabs(t[k] - (timing.t0_ns + static_cast<std::int64_t>((k + 0.5) * 1e9 / 30.0))) > 10'000;
  EXPECT_GT(off_grid, 200);
}

TEST(Flight, TelemetryStreamsHaveTheirRatesAndAreNotSynchronisedWithFrames) {
  ScenarioSpec spec;
  spec.duration_s = 5.0;
  const auto traj = make_trajectory(spec, camera());
  TimingSpec timing;
  const auto frames = frame_times_ns(timing, spec.duration_s, 3);
  const auto log = make_telemetry(*traj, timing, TelemetryNoise{}, frames.front(), frames.back(), 3);
  // 50 Hz and 20 Hz, spanning the frames with margin on both sides.
  for (std::size_t k = 1; k < log.attitude.size(); ++k)
    EXPECT_NEAR(log.attitude[k].t_ns - log.attitude[k - 1].t_ns, 20'000'000, 1);
  for (std::size_t k = 1; k < log.height.size(); ++k)
    EXPECT_NEAR(log.height[k].t_ns - log.height[k - 1].t_ns, 50'000'000, 1);
  EXPECT_LT(log.attitude.front().t_ns, frames.front() - 400'000'000);
  EXPECT_GT(log.attitude.back().t_ns, frames.back() + 400'000'000);
  EXPECT_LT(log.height.front().t_ns, frames.front() - 400'000'000);
  EXPECT_GT(log.height.back().t_ns, frames.back() + 400'000'000);
  // Not synchronised: frames fall between attitude samples at several different offsets
  // (30 and 50 Hz beat at 10 Hz: three offset classes plus jitter), rarely on a sample.
  std::vector<int> bins(20, 0);
  int on_sample = 0;
  for (const auto t : frames) {
    const auto it = std::upper_bound(log.attitude.begin(), log.attitude.end(), t,
                                     [](std::int64_t x, const AttitudeSample& s) { return x < s.t_ns; });
    const auto off = t - (it - 1)->t_ns;
    ASSERT_GE(off, 0);
    ASSERT_LT(off, 20'000'000);
    ++bins[off / 1'000'000];
    on_sample += off < 500'000;
  }
  EXPECT_GE(std::count_if(bins.begin(), bins.end(), [](int b) { return b > 0; }), 3);
  EXPECT_LT(on_sample, static_cast<int>(frames.size()) / 2);
  // The phase is random per flight.
  const auto other = make_telemetry(*traj, timing, TelemetryNoise{}, frames.front(), frames.back(), 4);
  EXPECT_NE(other.attitude.front().t_ns % 20'000'000, log.attitude.front().t_ns % 20'000'000);
  // The two telemetry streams are not aligned with each other either.
  const auto phase = [](std::int64_t t, std::int64_t period) { return ((t % period) + period) % period; };
  EXPECT_NE(phase(log.attitude.front().t_ns, 10'000'000), phase(log.height.front().t_ns, 10'000'000));
}

TEST(Flight, LatencyGapsAndDroppedFrames) {
  ScenarioSpec spec;
  spec.duration_s = 4.0;
  const auto traj = make_trajectory(spec, camera());
  TimingSpec timing;
  TelemetryNoise none;
  none.enabled = false;
  const auto base = make_telemetry(*traj, timing, none, timing.t0_ns, timing.t0_ns + 4'000'000'000LL, 2);
  timing.telemetry_latency_ms = 25.0;
  timing.attitude_gaps = {{1.0, 0.3}};
  const auto late = make_telemetry(*traj, timing, none, timing.t0_ns, timing.t0_ns + 4'000'000'000LL, 2);
  // Same samples, stamped 25 ms late; the baro stream keeps all its samples.
  ASSERT_EQ(late.height.size(), base.height.size());
  EXPECT_EQ(late.height[3].t_ns - base.height[3].t_ns, 25'000'000);
  EXPECT_DOUBLE_EQ(late.height[3].height_m, base.height[3].height_m);
  // 0.3 s without attitude: 15 samples fewer and one 0.3 s hole.
  EXPECT_EQ(base.attitude.size() - late.attitude.size(), 15u);
  std::int64_t max_gap = 0;
  for (std::size_t k = 1; k < late.attitude.size(); ++k)
    max_gap = std::max(max_gap, late.attitude[k].t_ns - late.attitude[k - 1].t_ns);
  EXPECT_NEAR(max_gap * 1e-9, 0.32, 0.001);

  TimingSpec drops;
  drops.frame_drop_probability = 0.1;
  const auto all = frame_times_ns(TimingSpec{}, 20.0, 9);
  const auto some = frame_times_ns(drops, 20.0, 9);
  EXPECT_EQ(all.size(), 600u);
  EXPECT_GT(some.size(), 600u * 0.85);
  EXPECT_LT(some.size(), 600u * 0.95);
  std::int64_t longest = 0;
  for (std::size_t k = 1; k < some.size(); ++k) longest = std::max(longest, some[k] - some[k - 1]);
  EXPECT_GT(longest, 60'000'000);  // at least one slot skipped
}

TEST(Flight, NoNoiseModelGivesExactTelemetry) {
  ScenarioSpec spec;
  spec.duration_s = 2.0;
  spec.height_m = 120.0;
  const auto traj = make_trajectory(spec, camera());
  TimingSpec timing;
  TelemetryNoise none;
  none.enabled = false;
  const auto log = make_telemetry(*traj, timing, none, timing.t0_ns, timing.t0_ns + 2'000'000'000, 1);
  for (const auto& a : log.attitude) {
    const Pose p = traj->pose((a.t_ns - timing.t0_ns) * 1e-9);
    EXPECT_DOUBLE_EQ(a.roll_rad, p.attitude.roll_rad);
    EXPECT_DOUBLE_EQ(a.pitch_rad, p.attitude.pitch_rad);
    EXPECT_NEAR(geometry::wrap_pi(a.yaw_rad - p.attitude.yaw_rad), 0.0, 1e-15);
  }
  for (const auto& h : log.height)
    EXPECT_DOUBLE_EQ(h.height_m, -traj->pose((h.t_ns - timing.t0_ns) * 1e-9).uav_from_target_ned_m.z());
}

TEST(Flight, PaperNoiseModelStaysWithinItsBoundsAndUsesThem) {
  TimingSpec timing;
  TelemetryNoise noise;
  double max_att_deg = 0.0, max_baro_ratio = 0.0;
  std::vector<double> biases;
  for (std::uint64_t seed = 1; seed <= 12; ++seed) {
    for (double h : {1.0, 60.0, 220.0, 320.0}) {
      ScenarioSpec spec;
      spec.duration_s = 20.0;
      spec.height_m = h;
      spec.seed = seed;
      const auto traj = make_trajectory(spec, camera());
      const auto log = make_telemetry(*traj, timing, noise, timing.t0_ns, timing.t0_ns + 20'000'000'000LL, seed);
      double sum = 0.0;
      for (const auto& a : log.attitude) {
        const Pose p = traj->pose((a.t_ns - timing.t0_ns) * 1e-9);
        const double e = (a.roll_rad - p.attitude.roll_rad) / kDeg;
        max_att_deg = std::max({max_att_deg, std::abs(e), std::abs(a.pitch_rad - p.attitude.pitch_rad) / kDeg,
                                std::abs(geometry::wrap_pi(a.yaw_rad - p.attitude.yaw_rad)) / kDeg});
        sum += e;
      }
      biases.push_back(sum / log.attitude.size());
      for (const auto& s : log.height) {
        const double true_h = -traj->pose((s.t_ns - timing.t0_ns) * 1e-9).uav_from_target_ned_m.z();
        max_baro_ratio = std::max(max_baro_ratio, std::abs(s.height_m - true_h) / baro_error_bound_m(noise, true_h));
      }
    }
  }
  // The paper's ±0.2° and its baro bounds hold, and the errors reach a good part of them.
  EXPECT_LE(max_att_deg, 0.2 + 1e-9);
  EXPECT_GT(max_att_deg, 0.12);
  EXPECT_LE(max_baro_ratio, 1.0 + 1e-9);
  EXPECT_GT(max_baro_ratio, 0.6);
  // The attitude error is mostly a per-flight bias: it differs between flights.
  const auto [mn, mx] = std::minmax_element(biases.begin(), biases.end());
  EXPECT_GT(*mx - *mn, 0.1);
  EXPECT_NEAR(baro_error_bound_m(noise, 1.0), 0.03, 1e-12);
  EXPECT_NEAR(baro_error_bound_m(noise, 220.0), 10.0, 1e-12);
  EXPECT_NEAR(baro_error_bound_m(noise, 320.0), 10.0, 1e-12);
  EXPECT_NEAR(baro_error_bound_m(noise, 0.3), 0.03, 1e-12);
}

TEST(Flight, LandingDescendsFromStartToEndHeight) {
  ScenarioSpec spec;
  spec.kind = ScenarioKind::landing;
  spec.duration_s = 60.0;
  const auto traj = make_trajectory(spec, camera());
  EXPECT_NEAR(-traj->pose(0.0).uav_from_target_ned_m.z(), 60.0, 0.5);
  EXPECT_NEAR(-traj->pose(60.0).uav_from_target_ned_m.z(), 0.3, 0.02);
  double prev = 1e9;
  for (double t = 0; t <= 60.0; t += 0.5) {
    const double h = -traj->pose(t).uav_from_target_ned_m.z();
    EXPECT_LT(h, prev + 0.3);  // descending, up to the small vertical wobble
    prev = h;
    // The drift shrinks with height so the target stays in view near the platform.
    EXPECT_LT(traj->pose(t).uav_from_target_ned_m.head<2>().norm(), 0.02 + 0.01 * h + 1e-9);
  }
}

TEST(Flight, HoverMovesRealistically) {
  ScenarioSpec spec;
  spec.height_m = 220.0;
  spec.duration_s = 60.0;
  const auto traj = make_trajectory(spec, camera());
  double max_dev = 0.0, max_tilt = 0.0, path = 0.0;
  Pose prev = traj->pose(0.0);
  for (double t = 0.1; t <= 60.0; t += 0.1) {
    const Pose p = traj->pose(t);
    max_dev = std::max(max_dev, p.uav_from_target_ned_m.head<2>().norm());
    max_tilt = std::max({max_tilt, std::abs(p.attitude.roll_rad), std::abs(p.attitude.pitch_rad)});
    path += (p.uav_from_target_ned_m - prev.uav_from_target_ned_m).norm();
    prev = p;
  }
  EXPECT_GT(path, 0.5) << "the UAV is not static";
  EXPECT_LT(max_dev, 3.0);
  EXPECT_GT(max_tilt, 0.1 * kDeg);
  EXPECT_LT(max_tilt, 3.0 * kDeg);
  // Rocking adds its amplitude.
  spec.rock_amplitude_deg = 5.0;
  const auto rocking = make_trajectory(spec, camera());
  double max_roll = 0.0;
  for (double t = 0; t <= 10.0; t += 0.05) max_roll = std::max(max_roll, std::abs(rocking->pose(t).attitude.roll_rad));
  EXPECT_GT(max_roll, 4.5 * kDeg);
}

TEST(Flight, LeaveScenarioTakesTheTargetOutOfTheImageAndBack) {
  ScenarioSpec spec;
  spec.kind = ScenarioKind::leave;
  spec.height_m = 50.0;
  spec.duration_s = 20.0;
  const auto cam = camera();
  const auto traj = make_trajectory(spec, cam);
  const geometry::LocalFrame frame({47.0, 8.0, 500.0});
  TargetPlacement target;
  // Out between 30 % and 45 % of the flight, away until 55 %, back by 70 %.
  int hidden = 0;
  for (int i = 0; i < 200; ++i) {
    const double t = 0.1 * i;
    const auto row = truth_row(0, traj->pose(t), cam, geometry::Mount{}, frame, target);
    if (t < 5.5 || t > 14.5) {
      EXPECT_TRUE(*row.target_visible) << "t = " << t;
    }
    if (t > 9.1 && t < 10.9) {
      EXPECT_FALSE(*row.target_visible) << "t = " << t;
    }
    hidden += !*row.target_visible;
  }
  EXPECT_GT(hidden, 20);
}

TEST(Flight, TruthRowIsTheExactProjection) {
  const auto cam = camera();
  geometry::Mount mount;
  mount.lever_arm_b_m = {0.1, 0.0, 0.05};
  Pose p;
  p.uav_from_target_ned_m = {3.0, -2.0, -40.0};
  p.attitude = {2.0 * kDeg, -3.0 * kDeg, 100.0 * kDeg};
  const geometry::LocalFrame frame({47.0, 8.0, 500.0});
  TargetPlacement target;
  const auto row = truth_row(123, p, cam, mount, frame, target);
  EXPECT_EQ(row.t_ns, 123);
  const auto px = geometry::project_ground_point(cam, mount, p.attitude, p.uav_from_target_ned_m, Eigen::Vector3d::Zero());
  ASSERT_TRUE(row.target_px.has_value());
  EXPECT_NEAR((*row.target_px - *px).norm(), 0.0, 1e-12);
  EXPECT_TRUE(*row.target_visible);
  // 3 m at ~40 m with fx ≈ 914 px: ~68 px.
  EXPECT_NEAR(*row.target_size_px, 914.0 * 3.0 / 40.0, 3.0);
  EXPECT_NEAR(row.geodetic->alt_m, 540.0, 0.01);
  // The geodetic truth goes back to the same NED position.
  EXPECT_LT((frame.to_ned(*row.geodetic) - p.uav_from_target_ned_m).norm(), 1e-6);
  // No target, no projection.
  target.kind = TargetPlacement::Kind::none;
  const auto none = truth_row(123, p, cam, mount, frame, target);
  EXPECT_FALSE(*none.target_visible);
  EXPECT_FALSE(none.target_px.has_value());
}

TEST(Flight, KeyframesAreInterpolatedAndValidated) {
  const auto dir = std::filesystem::temp_directory_path() / ("tvp-sim-keyframes-" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  const std::string path = (dir / "k.csv").string();
  std::ofstream(path) << "t_s,north_m,east_m,down_m,roll_deg,pitch_deg,yaw_deg\n"
                         "0,0,0,-100,0,0,170\n"
                         "10,10,-20,-50,2,-4,-170\n";
  const auto traj = load_keyframes(path);
  EXPECT_DOUBLE_EQ(traj->duration_s(), 10.0);
  const Pose mid = traj->pose(5.0);
  EXPECT_NEAR(mid.uav_from_target_ned_m.x(), 5.0, 1e-12);
  EXPECT_NEAR(mid.uav_from_target_ned_m.z(), -75.0, 1e-12);
  EXPECT_NEAR(mid.attitude.pitch_rad, -2.0 * kDeg, 1e-12);
  // Yaw takes the short way through 180°.
  EXPECT_NEAR(std::abs(mid.attitude.yaw_rad), M_PI, 1e-9);
  EXPECT_NEAR(traj->pose(-1.0).uav_from_target_ned_m.z(), -100.0, 1e-12);
  std::ofstream(path) << "t_s,north_m,east_m,down_m,roll_deg,pitch_deg,yaw_deg\n0,0,0,-100,0,0,0\n0,0,0,-90,0,0,0\n";
  try {
    load_keyframes(path);
    ADD_FAILURE();
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("k.csv:3"), std::string::npos) << e.what();
  }
  std::filesystem::remove_all(dir);
}

TEST(Flight, GainScheduleChangesExposureInSteps) {
  const GainSchedule off(60.0, false, 1);
  EXPECT_EQ(off.gain(30.0), 1.0);
  const GainSchedule on(60.0, true, 1);
  double lo = 10, hi = 0, max_step = 0;
  double prev = on.gain(0.0);
  for (double t = 0.0; t < 60.0; t += 1.0 / 30.0) {
    const double g = on.gain(t);
    lo = std::min(lo, g), hi = std::max(hi, g);
    max_step = std::max(max_step, std::abs(g - prev));
    prev = g;
  }
  EXPECT_GT(hi - lo, 0.15);
  EXPECT_GE(lo, 0.5);
  EXPECT_LE(hi, 1.6);
  EXPECT_GT(max_step, 0.01);  // auto-exposure steps, settling over ~9 frames
}

TEST(Flight, ScenarioNamesRoundTrip) {
  for (auto k : {ScenarioKind::hover, ScenarioKind::landing, ScenarioKind::leave, ScenarioKind::no_target,
                 ScenarioKind::keyframes, ScenarioKind::climb, ScenarioKind::handoff})
    EXPECT_EQ(scenario_from_string(to_string(k)), k);
  EXPECT_FALSE(scenario_from_string("crash").has_value());
}

TEST(Flight, TrapezoidMoveReachesItsSpeedAndDistance) {
  const TrapezoidMove m{10.0, 4.0, 2.0};  // 2 s to 4 m/s (4 m), 0.5 s cruise, 2 s braking
  EXPECT_NEAR(m.duration_s(), 4.5, 1e-12);
  EXPECT_EQ(m.at(-1.0), 0.0);
  EXPECT_NEAR(m.at(1.0), 1.0, 1e-12);
  EXPECT_NEAR(m.at(2.25), 5.0, 1e-12);
  EXPECT_EQ(m.at(9.0), 10.0);
  double peak = 0.0, prev = 0.0;
  for (double t = 0.01; t <= 4.5; t += 0.01) {
    peak = std::max(peak, (m.at(t) - prev) / 0.01);
    prev = m.at(t);
  }
  EXPECT_NEAR(peak, 4.0, 0.02);
  const TrapezoidMove tri{1.0, 4.0, 2.0};  // too short for 4 m/s: a triangle
  EXPECT_NEAR(tri.duration_s(), 2.0 * std::sqrt(0.5), 1e-12);
  EXPECT_NEAR(tri.at(tri.duration_s() / 2), 0.5, 1e-12);
}

TEST(Flight, YawSweepsFollowTheirRateAndAccelerationLimits) {
  ScenarioSpec spec;
  spec.height_m = 100.0;
  spec.duration_s = 10.0;
  spec.drift_scale = 0.0;
  spec.yaw_deg = 170.0;
  spec.yaw_sweep_deg = 124.0;
  spec.yaw_rate_deg_s = 150.0;
  spec.yaw_accel_deg_s2 = 270.0;
  spec.yaw_dwell_s = 0.5;
  const auto traj = make_trajectory(spec, camera());
  const double dt = 0.002;
  double max_rate = 0.0, max_acc = 0.0, prev_rate = 0.0, lo = 1e9, hi = -1e9;
  for (double t = 0.0; t < 10.0; t += dt) {
    const double y0 = traj->pose(t).attitude.yaw_rad, y1 = traj->pose(t + dt).attitude.yaw_rad;
    const double rate = geometry::wrap_pi(y1 - y0) / dt;
    max_rate = std::max(max_rate, std::abs(rate));
    if (t > 0.0) max_acc = std::max(max_acc, std::abs(rate - prev_rate) / dt);
    prev_rate = rate;
    const double rel = geometry::wrap_pi(y0 - spec.yaw_deg * kDeg);
    lo = std::min(lo, rel), hi = std::max(hi, rel);
  }
  EXPECT_NEAR(max_rate / kDeg, 150.0, 1.0);
  EXPECT_LT(max_acc / kDeg, 275.0);
  // Swings between the start and start + 124° (crossing ±180° on the way).
  EXPECT_NEAR(lo / kDeg, 0.0, 0.01);
  EXPECT_NEAR(hi / kDeg, 124.0, 0.01);
  EXPECT_EQ(traj->pose(0.5).attitude.yaw_rad, geometry::wrap_pi(170.0 * kDeg));  // before the first sweep
}

TEST(Flight, ClimbGoesUpAtItsRateAndComesBack) {
  ScenarioSpec spec;
  spec.kind = ScenarioKind::climb;
  spec.start_height_m = 20.0;
  spec.end_height_m = 60.0;
  spec.climb_rate_m_s = 8.0;
  spec.climb_accel_m_s2 = 2.0;
  spec.duration_s = 30.0;
  spec.drift_scale = 0.0;
  const auto traj = make_trajectory(spec, camera());
  auto h = [&](double t) { return -traj->pose(t).uav_from_target_ned_m.z(); };
  EXPECT_NEAR(h(0.0), 20.0, 1e-9);
  EXPECT_NEAR(h(0.5 * 30.0), 60.0, 1e-9);
  EXPECT_NEAR(h(30.0), 20.0, 1e-9);
  double max_up = 0.0, max_down = 0.0;
  for (double t = 0.0; t < 30.0; t += 0.05) {
    const double v = (h(t + 0.05) - h(t)) / 0.05;
    max_up = std::max(max_up, v);
    max_down = std::min(max_down, v);
  }
  EXPECT_NEAR(max_up, 8.0, 0.01);
  EXPECT_NEAR(max_down, -8.0, 0.01);
  spec.duration_s = 10.0;  // 9 s per move do not fit into 35 % of 10 s
  EXPECT_THROW(make_trajectory(spec, camera()), std::invalid_argument);
}

TEST(Flight, HandoffTakesTheBigTargetOutWhileTheSmallOneStaysInView) {
  const auto cam = camera();
  const geometry::LocalFrame frame({47.0, 8.0, 500.0});
  TargetPlacement target;  // big 3 m, small 0.16 m
  for (double dir : {0.0, 90.0, 135.0, 250.0}) {
    ScenarioSpec spec;
    spec.kind = ScenarioKind::handoff;
    spec.height_m = 8.0;
    spec.duration_s = 20.0;
    spec.drift_scale = 0.0;
    spec.yaw_deg = 40.0;
    spec.handoff_dir_deg = dir;
    spec.handoff_speed_m_s = 1.5;
    spec.handoff_margin_px = 6.0;
    const auto traj = make_trajectory(spec, cam);
    const auto& K = cam.intrinsics();
    bool big_cut = false;
    double closest_small_px = 1e9;
    for (double t = 0.0; t <= 20.0; t += 0.05) {
      const auto row = truth_row(0, traj->pose(t), cam, geometry::Mount{}, frame, target);
      ASSERT_TRUE(row.target_px && row.target_size_px);
      const Eigen::Vector2d c = *row.target_px;
      const double border = std::min({c.x(), c.y(), K.width_px - 1 - c.x(), K.height_px - 1 - c.y()});
      const double small_half_diag = *row.target_size_px * 0.16 / 3.0 * std::numbers::sqrt2 / 2.0;
      closest_small_px = std::min(closest_small_px, border - small_half_diag);
      big_cut = big_cut || border < *row.target_size_px * std::numbers::sqrt2 / 2.0;
      if (t < 0.2 * 20.0) {
        EXPECT_LT((c - Eigen::Vector2d(K.cx_px, K.cy_px)).norm(), 1e-6);
      }
    }
    EXPECT_TRUE(big_cut) << dir;
    EXPECT_NEAR(closest_small_px, 6.0, 0.5) << dir;  // the planned margin (level camera, no drift)
    // The target moved towards the asked image direction.
    const auto far = truth_row(0, traj->pose(0.2 * 20.0 + 5.0), cam, geometry::Mount{}, frame, target);
    const Eigen::Vector2d d = *far.target_px - Eigen::Vector2d(K.cx_px, K.cy_px);
    EXPECT_NEAR(geometry::wrap_pi(std::atan2(d.x(), -d.y()) - dir * kDeg), 0.0, 1e-6) << dir;
    // ... and back at the end.
    const auto end = truth_row(0, traj->pose(20.0), cam, geometry::Mount{}, frame, target);
    EXPECT_LT((*end.target_px - Eigen::Vector2d(K.cx_px, K.cy_px)).norm(), 1e-6) << dir;
  }
}

}  // namespace
}  // namespace tvp::sim
