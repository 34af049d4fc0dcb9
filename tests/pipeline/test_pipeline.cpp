// The whole per-frame pipeline on rendered frames (tvp::sim), without the CLI: fixes
// against the renderer's exact truth, the telemetry reasons for invalid fixes, and the
// step limit of the smoother.
#include "tvp/pipeline/pipeline.hpp"

#include <cmath>
#include <numbers>

#include <gtest/gtest.h>

#include "alloc_counter.hpp"
#include "tvp/config/config.hpp"
#include "tvp/sim/flight.hpp"
#include "tvp/sim/renderer.hpp"
#include "tvp/sim/scene.hpp"

// Heap allocations so far (alloc_counter.cpp replaces the global operator new).

namespace tvp::pipeline {
namespace {

constexpr double kDeg = std::numbers::pi / 180.0;

/// A small camera (640×360, 70° wide) keeps the test fast.
config::Config small_config() {
  return config::load_string("[camera]\nwidth_px = 640\nheight_px = 360\n[survey]\nlat_deg = 47.0\nlon_deg = 8.0\n"
                             "alt_m = 400.0\nheading_deg = 20.0\n",
                             "test.toml", "");
}

struct Flight {
  std::vector<std::int64_t> frames_ns;
  recording::TelemetryLog telemetry;
  std::vector<sim::Pose> poses;
};

Flight hover(const config::Config& cfg, double height_m, double duration_s, bool noise) {
  const geometry::CameraModel camera = geometry::CameraModel(cfg.camera.intrinsics);
  sim::ScenarioSpec spec;
  spec.kind = sim::ScenarioKind::hover;
  spec.height_m = height_m;
  spec.duration_s = duration_s;
  const auto traj = sim::make_trajectory(spec, camera);
  sim::TimingSpec timing;
  Flight f;
  f.frames_ns = sim::frame_times_ns(timing, duration_s, 7);
  sim::TelemetryNoise tn;
  tn.enabled = noise;
  f.telemetry = sim::make_telemetry(*traj, timing, tn, f.frames_ns.front(), f.frames_ns.back(), 7);
  for (std::int64_t t : f.frames_ns) f.poses.push_back(traj->pose(static_cast<double>(t - timing.t0_ns) * 1e-9));
  return f;
}

TEST(Pipeline, HoverWithExactTelemetryIsAccurate) {
  const config::Config cfg = small_config();
  const geometry::CameraModel camera = geometry::CameraModel(cfg.camera.intrinsics);
  const Flight fl = hover(cfg, 60.0, 1.0, false);
  sim::Renderer renderer(camera, cfg.mount.mount(),
                         sim::make_default_scene(cfg.target, cfg.survey.heading_rad(), sim::SceneOptions{}),
                         sim::RenderOptions{});
  Pipeline pipe(cfg);
  for (const auto& a : fl.telemetry.attitude) pipe.push(a);
  for (const auto& h : fl.telemetry.height) pipe.push(h);
  cv::Mat img;
  int valid = 0;
  double sum2 = 0.0;
  for (std::size_t i = 0; i < fl.frames_ns.size(); ++i) {
    sim::FrameParams fp;
    fp.pose = fl.poses[i];
    fp.noise_seed = i + 1;
    renderer.render(fp, img);
    const FrameResult& r = pipe.process(img, fl.frames_ns[i]);
    if (!r.fix.valid) continue;
    ++valid;
    const Eigen::Vector3d truth = fl.poses[i].uav_from_target_ned_m;
    sum2 += (r.fix.uav_ned_m.head<2>() - truth.head<2>()).squaredNorm();
    EXPECT_EQ(r.fix.status, FixStatus::ok);
    EXPECT_EQ(r.fix.height_source, HeightSource::baro);  // 60 m > vision_below_m
    EXPECT_NEAR(r.fix.uav_ned_m.z(), truth.z(), 0.05);
    EXPECT_TRUE(r.fix.yaw_valid);
    EXPECT_NEAR(std::abs(geometry::wrap_pi(r.fix.yaw_rad - fl.poses[i].attitude.yaw_rad)), 0.0, 1.0 * kDeg);
    EXPECT_GT(r.fix.sigma_h_m, 0.0);
    // WGS84 from the surveyed point: about 47° N.
    EXPECT_NEAR(r.fix.lat_deg, 47.0, 1e-3);
  }
  EXPECT_GE(valid, static_cast<int>(fl.frames_ns.size()) - 1);
  EXPECT_LT(std::sqrt(sum2 / std::max(valid, 1)), 0.15);
}

TEST(Pipeline, SteadyStateFramesDoNotAllocate) {
  const config::Config cfg = small_config();
  const geometry::CameraModel camera = geometry::CameraModel(cfg.camera.intrinsics);
  const Flight fl = hover(cfg, 40.0, 0.5, true);
  sim::Renderer renderer(camera, cfg.mount.mount(),
                         sim::make_default_scene(cfg.target, cfg.survey.heading_rad(), sim::SceneOptions{}),
                         sim::RenderOptions{});
  std::vector<cv::Mat> frames(fl.frames_ns.size());
  for (std::size_t i = 0; i < frames.size(); ++i) {
    sim::FrameParams fp;
    fp.pose = fl.poses[i];
    renderer.render(fp, frames[i]);
  }
  Pipeline pipe(cfg);
  for (const auto& a : fl.telemetry.attitude) pipe.push(a);
  for (const auto& h : fl.telemetry.height) pipe.push(h);
  (void)pipe.process(frames[0], fl.frames_ns[0]);  // first frame: full search, lock
  const long before = tvp_test_allocation_count();
  ASSERT_GT(before, 0);  // the counter works: construction allocates
  int valid = 0;
  for (std::size_t i = 1; i < frames.size(); ++i) valid += pipe.process(frames[i], fl.frames_ns[i]).fix.valid ? 1 : 0;
  EXPECT_EQ(tvp_test_allocation_count() - before, 0);
  EXPECT_GT(valid, static_cast<int>(frames.size()) - 3);
}

TEST(Pipeline, NoTelemetryGivesTelemetryMissing) {
  const config::Config cfg = small_config();
  const geometry::CameraModel camera = geometry::CameraModel(cfg.camera.intrinsics);
  const Flight fl = hover(cfg, 30.0, 0.2, false);
  sim::Renderer renderer(camera, cfg.mount.mount(),
                         sim::make_default_scene(cfg.target, cfg.survey.heading_rad(), sim::SceneOptions{}),
                         sim::RenderOptions{});
  Pipeline pipe(cfg);
  cv::Mat img;
  sim::FrameParams fp;
  fp.pose = fl.poses[0];
  renderer.render(fp, img);
  const FrameResult& r = pipe.process(img, fl.frames_ns[0]);
  EXPECT_TRUE(r.detection->found);
  EXPECT_FALSE(r.fix.valid);
  EXPECT_EQ(r.fix.status, FixStatus::telemetry_missing);
}

/// Level attitude for the first second and a 50 m barometric height.
void push_level_hover_telemetry(Pipeline& pipe) {
  pipe.push(AttitudeSample{0, 0, 0, 0});
  pipe.push(AttitudeSample{1'000'000'000, 0, 0, 0});
  pipe.push(HeightSample{0, 50.0});
}

TEST(Pipeline, BlankFramesGiveNoTarget) {
  const config::Config cfg = small_config();
  Pipeline pipe(cfg);
  push_level_hover_telemetry(pipe);
  cv::Mat grey(360, 640, CV_8UC1, cv::Scalar(90));
  for (int i = 0; i < 5; ++i) {
    const FrameResult& r = pipe.process(grey, 100'000'000 + i * 33'000'000);
    EXPECT_FALSE(r.fix.valid);
    EXPECT_EQ(r.fix.status, FixStatus::no_target);
  }
}

TEST(Pipeline, AFrameOfTheWrongSizeIsABadFrameNotAnException) {
  const config::Config cfg = small_config();
  Pipeline pipe(cfg);
  push_level_hover_telemetry(pipe);
  const cv::Mat wrong(480, 640, CV_8UC1, cv::Scalar(90)), colour(360, 640, CV_8UC3, cv::Scalar(90));
  const cv::Mat grey(360, 640, CV_8UC1, cv::Scalar(90));
  EXPECT_FALSE(pipe.accepts(wrong));
  EXPECT_FALSE(pipe.accepts(colour));
  EXPECT_TRUE(pipe.accepts(grey));
  std::int64_t t = 100'000'000;
  for (const cv::Mat* bad : {&wrong, &colour}) {
    const FrameResult& r = pipe.process(*bad, t += 33'000'000);
    EXPECT_FALSE(r.detection->frame_ok);
    EXPECT_FALSE(r.fix.valid);
    EXPECT_EQ(r.fix.status, FixStatus::bad_frame);
  }
  const FrameResult& r = pipe.process(grey, t += 33'000'000);
  EXPECT_TRUE(r.detection->frame_ok);
  EXPECT_EQ(r.fix.status, FixStatus::no_target);
}

TEST(Pipeline, ParamsConvertUnits) {
  config::Config cfg = small_config();
  cfg.smoothing.step_yaw_deg = 6.0;
  cfg.smoothing.hold_s = 0.25;
  cfg.telemetry.latency_ms = -3.5;
  cfg.height.baro_stale_ms = 200;
  const SmootherParams sp = smoother_params(cfg.smoothing);
  EXPECT_NEAR(sp.step_yaw_rad, 6.0 * kDeg, 1e-15);
  EXPECT_EQ(sp.hold_ns, 250'000'000);
  const TelemetryParams tp = telemetry_params(cfg.telemetry, cfg.height);
  EXPECT_EQ(tp.latency_ns, -3'500'000);
  EXPECT_EQ(tp.baro_stale_ns, 200'000'000);
}

}  // namespace
}  // namespace tvp::pipeline
