// Instruction count of ONE detect() call under callgrind, on the same synthetic frames as
// bench_detector (textured ground, distractors, blur 1.5 px, target at 0.37/0.41 of the
// frame, angle 0.7 rad). Collection is toggled around that call only:
//
//   valgrind --tool=callgrind --collect-atstart=no callgrind_detect full 40 1920 1080
//   valgrind --tool=callgrind --collect-atstart=no callgrind_detect tracked 600
//
// Arguments: full|tracked, target side px (40), frame width and height (1920 1080).
#include <cstdio>
#include <cstdlib>
#include <cstring>

#include <valgrind/callgrind.h>

#include "synth.hpp"
#include "tvp/detector/detector.hpp"

int main(int argc, char** argv) {
  const bool tracked = argc > 1 && std::strcmp(argv[1], "tracked") == 0;
  const double size_px = argc > 2 ? std::atof(argv[2]) : 40.0;
  const int w = argc > 3 ? std::atoi(argv[3]) : 1920, h = argc > 4 ? std::atoi(argv[4]) : 1080;
  const cv::Mat img = tvp::testing::make_bench_frame(w, h, size_px);
  tvp::detector::Detector det(tvp::target::TargetSpec{}, tvp::detector::DetectorParams{}, w, h);
  det.detect(img, 0);  // warm-up; locks
  if (tracked) {
    det.detect(img, 0);  // first tracked frame (velocity settles)
  } else {
    det.reset();
  }
  CALLGRIND_TOGGLE_COLLECT;
  const auto& d = det.detect(img, 0);
  CALLGRIND_TOGGLE_COLLECT;
  std::printf("found %d mode %d region %dx%d size %.2f px\n", d.found, static_cast<int>(d.mode),
              d.search_region.width, d.search_region.height, d.size_px);
  return d.found ? 0 : 1;
}
