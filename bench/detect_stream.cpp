// Full-frame search on DISTINCT frames of a recording, in order, as a camera stream
// delivers them: every frame is new to the caches (unlike bench_detector, which repeats
// one frame). All frames are decoded into memory first, so decoding is not measured.
// The detector is reset before each frame, so every frame is a full-frame search.
//
//   bench_detect_stream RECORDING [--frames N] [--save-first PNG]   frames of a recording (e.g. tvp-sim)
//   bench_detect_stream --town [--frames N]      a flight over town.hpp's procedural town:
//        1920×1080 crops of a town mosaic moving 64 px right and 16 px down per frame
//        (~5 m at 12 px/m: 30 fps at ~160 m/s, or a few fps at flying speed), each with its
//        own sensor noise (σ 2 DN); no target.
//   valgrind --tool=callgrind --collect-atstart=no --cache-sim=yes bench_detect_stream --town --frames 20
//
// Prints per-frame wall time (mean, p50, p95, max), the detector's own stage times, the
// components and candidates per frame, and how many frames had a detection (on a
// target-free flight it must be 0). Each detect() is a measurement region (region.hpp).
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>
#include <vector>

#include <opencv2/core/utility.hpp>
#include <opencv2/imgcodecs.hpp>

#include "region.hpp"
#include "town.hpp"
#include "tvp/detector/detector.hpp"
#include "tvp/recording/recording.hpp"

int main(int argc, char** argv) {
  if (argc < 2) {
    std::fprintf(stderr, "usage: %s RECORDING|--town [--frames N]\n", argv[0]);
    return 2;
  }
  const bool town = std::strcmp(argv[1], "--town") == 0;
  int max_frames = town ? 60 : 1 << 30;
  std::string save_first;
  for (int i = 2; i + 1 < argc; ++i) {
    if (std::strcmp(argv[i], "--frames") == 0) max_frames = std::atoi(argv[i + 1]);
    if (std::strcmp(argv[i], "--save-first") == 0) save_first = argv[i + 1];  // PNG of frame 0
  }
  cv::setNumThreads(1);
  std::vector<cv::Mat> frames;
  if (town) {
    constexpr int kW = 1920, kH = 1080, kStepX = 64, kStepY = 16;
    constexpr double kNoiseDn = 2.0;
    const cv::Mat mosaic = tvp::bench::make_town(kW + kStepX * max_frames, kH + kStepY * max_frames, 12.0, 2024);
    cv::Mat noise(kH, kW, CV_16S);
    for (int i = 0; i < max_frames; ++i) {
      cv::Mat frame;
      mosaic(cv::Rect(i * kStepX, i * kStepY, kW, kH)).convertTo(frame, CV_16S);
      cv::randn(noise, 0, kNoiseDn);
      frame += noise;
      frame.convertTo(frame, CV_8U);
      frames.push_back(frame);
    }
  } else {
    tvp::recording::RecordingReader rec(argv[1]);
    cv::Mat f;
    tvp::recording::FrameRow row;
    while (static_cast<int>(frames.size()) < max_frames && rec.next(f, row)) frames.push_back(f.clone());
  }
  if (frames.empty()) {
    std::fprintf(stderr, "%s: no frames\n", argv[1]);
    return 1;
  }
  if (!save_first.empty()) cv::imwrite(save_first, frames[0]);
  const int w = frames[0].cols, h = frames[0].rows;
  tvp::detector::Detector det(tvp::target::TargetSpec{}, tvp::detector::DetectorParams{}, w, h);
  std::vector<double> ms;
  double bin = 0, seg = 0, match = 0, comps = 0, cands = 0;
  int found = 0;
  for (const cv::Mat& frame : frames) {
    det.reset();
    const auto t0 = std::chrono::steady_clock::now();
    tvp::bench::region_begin();
    const auto& d = det.detect(frame, 0);
    tvp::bench::region_end();
    ms.push_back(std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count());
    found += d.found;
    bin += d.timings.binarise_ms;
    seg += d.timings.segment_ms;
    match += d.timings.match_ms;
    comps += d.timings.components;
    cands += d.timings.candidates;
  }
  const double n = static_cast<double>(ms.size());
  double sum = 0;
  for (double m : ms) sum += m;
  std::vector<double> sorted = ms;
  std::sort(sorted.begin(), sorted.end());
  const auto pct = [&](double p) { return sorted[static_cast<std::size_t>(p * (n - 1) + 0.5)]; };
  std::printf("frames %zu (%dx%d, distinct), detections %d\n", ms.size(), w, h, found);
  std::printf("detect ms: mean %.2f p50 %.2f p95 %.2f max %.2f\n", sum / n, pct(0.5), pct(0.95), sorted.back());
  std::printf("stages ms (mean): binarise %.2f segment %.2f match %.2f\n", bin / n, seg / n, match / n);
  std::printf("per frame: components %.0f candidates %.1f\n", comps / n, cands / n);
  return 0;
}
