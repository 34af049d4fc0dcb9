// Render cost per frame at representative heights (the README's speed table uses tvp-sim's
// own report at 1280×720; this tracks regressions on a smaller frame).

#include <cmath>

#include <benchmark/benchmark.h>

#include "tvp/sim/renderer.hpp"

namespace {

void BM_RenderFrame(benchmark::State& state) {
  const double height_m = static_cast<double>(state.range(0));
  const auto cam = tvp::geometry::CameraModel::from_fov(640, 360, 70.0 * M_PI / 180.0);
  tvp::sim::Renderer r(cam, tvp::geometry::Mount{},
                       tvp::sim::make_default_scene(tvp::target::TargetSpec{}, 0.4, tvp::sim::SceneOptions{}),
                       tvp::sim::RenderOptions{});
  tvp::sim::FrameParams f;
  f.pose.uav_from_target_ned_m = {0.3, -0.2, -height_m};
  f.pose.attitude = {0.01, -0.02, 0.5};
  cv::Mat out;
  for (auto _ : state) {
    f.noise_seed++;
    r.render(f, out);
    benchmark::DoNotOptimize(out.data);
  }
  state.counters["supersampled_px"] = static_cast<double>(r.stats().pixels_supersampled);
}
BENCHMARK(BM_RenderFrame)->Arg(220)->Arg(40)->Arg(5)->Arg(1)->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
