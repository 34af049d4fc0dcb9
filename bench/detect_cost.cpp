// Instructions per detect() on the synthetic benchmark frame (the frame of bench_detector
// and callgrind_detect: textured ground, distractors, blur 1.5 px, one target), counted
// over REPEAT calls, each inside a measurement region (region.hpp):
//
//   valgrind --tool=callgrind --collect-atstart=no bench_detect_cost full 40 1920 1080 5
//   qemu-aarch64 -L SYSROOT -plugin insn_count.so,out=F bench_detect_cost tracked 600 1920 1080 5
//
// Arguments: full|tracked, target side px (40), frame width and height (1920 1080), REPEAT (5).
// full: the detector is reset before every call (full-frame search); tracked: it locks on
// two untimed calls, then every call tracks. Prints the per-call counters; exit 1 when the
// target was not found (a cost of a failed search is not the cost asked for).
#include <cstdio>
#include <cstdlib>
#include <cstring>

#include <opencv2/core/utility.hpp>

#include "region.hpp"
#include "synth.hpp"
#include "tvp/detector/detector.hpp"

int main(int argc, char** argv) {
  const bool tracked = argc > 1 && std::strcmp(argv[1], "tracked") == 0;
  const double size_px = argc > 2 ? std::atof(argv[2]) : 40.0;
  const int w = argc > 3 ? std::atoi(argv[3]) : 1920, h = argc > 4 ? std::atoi(argv[4]) : 1080;
  const int repeat = argc > 5 ? std::atoi(argv[5]) : 5;
  cv::setNumThreads(1);  // the detector is single-threaded; keep OpenCV's helpers so too
  const cv::Mat img = tvp::testing::make_bench_frame(w, h, size_px);
  tvp::detector::Detector det(tvp::target::TargetSpec{}, tvp::detector::DetectorParams{}, w, h);
  det.detect(img, 0);
  if (tracked) det.detect(img, 0);  // the first tracked frame settles the velocity
  int found = 0;
  for (int i = 0; i < repeat; ++i) {
    if (!tracked) det.reset();
    tvp::bench::region_begin();
    const auto& d = det.detect(img, 0);
    tvp::bench::region_end();
    found += d.found;
    if (i == repeat - 1)
      std::printf("%s %.0f px %dx%d: found %d/%d mode %d region %dx%d components %d candidates %d\n",
                  tracked ? "tracked" : "full", size_px, w, h, found, repeat, static_cast<int>(d.mode),
                  d.search_region.width, d.search_region.height, d.timings.components, d.timings.candidates);
  }
  return found == repeat ? 0 : 1;
}
