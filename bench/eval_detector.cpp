// eval_detector: the detector's bars measured on frames from the project's renderer
// (tvp::sim) with exact truth. Six parts:
//   A  accuracy: random poses giving target sizes 10–600 px (log-uniform), all rotations,
//      tilt up to --tilt-deg, noise σ = --noise-dn, motion blur up to --max-blur-px;
//      half the frames evaluate the big target, half the small one (a detector told to
//      prefer the small target); full-frame search on every frame;
//   B  false detections: frames of the default scene without the target (distractors:
//      lines, rectangles, an "H" pad, shadows) at 5–320 m;
//   C  landing from 60 m to 0.3 m (renderer's landing scenario) with tracking, checking
//      the big/small choice of every frame;
//   D  dusk: dim frames (target white 30–250 DN, black ~3 DN, dark ground), read noise up
//      to 5 DN, JPEG quality 75–95, and a pole's shadow 0.1–0.3 m wide crossing the whole
//      image and the target; sizes 20–200 px, full-frame search; availability per white
//      level (bar >= 95 %) and, on the same scenes without the target, false detections (bar 0);
//   E  border hand-off: hovers at 6–15 m drifting so the big target leaves the image at
//      2–12 px per frame (blurred along the motion by up to half of it, tilted up to
//      ±8°), tracking; every frame in which one of the two targets is entirely in view at
//      >= 12 px must find it (the small one once the big one is cut);
//   F  a mast's shadow band over part of a 12–60 px target (0.1–0.5 of the side wide,
//      30–60 % dark): detection rate and the angle and centre errors, against the same
//      scenes without the band (a fixed band biases a hover's heading; no bar yet).
// With --check the exit status is 1 when a bar is missed. CTest runs a small variant.
//
//   eval_detector --frames 2000 --no-target-frames 2000 --landing-frames 600 --check

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <numbers>
#include <random>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "tvp/detector/detector.hpp"
#include "tvp/geometry/locate.hpp"
#include "tvp/sim/flight.hpp"
#include "tvp/sim/renderer.hpp"
#include "tvp/sim/scene.hpp"

