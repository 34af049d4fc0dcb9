// Cost of the pipeline per frame, and of its parts beyond the detector (goal <= 0.05 ms).
//   build/<dir>/bench/bench_pipeline
#include <benchmark/benchmark.h>

#include "tvp/config/config.hpp"
#include "tvp/pipeline/pipeline.hpp"
#include "tvp/sim/flight.hpp"
#include "tvp/sim/renderer.hpp"
#include "tvp/sim/scene.hpp"

namespace {

using namespace tvp;

constexpr std::int64_t kFrameNs = 33'333'333;

void BM_TelemetryAttitudeAt(benchmark::State& state) {
  pipeline::TelemetryBuffer buf(pipeline::TelemetryParams{});
  for (int i = 0; i < 1000; ++i) buf.push(AttitudeSample{i * 20'000'000LL, 0.01 * i, -0.005 * i, 0.002 * i});
  std::int64_t t = 1'000'000'000;
  for (auto _ : state) {
    benchmark::DoNotOptimize(buf.attitude_at(t));
    t = 1'000'000'000 + (t + 7'777'777) % 10'000'000'000;
  }
}
BENCHMARK(BM_TelemetryAttitudeAt);

void BM_Smoother(benchmark::State& state) {
  pipeline::Smoother s(pipeline::SmootherParams{});
  pipeline::Measurement m;
  std::int64_t t = 0;
  for (auto _ : state) {
    t += kFrameNs;
    m.t_ns = t;
    m.ned_m = Eigen::Vector3d(0.3 * std::sin(t * 1e-9), 0.2, -100);
    m.yaw_valid = true;
    benchmark::DoNotOptimize(s.update(t, &m));
  }
}
BENCHMARK(BM_Smoother);

/// One rendered 1920×1080 frame at 220 m processed again and again (the detector tracks
/// it); the counters split the time into the detector and everything else.
void BM_PipelineFrame(benchmark::State& state) {
  config::Config cfg = config::defaults();
  const double height_m = static_cast<double>(state.range(0));
  const geometry::CameraModel camera = geometry::CameraModel(cfg.camera.intrinsics);
  sim::Renderer renderer(camera, cfg.mount.mount(),
                         sim::make_default_scene(cfg.target, cfg.survey.heading_rad(), sim::SceneOptions{}),
                         sim::RenderOptions{});
  sim::FrameParams fp;
  fp.pose.uav_from_target_ned_m = Eigen::Vector3d(3.0, -2.0, -height_m);
  fp.pose.attitude = geometry::Attitude{0.02, -0.01, 0.5};
  cv::Mat img;
  renderer.render(fp, img);
  pipeline::Pipeline pipe(cfg);
  std::int64_t t = 0;
  double detect_ms = 0, beyond_ms = 0;
  std::int64_t n = 0;
  for (auto _ : state) {
    t += kFrameNs;
    pipe.push(AttitudeSample{t - 10'000'000, 0.02, -0.01, 0.5});
    pipe.push(AttitudeSample{t + 10'000'000, 0.02, -0.01, 0.5});
    pipe.push(HeightSample{t, height_m});
    const pipeline::FrameResult& r = pipe.process(img, t);
    benchmark::DoNotOptimize(r.fix.uav_ned_m);
    detect_ms += r.timings.detect_ms;
    beyond_ms += r.timings.beyond_detector_ms();
    ++n;
    if (!r.fix.valid) state.SkipWithError("no valid fix");
  }
  state.counters["detect_ms"] = detect_ms / static_cast<double>(n);
  state.counters["beyond_detector_ms"] = beyond_ms / static_cast<double>(n);
}
BENCHMARK(BM_PipelineFrame)->Arg(220)->Arg(20)->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
