// detect() must not touch the heap in steady state (full-frame search, tracking, growing
// after a loss, re-acquisition). Global operator new is replaced in this test binary only
// and counts allocations while armed.
#include <gtest/gtest.h>

#include <atomic>
#include <cstdlib>
#include <new>
#include <vector>

#include "synth.hpp"
#include "tvp/detector/detector.hpp"

namespace {
std::atomic<bool> g_armed{false};
std::atomic<long> g_allocs{0};
}  // namespace

void* operator new(std::size_t n) {
  if (g_armed.load(std::memory_order_relaxed)) g_allocs.fetch_add(1, std::memory_order_relaxed);
  if (void* p = std::malloc(n ? n : 1)) return p;
  throw std::bad_alloc();
}
void* operator new[](std::size_t n) { return operator new(n); }
void operator delete(void* p) noexcept { std::free(p); }
void operator delete[](void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }
void operator delete[](void* p, std::size_t) noexcept { std::free(p); }

namespace {
TEST(DetectorAlloc, CounterSeesAllocations) {
  g_allocs = 0;
  g_armed = true;
  auto* v = new std::vector<int>(1000);
  g_armed = false;
  delete v;
  EXPECT_GE(g_allocs.load(), 2);
}

TEST(DetectorAlloc, DetectDoesNotAllocate) {
  const tvp::target::TargetSpec spec{1.0, 0.15};
  const int w = 640, h = 480;
  cv::Mat with(h, w, CV_8UC1), shadowed(h, w, CV_8UC1), without(h, w, CV_8UC1), big(h, w, CV_8UC1);
  tvp::testing::SynthTarget t;
  t.size_px = 120;
  t.center_px = {300, 200};
  tvp::testing::SynthScene sc;
  sc.distractors = true;
  tvp::testing::render_synth(with, spec, t, sc);
  sc.shadow = true;
  tvp::testing::render_synth(shadowed, spec, t, sc);
  t.size_px = 420;
  t.center_px = {120, 240};  // big cut by the border, small visible
  tvp::testing::render_synth(big, spec, t, sc);
  t.present = false;
  tvp::testing::render_synth(without, spec, t, sc);
  for (const auto mode : {tvp::detector::ThresholdMode::adaptive, tvp::detector::ThresholdMode::otsu,
                          tvp::detector::ThresholdMode::learned}) {
    tvp::detector::DetectorParams p;
    p.threshold_mode = mode;
    p.fx_px = 500;
    tvp::detector::Detector det(spec, p, w, h);
    g_allocs = 0;
    g_armed = true;
    int found = 0;
    for (int i = 0; i < 3; ++i) found += det.detect(with, 4.0).found;        // full, tracking
    found += det.detect(shadowed, 4.0).found;
    for (int i = 0; i < 6; ++i) det.detect(without, 4.0);                  // growing → full
    found += det.detect(with, -1.0).found;                                 // re-acquire
    found += det.detect(big, 1.2).found;                                   // border fallback
    det.reset();
    found += det.detect(with, 0.0).found;
    g_armed = false;
    EXPECT_EQ(g_allocs.load(), 0) << "threshold mode " << static_cast<int>(mode);
    EXPECT_GE(found, 5);
  }
}
}  // namespace
