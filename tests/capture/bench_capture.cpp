// Capture costs on this machine (Google Benchmark):
//   ExtractPackedLuma  — the one pass that turns YUYV into luma (GREY/NV12 need none);
//   Handoff            — capture thread → consumer: from the device handing a frame over to
//                        next() returning it, with the consumer already waiting (counter
//                        handoff_us, median of the iterations).
//   taskset -c 1 build/release/tests/capture/bench_capture --benchmark_repetitions=5
#include <algorithm>
#include <vector>

#include <benchmark/benchmark.h>

#include "fake_device.hpp"
#include "tvp/capture/device.hpp"
#include "tvp/capture/luma.hpp"

namespace {

using namespace tvp::capture;

void ExtractPackedLuma(benchmark::State& state) {
  const int w = static_cast<int>(state.range(0)), h = static_cast<int>(state.range(1));
  std::vector<std::uint8_t> src(static_cast<std::size_t>(w) * h * 2), dst(static_cast<std::size_t>(w) * h);
  for (std::size_t i = 0; i < src.size(); ++i) src[i] = static_cast<std::uint8_t>(i * 7);
  for (auto _ : state) {
    extract_packed_luma(src.data(), 2 * w, w, h, 0, dst.data(), w);
    benchmark::DoNotOptimize(dst.data());
    benchmark::ClobberMemory();
  }
  state.SetBytesProcessed(state.iterations() * static_cast<std::int64_t>(src.size()));
}
BENCHMARK(ExtractPackedLuma)->Args({1920, 1080})->Args({1280, 720})->Unit(benchmark::kMicrosecond);

void Handoff(benchmark::State& state) {
  testing::FakeScript script;
  script.width_px = 1920;
  script.height_px = 1080;
  script.interval = std::chrono::microseconds(2000);  // the consumer is always waiting first
  SourceOptions options;
  auto source = make_threaded_source(std::make_unique<testing::FakeDevice>(script), Logger([](auto, auto, auto) {}),
                                     options);
  Frame f;
  std::vector<double> latency_us;
  latency_us.reserve(100000);
  for (auto _ : state) {
    if (source->next(f, std::chrono::seconds(1)) != Status::ok) {
      state.SkipWithError("no frame");
      break;
    }
    latency_us.push_back(static_cast<double>(monotonic_now_ns() - f.dequeue_ns()) / 1e3);
  }
  f.release();
  std::sort(latency_us.begin(), latency_us.end());
  if (!latency_us.empty()) {
    state.counters["handoff_us"] = latency_us[latency_us.size() / 2];
    state.counters["handoff_p99_us"] = latency_us[latency_us.size() * 99 / 100];
  }
}
BENCHMARK(Handoff)->Iterations(500)->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
