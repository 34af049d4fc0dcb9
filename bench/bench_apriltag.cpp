// Side-by-side: the tvp detector against AprilTag 3 (tag36h11) on the same frames.
// Ground: tvp::sim frames of the default scene without the target (textured ground,
// distractors), noise-free; then the target — ours (tvp::target raster) or a tag36h11
// tag of the same side (its full 10-cell extent) — is composited by the exact homography
// of the pose, and the same motion blur (<= 3 px) and noise (σ = 3 DN) are added to both.
// Sizes 10–600 px log-uniform, all rotations, tilt <= 20°. One thread.
//
//   bench_apriltag [--frames=N] [--benchmark_filter=...]
// Counters: det_rate = fraction of frames where the target was found within
// max(3 px, 0.1·size) of the truth (rate_10_20 etc.: the same per apparent size, px);
// ms per frame is Google Benchmark's time.
#include <benchmark/benchmark.h>

#include <cmath>
#include <cstdio>
#include <cstring>
#include <memory>
#include <numbers>
#include <random>
#include <string>
#include <vector>

#include <apriltag/apriltag.h>
#include <apriltag/tag36h11.h>
#include <opencv2/imgproc.hpp>

#include "tvp/detector/detector.hpp"
#include "tvp/geometry/locate.hpp"
#include "tvp/sim/renderer.hpp"
#include "tvp/sim/scene.hpp"

