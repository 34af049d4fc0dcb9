// Detector timings (Google Benchmark, one thread): full-frame search at 1080p and 2160p,
// tracked sub-region. Frames are synthetic (tests/common/synth.hpp) with textured ground
// and distractors, target 40 px.
#include <benchmark/benchmark.h>

#include "synth.hpp"
#include "tvp/detector/detector.hpp"

namespace {
using tvp::detector::Detector;
using tvp::detector::DetectorParams;

cv::Mat make_frame(int w, int h, double size_px) { return tvp::testing::make_bench_frame(w, h, size_px); }

void BM_FullFrame(benchmark::State& state) {
  const int w = static_cast<int>(state.range(0)), h = static_cast<int>(state.range(1));
  const cv::Mat img = make_frame(w, h, 40);
  Detector det(tvp::target::TargetSpec{}, DetectorParams{}, w, h);
  int found = 0;
  double bin = 0, seg = 0, match = 0;
  for (auto _ : state) {
    det.reset();
    const auto& d = det.detect(img, 0);
    found += d.found;
    bin += d.timings.binarise_ms;
    seg += d.timings.segment_ms;
    match += d.timings.match_ms;
    state.counters["comps"] = d.timings.components;
    state.counters["cands"] = d.timings.candidates;
    benchmark::DoNotOptimize(d.centre_px);
  }
  state.counters["found"] = benchmark::Counter(found, benchmark::Counter::kAvgIterations);
  state.counters["bin_ms"] = benchmark::Counter(bin, benchmark::Counter::kAvgIterations);
  state.counters["seg_ms"] = benchmark::Counter(seg, benchmark::Counter::kAvgIterations);
  state.counters["match_ms"] = benchmark::Counter(match, benchmark::Counter::kAvgIterations);
}
BENCHMARK(BM_FullFrame)->Args({1920, 1080})->Args({3840, 2160})->Unit(benchmark::kMillisecond);

void BM_Tracked(benchmark::State& state) {
  const int w = 1920, h = 1080;
  const double size = static_cast<double>(state.range(0));
  const cv::Mat img = make_frame(w, h, size);
  Detector det(tvp::target::TargetSpec{}, DetectorParams{}, w, h);
  det.detect(img, 0);  // lock
  int found = 0, tracking = 0;
  for (auto _ : state) {
    const auto& d = det.detect(img, 0);
    found += d.found;
    tracking += d.mode == tvp::SearchMode::tracking;
    state.counters["cands"] = d.timings.candidates;
    state.counters["dec"] = d.timings.decimation;
    state.counters["region_px"] = d.search_region.area();
    benchmark::DoNotOptimize(d.centre_px);
  }
  state.counters["found"] = benchmark::Counter(found, benchmark::Counter::kAvgIterations);
  state.counters["tracking"] = benchmark::Counter(tracking, benchmark::Counter::kAvgIterations);
}
BENCHMARK(BM_Tracked)->Arg(12)->Arg(40)->Arg(150)->Arg(600)->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
