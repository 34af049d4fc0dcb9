// detect() must not touch the heap in steady state (full-frame search, tracking, growing
// after a loss, re-acquisition). Global operator new is replaced in this test binary
// (tests/common/alloc_counter.cpp) and counts every allocation.
#include <gtest/gtest.h>

#include <vector>

#include "alloc_counter.hpp"
#include "synth.hpp"
#include "tvp/detector/detector.hpp"

namespace {
// The counted operators live in another translation unit, so GCC may elide a new-expression
// whose result does not escape (allowed since C++14): publish the pointer.
std::vector<int>* volatile g_escape = nullptr;

TEST(DetectorAlloc, CounterSeesAllocations) {
  const long before = tvp_test_allocation_count();
  auto* v = new std::vector<int>(1000);
  g_escape = v;
  const long after = tvp_test_allocation_count();
  delete v;
  EXPECT_GE(after - before, 2);
}

TEST(DetectorAlloc, DetectDoesNotAllocate) {
  const tvp::target::TargetSpec spec{1.0, 0.15};
  const int w = 640, h = 480;
  cv::Mat with(h, w, CV_8UC1), shadowed(h, w, CV_8UC1), without(h, w, CV_8UC1), big(h, w, CV_8UC1);
  tvp::testing::SynthTarget t;
  t.size_px = 120;
  t.centre_px = {300, 200};
  tvp::testing::SynthScene sc;
  sc.distractors = true;
  tvp::testing::render_synth(with, spec, t, sc);
  sc.shadow = true;
  tvp::testing::render_synth(shadowed, spec, t, sc);
  t.size_px = 420;
  t.centre_px = {120, 240};  // big cut by the border, small visible
  tvp::testing::render_synth(big, spec, t, sc);
  t.present = false;
  tvp::testing::render_synth(without, spec, t, sc);
  for (const auto mode : {tvp::detector::ThresholdMode::adaptive, tvp::detector::ThresholdMode::otsu,
                          tvp::detector::ThresholdMode::learned}) {
    tvp::detector::DetectorParams p;
    p.threshold_mode = mode;
    p.fx_px = 500;
    tvp::detector::Detector det(spec, p, w, h);
    const long before = tvp_test_allocation_count();
    int found = 0;
    for (int i = 0; i < 3; ++i) found += det.detect(with, 4.0).found;        // full, tracking
    found += det.detect(shadowed, 4.0).found;
    for (int i = 0; i < 6; ++i) det.detect(without, 4.0);                  // growing → full
    found += det.detect(with, -1.0).found;                                 // re-acquire
    found += det.detect(big, 1.2).found;                                   // border fallback
    det.reset();
    found += det.detect(with, 0.0).found;
    EXPECT_EQ(tvp_test_allocation_count() - before, 0) << "threshold mode " << static_cast<int>(mode);
    EXPECT_GE(found, 5);
  }
}
}  // namespace