namespace {
using tvp::TargetKind;
using tvp::detector::Detector;
using tvp::detector::DetectorParams;
namespace geo = tvp::geometry;
namespace sim = tvp::sim;
constexpr double kPi = std::numbers::pi;
constexpr double kDeg = kPi / 180.0;

double quantile(std::vector<double> v, double q) {
  if (v.empty()) return std::nan("");
  std::sort(v.begin(), v.end());
  const double pos = q * static_cast<double>(v.size() - 1);
  const auto i = static_cast<std::size_t>(pos);
  const double f = pos - static_cast<double>(i);
  return i + 1 < v.size() ? v[i] * (1 - f) + v[i + 1] * f : v[i];
}

double wrap(double a) {
  while (a > kPi) a -= 2 * kPi;
  while (a <= -kPi) a += 2 * kPi;
  return a;
}

struct Truth {
  bool ok = false;
  Eigen::Vector2d centre_px;
  double angle_rad = 0;
  double size_px = 0;       // apparent side of the evaluated target (sqrt of projected area)
  bool fully_inside = false;  // the evaluated target's extent is inside the image
};

// Truth by projecting target-plane points with the geometry library (distortion included).
Truth truth_for(const geo::CameraModel& cam, const geo::Mount& mount, const sim::Pose& pose, double heading,
                double side_m) {
  Truth t;
  const auto proj = [&](double x, double y) {
    const Eigen::Vector2d ne = sim::ne_from_target_axes({x, y}, heading);
    return geo::project_ground_point(cam, mount, pose.attitude, pose.uav_from_target_ned_m, {ne.x(), ne.y(), 0.0});
  };
  const auto c = proj(0, 0);
  const auto up = proj(0, 0.01 * side_m);
  if (!c || !up) return t;
  t.centre_px = *c;
  const Eigen::Vector2d d = *up - *c;
  t.angle_rad = std::atan2(d.x(), -d.y());
  // Projected area of the square extent (shoelace over its outline), and inside test.
  double area = 0;
  bool inside = true;
  std::vector<Eigen::Vector2d> pts;
  const int n = 16;
  for (int side = 0; side < 4; ++side) {
    for (int i = 0; i < n; ++i) {
      const double s = -0.5 + static_cast<double>(i) / n;
      double x = 0, y = 0;
      switch (side) {
        case 0: x = s; y = -0.5; break;
        case 1: x = 0.5; y = s; break;
        case 2: x = -s; y = 0.5; break;
        default: x = -0.5; y = -s; break;
      }
      const auto p = proj(x * side_m, y * side_m);
      if (!p) return t;
      pts.push_back(*p);
      inside = inside && cam.in_image(*p, 1.0);
    }
  }
  for (std::size_t i = 0; i < pts.size(); ++i) {
    const auto& a = pts[i];
    const auto& b = pts[(i + 1) % pts.size()];
    area += a.x() * b.y() - b.x() * a.y();
  }
  t.size_px = std::sqrt(std::abs(0.5 * area));
  t.fully_inside = inside;
  t.ok = true;
  return t;
}

/// A hover over the target seen anywhere in the middle 60 % of the view at height h:
/// roll/pitch up to ±tilt_deg, any yaw. Draws five numbers from rng (parts D and F).
template <class Rng, class Dist>
sim::Pose random_hover_view(Rng& rng, Dist& U, double h, double tilt_deg, int width, int height, double fx) {
  sim::Pose pose;
  pose.attitude = {(2 * U(rng) - 1) * tilt_deg * kDeg, (2 * U(rng) - 1) * tilt_deg * kDeg, (2 * U(rng) - 1) * kPi};
  const double fx_m = h * 0.5 * width / fx * 0.6, fy_m = h * 0.5 * height / fx * 0.6;
  pose.uav_from_target_ned_m = {(2 * U(rng) - 1) * fy_m, (2 * U(rng) - 1) * fx_m, -h};
  return pose;
}

struct Bin {
  int n = 0, found = 0;
};

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"Detector evaluation on tvp::sim frames"};
  int frames = 200, no_target_frames = 100, landing_frames = 200, dusk_frames = 0, border_runs = 0, width = 1920,
      height = 1080;
  double dusk_white = 0, dusk_size = 0, dusk_noise = 0, dusk_darkness = 0.6, border_tilt_deg = 8, border_exposure = 0.5,
         band_min_px = 12, band_max_px = 60, band_max_width = 0.5;
  int band_frames = 0;
  int dusk_quality = 0;
  double min_size = 10, max_size = 600, noise_dn = 3, max_blur = 3, tilt_deg = 20;
  std::uint64_t seed = 1;
  bool check = false, verbose = false;
  std::string dump_dir;
  app.add_option("--frames", frames, "Part A frames")->capture_default_str();
  app.add_option("--no-target-frames", no_target_frames, "Part B frames")->capture_default_str();
  app.add_option("--landing-frames", landing_frames, "Part C frames")->capture_default_str();
  app.add_option("--dusk-frames", dusk_frames, "Part D frames (each also rendered without the target)")
      ->capture_default_str();
  app.add_option("--border-runs", border_runs, "Part E drifts out of the view")->capture_default_str();
  app.add_option("--band-frames", band_frames, "Part F: shadow-band scenes (each also without the band)")
      ->capture_default_str();
  app.add_option("--band-min-px", band_min_px, "Part F: smallest target side, px")->capture_default_str();
  app.add_option("--band-max-px", band_max_px, "Part F: largest target side, px")->capture_default_str();
  app.add_option("--band-max-width", band_max_width, "Part F: widest band, share of the side")->capture_default_str();
  app.add_option("--border-tilt-deg", border_tilt_deg, "Part E: max roll/pitch, degrees")->capture_default_str();
  app.add_option("--border-exposure", border_exposure, "Part E: max motion blur / image motion per frame")
      ->capture_default_str();
  app.add_option("--dusk-white-dn", dusk_white, "Part D: fixed white level, DN (0 = 30-250 log-uniform)");
  app.add_option("--dusk-size-px", dusk_size, "Part D: fixed big-target size, px (0 = 20-200 log-uniform)");
  app.add_option("--dusk-noise-dn", dusk_noise, "Part D: fixed read noise, DN (0 = 1-5 uniform)");
  app.add_option("--dusk-jpeg-quality", dusk_quality, "Part D: fixed JPEG quality (0 = 75-95 uniform)");
  app.add_option("--dusk-shadow-darkness", dusk_darkness, "Part D: 1 - light inside the pole's shadow")
      ->capture_default_str();
  app.add_option("--min-size-px", min_size)->capture_default_str();
  app.add_option("--max-size-px", max_size)->capture_default_str();
  app.add_option("--noise-dn", noise_dn, "Sensor noise σ, DN")->capture_default_str();
  app.add_option("--max-blur-px", max_blur, "Motion blur length, px")->capture_default_str();
  app.add_option("--tilt-deg", tilt_deg, "Max roll/pitch, degrees")->capture_default_str();
  app.add_option("--width-px", width)->capture_default_str();
  app.add_option("--height-px", height)->capture_default_str();
  app.add_option("--seed", seed)->capture_default_str();
  app.add_flag("--check", check, "Exit 1 when a bar is missed");
  app.add_flag("--verbose", verbose, "Print every miss");
  app.add_option("--dump-dir", dump_dir, "Write missed / falsely detected frames here as PNG");
  CLI11_PARSE(app, argc, argv);

  const tvp::target::TargetSpec spec;
  const auto cam = geo::CameraModel::from_fov(width, height, 70.0 * kDeg);
  const geo::Mount mount;
  const double fx = cam.intrinsics().fx_px;
  sim::RenderOptions ro;
  ro.read_noise_dn = noise_dn;  // σ = noise_dn exactly (no shot noise): the bar's condition
  ro.shot_noise_dn = 0.0;
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> U(0.0, 1.0);
  bool pass = true;
  cv::Mat img;

  // ---------------- Part A ----------------
  if (frames > 0) {
    const double heading = 0.4;
    sim::SceneOptions so;
    so.seed = seed;
    sim::Renderer r(cam, mount, sim::make_default_scene(spec, heading, so), ro);
    DetectorParams pb;
    pb.fx_px = fx;
    DetectorParams ps = pb;
    ps.thresh_val_px2_per_m = 1e-3;  // always prefer the small target when it is found
    Detector det_big(spec, pb, width, height), det_small(spec, ps, width, height);
    std::vector<double> c_err, a_err, ms;
    const double edges[] = {10, 20, 50, 100, 200, 400, 601};
    Bin bins[2][6];
    int n_eval = 0, n_found = 0;
    for (int i = 0; i < frames; ++i) {
      const bool small = (i % 2) == 1;
      const double side = small ? spec.small_size_m : spec.big_size_m;
      Truth t;
      sim::Pose pose;
      for (int attempt = 0; attempt < 50; ++attempt) {
        const double size = min_size * std::pow(max_size / min_size, U(rng));
        const double h = fx * side / size;
        pose.attitude = {(2 * U(rng) - 1) * tilt_deg * kDeg, (2 * U(rng) - 1) * tilt_deg * kDeg, (2 * U(rng) - 1) * kPi};
        // Offset so the target lands anywhere in the middle 80 % of the view.
        const double fx_m = h * 0.5 * width / fx * 0.8, fy_m = h * 0.5 * height / fx * 0.8;
        pose.uav_from_target_ned_m = {(2 * U(rng) - 1) * fy_m, (2 * U(rng) - 1) * fx_m, -h};
        t = truth_for(cam, mount, pose, heading, side);
        if (t.ok && t.fully_inside && t.size_px >= min_size && t.size_px <= max_size) break;
        t.ok = false;
      }
      if (!t.ok) continue;
      sim::FrameParams fp;
      fp.pose = pose;
      const double blur = max_blur * U(rng), bdir = 2 * kPi * U(rng);
      fp.blur_px = {blur * std::cos(bdir), blur * std::sin(bdir)};
      fp.noise_seed = seed * 1000003 + static_cast<std::uint64_t>(i);
      r.render(fp, img);
      Detector& det = small ? det_small : det_big;
      det.reset();
      const auto& d = det.detect(img, -pose.uav_from_target_ned_m.z());
      const TargetKind want = small ? TargetKind::small : TargetKind::big;
      const double ce = (d.centre_px - t.centre_px).norm();
      const bool ok = d.found && d.target == want && ce < std::max(3.0, 0.1 * t.size_px);
      ++n_eval;
      int b = 0;
      while (b < 5 && t.size_px >= edges[b + 1]) ++b;
      ++bins[small][b].n;
      if (ok) {
        ++n_found;
        ++bins[small][b].found;
        c_err.push_back(ce);
        a_err.push_back(std::abs(wrap(d.angle_rad - t.angle_rad)) / kDeg);
        ms.push_back(d.timings.total_ms);
        if (verbose) {
          std::printf("  ok: %s size %.1f (det %.1f) tilt %.1f/%.1f blur %.1f c_err %.3f a_err %.3f score %.3f W %.0f K %.0f\n",
                      small ? "small" : "big", t.size_px, d.size_px, pose.attitude.roll_rad / kDeg,
                      pose.attitude.pitch_rad / kDeg, blur, ce, a_err.back(), d.score, d.white_dn, d.black_dn);
        }
      } else {
        if (!dump_dir.empty()) cv::imwrite(dump_dir + "/miss_" + std::to_string(i) + ".png", img);
        if (verbose) std::printf("  miss: %s size %.1f blur %.1f found %d kind %d c_err %.2f score %.3f\n", small ? "small" : "big",
                    t.size_px, blur, d.found, static_cast<int>(d.target), ce, d.score);
        if (verbose) {
          std::printf("        truth %.2f %.2f h %.3f\n", t.centre_px.x(), t.centre_px.y(), -pose.uav_from_target_ned_m.z());
        }
      }
    }
    const double rate = n_eval ? static_cast<double>(n_found) / n_eval : 0;
    std::printf("A accuracy (%d frames, sizes %.0f-%.0f px, tilt <= %.0f deg, noise %.1f DN, blur <= %.1f px)\n", n_eval,
                min_size, max_size, tilt_deg, noise_dn, max_blur);
    for (int k = 0; k < 2; ++k) {
      std::printf("  %s:", k ? "small" : "big  ");
      for (int b = 0; b < 6; ++b) {
        std::printf(" [%3.0f,%3.0f) %d/%d", edges[b], edges[b + 1], bins[k][b].found, bins[k][b].n);
      }
      std::printf("\n");
    }
    const double cm = quantile(c_err, 0.5), c95 = quantile(c_err, 0.95);
    const double am = quantile(a_err, 0.5), a95 = quantile(a_err, 0.95);
    std::printf("  detection rate %.2f %% (bar >= 99 %%)\n", 100 * rate);
    std::printf("  centre error median %.3f px (bar <= 0.2), p95 %.3f px (bar <= 0.7)\n", cm, c95);
    std::printf("  angle error median %.3f deg (bar <= 0.5), p95 %.3f deg (bar <= 2)\n", am, a95);
    std::printf("  full-frame detect time median %.2f ms, p95 %.2f ms (this machine, incl. contention)\n",
                quantile(ms, 0.5), quantile(ms, 0.95));
    pass = pass && rate >= 0.99 && cm <= 0.2 && c95 <= 0.7 && am <= 0.5 && a95 <= 2.0;
  }

  // ---------------- Part B ----------------
  if (no_target_frames > 0) {
    sim::SceneOptions so;
    so.seed = seed + 17;
    so.target_present = false;
    so.distractors = true;
    sim::Renderer r(cam, mount, sim::make_default_scene(spec, 0.0, so), ro);
    DetectorParams p;
    p.fx_px = fx;
    Detector det(spec, p, width, height);
    int false_det = 0, n = 0;
    for (int i = 0; i < no_target_frames; ++i) {
      const double h = 5.0 * std::pow(320.0 / 5.0, U(rng));
      sim::FrameParams fp;
      fp.pose.attitude = {(2 * U(rng) - 1) * tilt_deg * kDeg, (2 * U(rng) - 1) * tilt_deg * kDeg, (2 * U(rng) - 1) * kPi};
      fp.pose.uav_from_target_ned_m = {(2 * U(rng) - 1) * 80.0, (2 * U(rng) - 1) * 80.0, -h};
      const double blur = max_blur * U(rng);
      fp.blur_px = {blur, 0.0};
      fp.noise_seed = seed * 7777 + static_cast<std::uint64_t>(i);
      r.render(fp, img);
      // Half the frames with the true height as hint, half without (the weaker check).
      det.reset();
      const auto& d = det.detect(img, (i % 2) ? h : -1.0);
      ++n;
      if (d.found) {
        ++false_det;
        if (!dump_dir.empty()) cv::imwrite(dump_dir + "/false_" + std::to_string(i) + ".png", img);
        if (verbose) {
          std::printf("  false: h %.1f at %.1f,%.1f size %.1f score %.3f W %.0f K %.0f\n", h, d.centre_px.x(),
                      d.centre_px.y(), d.size_px, d.score, d.white_dn, d.black_dn);
        }
      }
    }
    std::printf("B target-free frames with distractors: %d detections in %d frames (bar 0)\n", false_det, n);
    pass = pass && false_det == 0;
  }

  // ---------------- Part C ----------------
  if (landing_frames > 0) {
    const double heading = -1.1;
    sim::SceneOptions so;
    so.seed = seed + 5;
    sim::Renderer r(cam, mount, sim::make_default_scene(spec, heading, so), ro);
    sim::ScenarioSpec sc;
    sc.kind = sim::ScenarioKind::landing;
    sc.start_height_m = 60.0;
    sc.end_height_m = 0.3;
    sc.duration_s = landing_frames / 30.0;
    sc.seed = seed;
    const auto traj = sim::make_trajectory(sc, cam);
    DetectorParams p;
    p.fx_px = fx;
    Detector det(spec, p, width, height);
    // Expected choice from eq. 6 on the truth: big while ratio = area/h is below the lower
    // threshold, small above the upper one, either inside the hysteresis band; small
    // whenever the big target is not entirely in the image. Nadir switch heights:
    const double A = fx * fx * spec.big_size_m * spec.big_size_m;  // area·h² of the big target
    const double h_to_small = std::cbrt(A / (p.thresh_val_px2_per_m * (1 + p.switch_hysteresis)));
    const double h_to_big = std::cbrt(A / (p.thresh_val_px2_per_m * (1 - p.switch_hysteresis)));
    int n = 0, found = 0, correct = 0, switches = 0, tracking = 0;
    TargetKind prev = TargetKind::none;
    for (int i = 0; i < landing_frames; ++i) {
      const double ts = i / 30.0;
      sim::FrameParams fp;
      fp.pose = traj->pose(ts);
      fp.noise_seed = seed * 31 + static_cast<std::uint64_t>(i);
      r.render(fp, img);
      const double h = -fp.pose.uav_from_target_ned_m.z();
      const Truth tb = truth_for(cam, mount, fp.pose, heading, spec.big_size_m);
      const Truth ts_ = truth_for(cam, mount, fp.pose, heading, spec.small_size_m);
      const auto& d = det.detect(img, h);
      ++n;
      tracking += d.mode == tvp::SearchMode::tracking;
      if (d.found) ++found;
      bool ok = false;
      if (d.found) {
        // eq. 6 on the true apparent area of the big target (2 % tolerance at the thresholds).
        const bool big_ok = tb.ok && tb.fully_inside;
        const double ratio = tb.ok ? tb.size_px * tb.size_px / h : 1e30;
        const double up = p.thresh_val_px2_per_m * (1 + p.switch_hysteresis);
        const double down = p.thresh_val_px2_per_m * (1 - p.switch_hysteresis);
        const bool want_small = !big_ok || ratio > 1.02 * up;
        const bool want_big = big_ok && ratio < 0.98 * down;
        ok = (d.target == TargetKind::small && !want_big) || (d.target == TargetKind::big && !want_small);
        const Truth& tt = d.target == TargetKind::small ? ts_ : tb;
        ok = ok && tt.ok && (d.centre_px - tt.centre_px).norm() < std::max(3.0, 0.1 * tt.size_px);
        if (prev != TargetKind::none && d.target != prev) ++switches;
        prev = d.target;
      } else if (!ts_.ok || !ts_.fully_inside) {
        ok = true;  // nothing fully in view: no detection is right
      }
      correct += ok;
      if (!ok && verbose) {
        std::printf("  landing miss: frame %d h %.2f found %d kind %d mode %d big_inside %d ratio %.0f\n", i, h, d.found,
                    static_cast<int>(d.target), static_cast<int>(d.mode), tb.fully_inside, d.switch_ratio);
      }
    }
    std::printf("C landing 60 m -> 0.3 m: %d frames, found %d, choice correct %d (bar: all), switches %d, tracking %d frames;"
                " switch heights %.1f m (to small) / %.1f m (to big)\n",
                n, found, correct, switches, tracking, h_to_small, h_to_big);
    pass = pass && correct == n && switches <= 1;
  }

  // ---------------- Part D ----------------
  if (dusk_frames > 0) {
    // The scene of issue 10 item 4: dusk, a dark apron round the target (no bright slab),
    // a pole's shadow several pixels wide running across the whole view and the target.
    constexpr double kGroundAlbedo = 0.11;   // ~6 DN next to a 45-DN white
        const double edges[] = {30, 60, 120, 251};
    Bin bins[3];
    int false_det = 0, n_free = 0;
    std::vector<double> c_err, a_err, s_err;  // px, degrees, % of the side
    for (int i = 0; i < dusk_frames; ++i) {
      double white = 30.0 * std::pow(250.0 / 30.0, U(rng));  // DN of the target's white
      double noise = 1.0 + 4.0 * U(rng);
      int quality = 75 + static_cast<int>(21 * U(rng));
      double size = 20.0 * std::pow(10.0, U(rng));  // big target side, px
      if (dusk_white > 0) white = dusk_white;
      if (dusk_noise > 0) noise = dusk_noise;
      if (dusk_quality > 0) quality = dusk_quality;
      if (dusk_size > 0) size = dusk_size;
      const double h = fx * spec.big_size_m / size;
      const double heading = 2 * kPi * U(rng);
      const sim::Pose pose = random_hover_view(rng, U, h, 5.0, width, height, fx);
      const Truth t = truth_for(cam, mount, pose, heading, spec.big_size_m);
      if (!t.ok || !t.fully_inside) continue;
      sim::RenderOptions rd = ro;
      rd.black_level_dn = 0.0;
      rd.white_dn = white / 0.85;  // the target's white albedo is 0.85
      rd.read_noise_dn = noise;
      // A pole's shadow, 0.1–0.3 m wide on the ground (the pole and its penumbra; 2–7 px
      // on a 68-px target), through a point near the target centre at a random angle.
      const double width_m = 0.1 + 0.2 * U(rng);
      const double sh = kPi * U(rng);
      const Eigen::Vector2d off = (2 * U(rng) - 1) * 0.3 * spec.big_size_m * Eigen::Vector2d(-std::sin(sh), std::cos(sh));
      Bin& bin = bins[white < edges[1] ? 0 : white < edges[2] ? 1 : 2];
      for (const bool present : {true, false}) {
        sim::SceneOptions so;
        so.seed = seed + 101 + static_cast<std::uint64_t>(i);
        so.target_present = present;
        so.distractors = false;
        sim::Scene scene = sim::make_default_scene(spec, heading, so);
        scene.ground.mean_albedo = kGroundAlbedo;
        scene.ground.contrast = 0.03;
        for (auto& shape : scene.shapes) shape.albedo = kGroundAlbedo;  // no bright slab
        scene.shadows.push_back({sim::ShapeKind::rectangle, off, sh, 4000.0, width_m, 0, dusk_darkness, 0.3 * width_m});
        sim::Renderer r(cam, mount, scene, rd);
        sim::FrameParams fp;
        fp.pose = pose;
        fp.noise_seed = seed * 4243 + static_cast<std::uint64_t>(i);
        r.render(fp, img);
        std::vector<unsigned char> jpeg;
        cv::imencode(".jpg", img, jpeg, {cv::IMWRITE_JPEG_QUALITY, quality});
        img = cv::imdecode(jpeg, cv::IMREAD_GRAYSCALE);
        DetectorParams p;
        p.fx_px = fx;
        Detector det(spec, p, width, height);
        const auto& d = det.detect(img, h);
        if (present) {
          ++bin.n;
          const double ce = (d.centre_px - t.centre_px).norm();
          const bool ok = d.found && ce < std::max(3.0, 0.1 * t.size_px);
          if (ok) {
            ++bin.found;
            c_err.push_back(ce);
            a_err.push_back(std::abs(wrap(d.angle_rad - t.angle_rad)) / kDeg);
            // (The nested small target, when the detector reports it, is concentric.)
            const double s_true =
                d.target == tvp::TargetKind::small ? t.size_px * spec.small_size_m / spec.big_size_m : t.size_px;
            s_err.push_back(100.0 * std::abs(d.size_px / s_true - 1.0));
          } else {
            if (!dump_dir.empty()) cv::imwrite(dump_dir + "/dusk_miss_" + std::to_string(i) + ".png", img);
            if (verbose) {
              std::printf("  dusk miss %d: white %.0f DN noise %.1f q %d size %.0f px at %.0f,%.0f found %d c_err %.1f score %.3f\n", i,
                          white, noise, quality, t.size_px, t.centre_px.x(), t.centre_px.y(), d.found, ce, d.score);
            }
          }
        } else {
          ++n_free;
          if (d.found) {
            ++false_det;
            if (!dump_dir.empty()) cv::imwrite(dump_dir + "/dusk_false_" + std::to_string(i) + ".png", img);
          }
        }
      }
    }
    std::printf("D dusk, pole shadow, JPEG 75-95, noise 1-5 DN, 20-200 px:");
    bool avail_ok = true;
    for (int b = 0; b < 3; ++b) {
      std::printf(" white [%3.0f,%3.0f) DN %d/%d", edges[b], edges[b + 1], bins[b].found, bins[b].n);
      avail_ok = avail_ok && (bins[b].n == 0 || bins[b].found >= 0.95 * bins[b].n);
    }
    std::printf("; centre error median %.3f p95 %.3f px, angle error median %.2f p95 %.2f deg, size error median"
                " %.2f p95 %.2f %%; target-free: %d detections in %d frames (bar 0)\n",
                quantile(c_err, 0.5), quantile(c_err, 0.95), quantile(a_err, 0.5), quantile(a_err, 0.95),
                quantile(s_err, 0.5), quantile(s_err, 0.95), false_det, n_free);
    pass = pass && avail_ok && false_det == 0;
  }

  // ---------------- Part E ----------------
  if (border_runs > 0) {
    int need = 0, found_ok = 0, missed_cut = 0;
    for (int run = 0; run < border_runs; ++run) {
      const double h = 6.0 + 9.0 * U(rng);
      const double heading = 2 * kPi * U(rng);
      const double speed_px = 2.0 + 10.0 * U(rng);  // image motion per frame
      const double dir = 2 * kPi * U(rng);
      sim::SceneOptions so;
      so.seed = seed + 301 + static_cast<std::uint64_t>(run);
      sim::Renderer r(cam, mount, sim::make_default_scene(spec, heading, so), ro);
      DetectorParams p;
      p.fx_px = fx;
      Detector det(spec, p, width, height);
      sim::Pose pose;
      // A drifting UAV leans into its motion and the exposure smears the image along it:
      // roll/pitch up to ±border_tilt_deg, motion blur of a share (0–border_exposure) of
      // the per-frame image motion, along it.
      const double exposure_share = border_exposure * U(rng);
      pose.attitude = {(2 * U(rng) - 1) * border_tilt_deg * kDeg, (2 * U(rng) - 1) * border_tilt_deg * kDeg,
                       2 * kPi * U(rng)};
      const double m_per_px = h / fx;
      // Start with the target near the image centre; move the UAV so the target drifts out.
      Eigen::Vector3d ned(0.0, 0.0, -h);
      int misses_this_run = 0;
      for (int i = 0; i < 400; ++i) {
        pose.uav_from_target_ned_m = ned;
        const Truth tb = truth_for(cam, mount, pose, heading, spec.big_size_m);
        const Truth ts = truth_for(cam, mount, pose, heading, spec.small_size_m);
        if (!(ts.ok && ts.fully_inside) && !(tb.ok && tb.fully_inside) && i > 0) break;  // both gone
        sim::FrameParams fp;
        fp.pose = pose;
        fp.noise_seed = seed * 977 + static_cast<std::uint64_t>(run * 1000 + i);
        fp.blur_px = {exposure_share * speed_px * std::cos(dir), exposure_share * speed_px * std::sin(dir)};
        r.render(fp, img);
        const auto& d = det.detect(img, h);
        const bool big_in = tb.ok && tb.fully_inside && tb.size_px >= 12;
        const bool small_in = ts.ok && ts.fully_inside && ts.size_px >= 12;
        if (big_in || small_in) {
          ++need;
          const Truth& want = d.target == TargetKind::small ? ts : tb;
          const bool ok = d.found && want.ok && (d.centre_px - want.centre_px).norm() < std::max(3.0, 0.1 * want.size_px) &&
                          (d.target == TargetKind::small || big_in);
          found_ok += ok;
          if (!ok) {
            ++misses_this_run;
            if (!big_in) ++missed_cut;
            if (verbose) {
              std::printf("  border miss run %d frame %d h %.1f speed %.1f blur %.1f: big in %d small in %d (%.0f px) found %d kind %d mode %d score %.3f\n",
                          run, i, h, speed_px, exposure_share * speed_px, big_in, small_in, ts.size_px, d.found,
                          static_cast<int>(d.target), static_cast<int>(d.mode), d.score);
            }
          }
        }
        // Image motion of speed_px per frame in direction dir (camera x right ≈ east at yaw 0).
        const double yaw = pose.attitude.yaw_rad;
        const Eigen::Vector2d img_dir(std::cos(dir), std::sin(dir));
        const Eigen::Vector2d body(-img_dir.y(), -img_dir.x());
        const Eigen::Vector2d ne(std::cos(yaw) * body.x() - std::sin(yaw) * body.y(),
                                 std::sin(yaw) * body.x() + std::cos(yaw) * body.y());
        ned.x() += ne.x() * speed_px * m_per_px;
        ned.y() += ne.y() * speed_px * m_per_px;
      }
      (void)misses_this_run;
    }
    std::printf("E border hand-off, %d drifts at 6-15 m: %d/%d frames with a target entirely in view found"
                " (%d misses while the big one was cut; bar: all)\n",
                border_runs, found_ok, need, missed_cut);
    pass = pass && found_ok == need;
  }
  // ---------------- Part F ----------------
  if (band_frames > 0) {
    // A mast's shadow over part of a small big target (a hover at 100–320 m): the band
    // is fixed over a hover, so what it does to the angle and centre is a bias that no
    // smoothing averages out. Each scene is detected with and without the band (same
    // pose and noise); three detect() calls per frame (full frame, then tracking).
    std::vector<double> a_band, a_clean, c_band, c_clean;
    int n_band = 0, found_band = 0, found_clean = 0;
    for (int i = 0; i < band_frames; ++i) {
      const double size = band_min_px * std::pow(band_max_px / band_min_px, U(rng));
      const double h = fx * spec.big_size_m / size;
      const double heading = 2 * kPi * U(rng);
      const sim::Pose pose = random_hover_view(rng, U, h, 3.0, width, height, fx);
      const Truth t = truth_for(cam, mount, pose, heading, spec.big_size_m);
      if (!t.ok || !t.fully_inside) continue;
      // Band: 0.1–band_max_width of the side wide, its centre line up to 0.4 side from
      // the target's centre, 30–60 % dark, any direction.
      const double width_m = (0.1 + (band_max_width - 0.1) * U(rng)) * spec.big_size_m;
      const double sh = kPi * U(rng);
      const Eigen::Vector2d off = (2 * U(rng) - 1) * 0.4 * spec.big_size_m * Eigen::Vector2d(-std::sin(sh), std::cos(sh));
      const double darkness = 0.3 + 0.3 * U(rng);
      const double blur = U(rng), bdir = 2 * kPi * U(rng);
      ++n_band;
      for (const bool band : {true, false}) {
        sim::SceneOptions so;
        so.seed = seed + 701 + static_cast<std::uint64_t>(i);
        sim::Scene scene = sim::make_default_scene(spec, heading, so);
        if (band) {
          scene.shadows.push_back({sim::ShapeKind::rectangle, off, sh, 5.0 * spec.big_size_m, width_m, 0, darkness,
                                   0.02 * spec.big_size_m});
        }
        sim::Renderer r(cam, mount, scene, ro);
        sim::FrameParams fp;
        fp.pose = pose;
        fp.blur_px = {blur * std::cos(bdir), blur * std::sin(bdir)};
        fp.noise_seed = seed * 5147 + static_cast<std::uint64_t>(i);
        r.render(fp, img);
        DetectorParams p;
        p.fx_px = fx;
        Detector det(spec, p, width, height);
        bool ok = false;
        double ae = 0, ce = 0, score = 0, se = 0;
        for (int k = 0; k < 3; ++k) {
          const auto& d = det.detect(img, h);
          ce = (d.centre_px - t.centre_px).norm();
          ok = d.found && d.target == TargetKind::big && ce < std::max(3.0, 0.1 * t.size_px);
          ae = wrap(d.angle_rad - t.angle_rad) / kDeg;
          score = d.score;
          se = d.size_px / t.size_px - 1.0;
        }
        if (!ok) {
          if (verbose) {
            std::printf("  band miss %d (band %d): size %.1f px width %.2f side off %.2f dark %.2f\n", i, band, t.size_px,
                        width_m / spec.big_size_m, off.norm() / spec.big_size_m, darkness);
          }
          continue;
        }
        (band ? found_band : found_clean) += 1;
        (band ? a_band : a_clean).push_back(std::abs(ae));
        (band ? c_band : c_clean).push_back(ce);
        if (verbose) {
          std::printf("  %s %d: size %.1f px width %.2f side off %.2f dark %.2f: angle err %+.2f deg centre err %.2f px size err %+.1f %% score %.3f\n",
                      band ? "band" : "clean", i, t.size_px, width_m / spec.big_size_m, off.norm() / spec.big_size_m, darkness, ae, ce, 100 * se, score);
        }
      }
    }
    const auto rms = [](const std::vector<double>& v) {
      double a = 0;
      for (double x : v) a += x * x;
      return v.empty() ? std::nan("") : std::sqrt(a / static_cast<double>(v.size()));
    };
    std::printf("F shadow band over %.0f-%.0f px targets (width <= %.2f side): found %d/%d (without the band %d/%d); "
                "angle error RMS %.2f p95 %.2f max %.2f deg (without %.2f / %.2f / %.2f); centre error RMS %.2f p95 %.2f px "
                "(without %.2f / %.2f)\n",
                band_min_px, band_max_px, band_max_width, found_band, n_band, found_clean, n_band, rms(a_band),
                quantile(a_band, 0.95), quantile(a_band, 1.0), rms(a_clean), quantile(a_clean, 0.95),
                quantile(a_clean, 1.0), rms(c_band), quantile(c_band, 0.95), rms(c_clean), quantile(c_clean, 0.95));
  }
  std::printf("%s\n", pass ? "ALL BARS MET" : "SOME BARS MISSED");
  return (check && !pass) ? 1 : 0;
}
