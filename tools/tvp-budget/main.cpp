// tvp-budget: the paper's error budget (§4, tables 1–5) for a given camera, computed by
// propagating each error source alone through the exact locate() (tvp/geometry/uncertainty.hpp).
//
// Operating point: UAV level, target at the image centre (a tethered UAV hovers nearly
// above its platform). The height error only moves the fix when the target is seen off
// nadir, so its row is evaluated with the target at --offset-deg from the vertical.
// Every value is the horizontal error (m) caused by an input error of the given size.

#include <cmath>
#include <cstdio>
#include <iostream>
#include <sstream>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include "tvp/geometry/uncertainty.hpp"

namespace {

using namespace tvp::geometry;
constexpr double kDeg = M_PI / 180.0;

struct Inputs {
  double mount_deg = 0.2;            // table 1: camera mounting error
  double optical_centre_px = 3.0;    // table 2: principal point offset
  double distortion_px = 1.0;        // table 3: residual distortion
  double attitude_deg = 0.2;         // table 4/5: roll and pitch error
  double height_error_m = 10.0;      // table 4/5: barometer error high up
  double height_error_low_frac = 0.03;  // vision-height error per metre of height below vision_below_m
  double vision_below_m = 40.0;      // below this the height comes from the target's size (paper §1.1)
  double algorithm_px = 5.0;         // table 4/5: detector centre error
  double offset_deg = 5.0;           // line of sight to the target for the height row
};

double height_error_at(const Inputs& in, double h) {
  return h < in.vision_below_m ? in.height_error_low_frac * h : in.height_error_m;
}

// Horizontal error along its worst direction: the square root of the largest eigenvalue
// of the 2×2 north/east covariance. For a source acting on one axis (height, one mount
// angle) this is the displacement it causes; for one acting on both axes alike
// (roll and pitch, pixel u and v) it is the displacement per axis, as the paper tabulates.
double horizontal(const CameraModel& cam, const LocateInput& at, const ErrorSources& s) {
  const auto sigma = propagate(cam, {}, at, s);
  if (!sigma) throw std::runtime_error("the operating point does not see the ground");
  const Eigen::Matrix2d C = sigma->covariance_ned_m2.topLeftCorner<2, 2>();
  const double mean = C.trace() / 2.0, diff = (C(0, 0) - C(1, 1)) / 2.0;
  return std::sqrt(mean + std::sqrt(diff * diff + C(0, 1) * C(0, 1)));
}

struct Row {
  double height_m, mount_m, centre_m, distortion_m, attitude_m, height_err_in_m, height_m_err, algorithm_m, rss_m;
};

Row evaluate(const CameraModel& cam, const Inputs& in, double h) {
  const auto& k = cam.intrinsics();
  const LocateInput centre{{k.cx_px, k.cy_px}, {}, h};
  // Pixel offset along image v that puts the line of sight offset_deg off nadir.
  const LocateInput offset{{k.cx_px, k.cy_px - k.fy_px * std::tan(in.offset_deg * kDeg)}, {}, h};
  Row r{};
  r.height_m = h;
  r.mount_m = horizontal(cam, centre, {.mount_rad = in.mount_deg * kDeg});
  r.centre_m = horizontal(cam, centre, {.pixel_px = in.optical_centre_px});
  r.distortion_m = horizontal(cam, centre, {.pixel_px = in.distortion_px});
  r.attitude_m = horizontal(cam, centre, {.attitude_rad = in.attitude_deg * kDeg});
  r.height_err_in_m = height_error_at(in, h);
  r.height_m_err = horizontal(cam, offset, {.height_m = r.height_err_in_m});
  r.algorithm_m = horizontal(cam, centre, {.pixel_px = in.algorithm_px});
  r.rss_m = std::sqrt(r.mount_m * r.mount_m + r.centre_m * r.centre_m + r.distortion_m * r.distortion_m +
                      r.attitude_m * r.attitude_m + r.height_m_err * r.height_m_err +
                      r.algorithm_m * r.algorithm_m);
  return r;
}

std::vector<double> parse_heights(const std::string& text) {
  std::vector<double> out;
  std::stringstream ss(text);
  std::string item;
  while (std::getline(ss, item, ',')) {
    std::size_t used = 0;
    double v = 0;
    try {
      v = std::stod(item, &used);
    } catch (const std::exception&) {
      used = 0;
    }
    if (used != item.size() || !(v > 0.0)) throw CLI::ValidationError("--heights", "not a positive number: '" + item + "'");
    out.push_back(v);
  }
  if (out.empty()) throw CLI::ValidationError("--heights", "no heights given");
  return out;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"tvp-budget: horizontal error budget of the vision fix for a camera (paper §4, tables 1-5)"};
  std::string calibration, heights_text = "320,220,1";
  int width_px = 1920, height_px = 1080;
  double fov_x_deg = 70.0, fov_y_deg = 0.0;
  bool json = false;
  Inputs in;
  app.add_option("--calibration", calibration, "OpenCV calibration file (overrides --width/--height/--fov-*)")
      ->check(CLI::ExistingFile);
  app.add_option("--width", width_px, "image width, px")->check(CLI::PositiveNumber);
  app.add_option("--height", height_px, "image height, px")->check(CLI::PositiveNumber);
  app.add_option("--fov-x-deg", fov_x_deg, "horizontal field of view, deg")->check(CLI::Range(1.0, 179.0));
  app.add_option("--fov-y-deg", fov_y_deg, "vertical field of view, deg (0 = square pixels)")->check(CLI::Range(0.0, 179.0));
  app.add_option("--heights", heights_text, "comma-separated heights above the target, m");
  app.add_option("--mount-deg", in.mount_deg, "camera mounting error, deg (table 1)")->capture_default_str();
  app.add_option("--optical-centre-px", in.optical_centre_px, "principal point error, px (table 2)")->capture_default_str();
  app.add_option("--distortion-px", in.distortion_px, "residual distortion, px (table 3)")->capture_default_str();
  app.add_option("--attitude-deg", in.attitude_deg, "roll/pitch error, deg (tables 4-5)")->capture_default_str();
  app.add_option("--height-error-m", in.height_error_m, "barometric height error, m (tables 4-5)")->capture_default_str();
  app.add_option("--height-error-low-frac", in.height_error_low_frac,
                 "vision height error as a fraction of height below --vision-below-m (0.03 = 0.03 m at 1 m)")
      ->capture_default_str();
  app.add_option("--vision-below-m", in.vision_below_m, "height below which vision height replaces the barometer, m")
      ->capture_default_str();
  app.add_option("--algorithm-px", in.algorithm_px, "detector centre error, px (tables 4-5)")->capture_default_str();
  app.add_option("--offset-deg", in.offset_deg, "off-nadir angle of the target for the height row, deg")
      ->capture_default_str();
  app.add_flag("--json", json, "print JSON instead of tables");
  CLI11_PARSE(app, argc, argv);