namespace {
namespace geo = tvp::geometry;
namespace sim = tvp::sim;
constexpr double kPi = std::numbers::pi;
constexpr double kDeg = kPi / 180.0;
constexpr int kW = 1920, kH = 1080;

struct Frame {
  cv::Mat ours, tag;
  Eigen::Vector2d centre_px;
  double size_px = 0;
};

std::vector<Frame>& frames() {
  static std::vector<Frame> f;
  return f;
}
int g_frames = 24;

// Composite an n×n raster (CV_8UC1, 255 = white) over the ground through homography Hm
// (raster pixel → image pixel), albedo black 0.05 / white 0.85 like the renderer.
void composite(const cv::Mat& ground_f, const cv::Mat& raster, const cv::Mat& Hm, cv::Mat& out_f) {
  cv::Mat rf, mask, warped, wmask;
  raster.convertTo(rf, CV_32F, (0.85 - 0.05) * 230.0 / 255.0, 0.05 * 230.0);
  mask = cv::Mat::ones(raster.size(), CV_32F);
  cv::warpPerspective(rf, warped, Hm, ground_f.size(), cv::INTER_LINEAR, cv::BORDER_CONSTANT, 0);
  cv::warpPerspective(mask, wmask, Hm, ground_f.size(), cv::INTER_LINEAR, cv::BORDER_CONSTANT, 0);
  out_f = ground_f.mul(1.0 - wmask) + warped;
}

void finish(const cv::Mat& lin, const cv::Mat& kernel, std::uint64_t seed, cv::Mat& out) {
  cv::Mat b;
  cv::filter2D(lin, b, -1, kernel, cv::Point(-1, -1), 0, cv::BORDER_REFLECT);
  cv::Mat noise(b.size(), CV_32F);
  cv::theRNG().state = seed;
  cv::randn(noise, 0, 3.0);
  b += noise;
  b.convertTo(out, CV_8U);
}

void make_frames() {
  if (!frames().empty()) return;
  const tvp::target::TargetSpec spec;
  const auto cam = geo::CameraModel::from_fov(kW, kH, 70.0 * kDeg);
  const geo::Mount mount;
  sim::SceneOptions so;
  so.target_present = false;
  so.seed = 11;
  sim::RenderOptions ro;
  ro.read_noise_dn = 0;
  ro.shot_noise_dn = 0;
  ro.vignetting = 0;
  sim::Renderer r(cam, mount, sim::make_default_scene(spec, 0.0, so), ro);
  const double fx = cam.intrinsics().fx_px;
  std::mt19937_64 rng(2024);
  std::uniform_real_distribution<double> U(0, 1);
  // tag36h11 id 0 with its white border: 10×10 cells = the target's full extent.
  apriltag_family_t* tf = tag36h11_create();
  image_u8_t* tim = apriltag_to_image(tf, 0);
  cv::Mat tag_cells(tim->height, tim->width, CV_8UC1);
  for (int y = 0; y < tim->height; ++y) std::memcpy(tag_cells.ptr(y), tim->buf + y * tim->stride, static_cast<std::size_t>(tim->width));
  image_u8_destroy(tim);
  tag36h11_destroy(tf);
  cv::Mat ground8;
  for (int i = 0; i < g_frames; ++i) {
    const double size = 10.0 * std::pow(60.0, U(rng));
    const double h = fx * spec.big_size_m / size;
    sim::FrameParams fp;
    fp.pose.attitude = {(2 * U(rng) - 1) * 20 * kDeg, (2 * U(rng) - 1) * 20 * kDeg, (2 * U(rng) - 1) * kPi};
    fp.pose.uav_from_target_ned_m = {(2 * U(rng) - 1) * h * 0.25, (2 * U(rng) - 1) * h * 0.4, -h};
    const auto proj = [&](double x, double y) {
      return geo::project_ground_point(cam, mount, fp.pose.attitude, fp.pose.uav_from_target_ned_m, {y, x, 0.0});
    };
    const double L = spec.big_size_m;
    const auto c = proj(0, 0);
    const auto p0 = proj(-L / 2, L / 2), p1 = proj(L / 2, L / 2), p2 = proj(L / 2, -L / 2), p3 = proj(-L / 2, -L / 2);
    if (!c || !p0 || !p1 || !p2 || !p3) {
      --i;
      continue;
    }
    bool inside = true;
    for (const auto& p : {*p0, *p1, *p2, *p3}) inside = inside && cam.in_image(p, 2.0);
    if (!inside) {
      --i;
      continue;
    }
    r.render(fp, ground8);
    cv::Mat ground_f;
    ground8.convertTo(ground_f, CV_32F);
    const double side_img = std::sqrt(0.5 * std::abs(((*p0 - *p2).x() * (*p1 - *p3).y() - (*p0 - *p2).y() * (*p1 - *p3).x())));
    const int n = std::clamp(static_cast<int>(2 * side_img), 64, 2048);
    const cv::Mat ours_r = tvp::target::render_pattern(spec, tvp::TargetKind::big, n, 2);
    cv::Mat tag_r;
    cv::resize(tag_cells, tag_r, cv::Size(n, n), 0, 0, cv::INTER_NEAREST);
    const cv::Point2f src[4] = {{-0.5f, -0.5f}, {n - 0.5f, -0.5f}, {n - 0.5f, n - 0.5f}, {-0.5f, n - 0.5f}};
    const cv::Point2f dst[4] = {{static_cast<float>(p0->x()), static_cast<float>(p0->y())},
                                {static_cast<float>(p1->x()), static_cast<float>(p1->y())},
                                {static_cast<float>(p2->x()), static_cast<float>(p2->y())},
                                {static_cast<float>(p3->x()), static_cast<float>(p3->y())}};
    const cv::Mat Hm = cv::getPerspectiveTransform(src, dst);
    // Pre-blur the rasters by their downsampling ratio (anti-aliasing of the warp).
    const double sig = 0.5 * n / std::max(1.0, side_img);
    cv::Mat ours_b, tag_b;
    cv::GaussianBlur(ours_r, ours_b, cv::Size(0, 0), sig);
    cv::GaussianBlur(tag_r, tag_b, cv::Size(0, 0), sig);
    cv::Mat lin_ours, lin_tag;
    composite(ground_f, ours_b, Hm, lin_ours);
    composite(ground_f, tag_b, Hm, lin_tag);
    const double blur = 3.0 * U(rng), dir = kPi * U(rng);
    const int kn = 7;
    cv::Mat k = cv::Mat::zeros(kn, kn, CV_32F);
    for (int s = 0; s <= 32; ++s) {
      const double t = (s / 32.0 - 0.5) * blur;
      const int x = static_cast<int>(std::lround(3 + t * std::cos(dir))), y = static_cast<int>(std::lround(3 + t * std::sin(dir)));
      k.at<float>(y, x) += 1.0f;
    }
    k /= cv::sum(k)[0];
    Frame f;
    finish(lin_ours, k, 100 + static_cast<std::uint64_t>(i), f.ours);
    finish(lin_tag, k, 100 + static_cast<std::uint64_t>(i), f.tag);
    f.centre_px = *c;
    f.size_px = side_img;
    frames().push_back(std::move(f));
  }
}

// Detection rate per apparent size (px): [10,20), [20,50), [50,600].
struct SizeBins {
  long n[3] = {0, 0, 0}, ok[3] = {0, 0, 0};
  void add(double size_px, bool hit) {
    const int b = size_px < 20 ? 0 : size_px < 50 ? 1 : 2;
    ++n[b];
    ok[b] += hit;
  }
  void report(benchmark::State& state) const {
    const char* names[3] = {"rate_10_20", "rate_20_50", "rate_50_600"};
    for (int b = 0; b < 3; ++b) {
      if (n[b] > 0) state.counters[names[b]] = static_cast<double>(ok[b]) / static_cast<double>(n[b]);
    }
  }
};

void BM_Tvp(benchmark::State& state) {
  make_frames();
  tvp::detector::Detector det(tvp::target::TargetSpec{}, tvp::detector::DetectorParams{}, kW, kH);
  std::size_t i = 0;
  long n = 0, ok = 0;
  SizeBins bins;
  for (auto _ : state) {
    const Frame& f = frames()[i++ % frames().size()];
    det.reset();
    const auto& d = det.detect(f.ours, -1.0);
    ++n;
    const bool hit = d.found && (d.centre_px - f.centre_px).norm() < std::max(3.0, 0.1 * f.size_px);
    ok += hit;
    bins.add(f.size_px, hit);
  }
  state.counters["det_rate"] = static_cast<double>(ok) / static_cast<double>(n);
  bins.report(state);
}

void BM_AprilTag(benchmark::State& state) {
  make_frames();
  apriltag_family_t* tf = tag36h11_create();
  apriltag_detector_t* td = apriltag_detector_create();
  apriltag_detector_add_family(td, tf);
  td->quad_decimate = static_cast<float>(state.range(0));
  td->nthreads = 1;
  std::size_t i = 0;
  long n = 0, ok = 0;
  SizeBins bins;
  for (auto _ : state) {
    const Frame& f = frames()[i++ % frames().size()];
    image_u8_t im{f.tag.cols, f.tag.rows, static_cast<int32_t>(f.tag.step), const_cast<uint8_t*>(f.tag.data)};
    zarray_t* dets = apriltag_detector_detect(td, &im);
    bool hit = false;
    for (int k = 0; k < zarray_size(dets); ++k) {
      apriltag_detection_t* d;
      zarray_get(dets, k, &d);
      // The tag's centre c is in OpenCV pixel convention (0,0 = top-left pixel centre).
      const Eigen::Vector2d c(d->c[0], d->c[1]);
      hit = hit || (d->id == 0 && (c - f.centre_px).norm() < std::max(3.0, 0.1 * f.size_px));
    }
    apriltag_detections_destroy(dets);
    ++n;
    ok += hit;
    bins.add(f.size_px, hit);
  }
  state.counters["det_rate"] = static_cast<double>(ok) / static_cast<double>(n);
  bins.report(state);
  apriltag_detector_destroy(td);
  tag36h11_destroy(tf);
}

}  // namespace

int main(int argc, char** argv) {
  for (int i = 1; i < argc; ++i) {
    if (std::strncmp(argv[i], "--frames=", 9) == 0) g_frames = std::max(1, std::atoi(argv[i] + 9));
  }
  benchmark::Initialize(&argc, argv);
  // Every benchmark processes each frame exactly once (iterations = frames), so that the
  // detection rates are over the same frame set.
  benchmark::RegisterBenchmark("BM_Tvp", BM_Tvp)->Unit(benchmark::kMillisecond)->Iterations(g_frames);
  benchmark::RegisterBenchmark("BM_AprilTag", BM_AprilTag)
      ->Arg(1)->Arg(2)->ArgName("decimate")->Unit(benchmark::kMillisecond)->Iterations(g_frames);
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