  try {
    const std::vector<double> heights = parse_heights(heights_text);
    const CameraModel cam = calibration.empty()
                                ? CameraModel::from_fov(width_px, height_px, fov_x_deg * kDeg, fov_y_deg * kDeg)
                                : CameraModel::from_opencv_file(calibration);
    std::vector<Row> rows;
    for (double h : heights) rows.push_back(evaluate(cam, in, h));

    if (json) {
      nlohmann::json j;
      const auto& k = cam.intrinsics();
      j["camera"] = {{"width_px", k.width_px}, {"height_px", k.height_px}, {"fx_px", k.fx_px}, {"fy_px", k.fy_px}};
      for (const Row& r : rows)
        j["rows"].push_back({{"height_m", r.height_m},         {"mount_m", r.mount_m},
                             {"optical_centre_m", r.centre_m}, {"distortion_m", r.distortion_m},
                             {"attitude_m", r.attitude_m},     {"height_error_m", r.height_err_in_m},
                             {"height_term_m", r.height_m_err},
                             {"algorithm_m", r.algorithm_m},   {"rss_m", r.rss_m}});
      std::cout << j.dump(2) << "\n";
      return 0;
    }
    const auto& k = cam.intrinsics();
    std::printf("Camera %dx%d px, fx %.1f px, fy %.1f px; UAV level, target at the image centre\n", k.width_px,
                k.height_px, k.fx_px, k.fy_px);
    std::printf("(height row: target %.1f deg off nadir). Values: horizontal error, m.\n\n", in.offset_deg);
    std::printf("Table 1  mounting error\n  height_m  mount_deg  horizontal_m\n");
    for (const Row& r : rows) std::printf("  %8.1f  %9.2f  %12.4f\n", r.height_m, in.mount_deg, r.mount_m);
    std::printf("\nTable 2  optical centre offset\n  height_m  centre_px  horizontal_m\n");
    for (const Row& r : rows) std::printf("  %8.1f  %9.1f  %12.4f\n", r.height_m, in.optical_centre_px, r.centre_m);
    std::printf("\nTable 3  image distortion\n  height_m  distortion_px  horizontal_m\n");
    for (const Row& r : rows) std::printf("  %8.1f  %13.1f  %12.4f\n", r.height_m, in.distortion_px, r.distortion_m);
    std::printf("\nTable 4  random error sources\n  height_m  attitude_deg  height_error_m  algorithm_px\n");
    for (const Row& r : rows)
      std::printf("  %8.1f  %12.2f  %14.2f  %12.1f\n", r.height_m, in.attitude_deg, r.height_err_in_m, in.algorithm_px);
    std::printf("\nTable 5  horizontal error from the random sources, m\n  height_m  attitude_m  height_err_m  algorithm_m\n");
    for (const Row& r : rows)
      std::printf("  %8.1f  %10.3f  %12.3f  %11.3f\n", r.height_m, r.attitude_m, r.height_m_err, r.algorithm_m);
    std::printf("\nRoot-sum-square of tables 1-5, m\n  height_m  rss_m\n");
    for (const Row& r : rows) std::printf("  %8.1f  %6.3f\n", r.height_m, r.rss_m);
    return 0;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "tvp-budget: %s\n", e.what());
    return 1;
  }
}
