// tvp-target: everything about the cooperative target from one definition (tvp::target):
// print files at physical size (SVG), rasters (PNG) at a chosen resolution, the
// detector's template bank as an image, and the definition in the config format.
//
//   tvp-target --out DIR [--big-size-m 3.0] [--small-size-m 0.16] [--png-px 1024]
//              [--small-png-px 512] [--print-dpi 0] [--width-px 1920 --height-px 1080 --fov-x-deg 70]

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <sstream>
#include <stdexcept>
#include <string>

#include <CLI/CLI.hpp>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>

#include "tvp/detector/detector.hpp"
#include "tvp/recording/output_files.hpp"
#include "tvp/target/target.hpp"

namespace {
namespace fs = std::filesystem;
using tvp::TargetKind;

// The arrow outline in unit coordinates (side 1, y up), counter-clockwise from the apex.
std::string arrow_points(double cx_mm, double cy_mm, double side_mm) {
  const double a = tvp::target::kArrowHalf, w = tvp::target::kShaftHalfWidth;
  const double pts[7][2] = {{0, a}, {-a, 0}, {-w, 0}, {-w, -a}, {w, -a}, {w, 0}, {a, 0}};
  std::ostringstream os;
  os.precision(10);
  for (const auto& p : pts) os << cx_mm + p[0] * side_mm << ',' << cy_mm - p[1] * side_mm << ' ';
  return os.str();
}

// One target (optionally with the nested small one) as an SVG whose width and height are
// the physical size in millimetres, so that any print workflow scales it 1:1.
void write_svg(const fs::path& path, const tvp::target::TargetSpec& spec, TargetKind which) {
  const double side_mm = 1000.0 * tvp::target::side_m(spec, which);
  const double c = 0.5 * side_mm;
  std::ostringstream f;
  f.precision(10);
  f << "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n"
    << "<!-- tvp cooperative target (" << (which == TargetKind::big ? "big, small nested" : "small")
    << "), side " << side_mm << " mm. Print at 100 % (no fit-to-page); black matte ink on white. -->\n"
    << "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"" << side_mm << "mm\" height=\"" << side_mm
    << "mm\" viewBox=\"0 0 " << side_mm << ' ' << side_mm << "\">\n"
    << "  <rect x=\"0\" y=\"0\" width=\"" << side_mm << "\" height=\"" << side_mm << "\" fill=\"#ffffff\"/>\n"
    << "  <polygon fill=\"#000000\" points=\"" << arrow_points(c, c, side_mm) << "\"/>\n";
  if (which == TargetKind::big) {
    const double s_mm = 1000.0 * spec.small_size_m;
    f << "  <rect x=\"" << c - 0.5 * s_mm << "\" y=\"" << c - 0.5 * s_mm << "\" width=\"" << s_mm << "\" height=\""
      << s_mm << "\" fill=\"#ffffff\"/>\n"
      << "  <polygon fill=\"#000000\" points=\"" << arrow_points(c, c, s_mm) << "\"/>\n";
  }
  f << "</svg>\n";
  tvp::recording::write_file_atomically(path.string(), f.str(), "tvp-target");
}

// A TOML float (always with a decimal point: "3" would be a TOML integer).
std::string toml_float(double v) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.9g", v);
  std::string s(buf);
  if (s.find_first_of(".eE") == std::string::npos) s += ".0";
  return s;
}

// Encoded in memory and written through AtomicFile (cv::imwrite reports success for a
// file the disk cut short).
void write_png(const fs::path& path, const cv::Mat& img) {
  std::vector<std::uint8_t> png;
  if (!cv::imencode(".png", img, png)) throw std::runtime_error("cannot encode " + path.string());
  tvp::recording::write_file_atomically(path.string(),
                                        std::string_view(reinterpret_cast<const char*>(png.data()), png.size()),
                                        "tvp-target");
}

// Print rasters over this side are refused (a 3 m target at 1200 dpi would be 141 732 px).
constexpr int kMaxPrintPx = 16384;

int print_px(const tvp::target::TargetSpec& spec, TargetKind k, double dpi) {
  return static_cast<int>(std::lround(tvp::target::side_m(spec, k) / 0.0254 * dpi));
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"Generate the tvp target: print files, rasters, template bank and definition"};
  std::string out_dir;
  tvp::target::TargetSpec spec;
  int png_px = 1024, small_png_px = 512, width_px = 1920, height_px = 1080;
  double print_dpi = 0.0, fov_x_deg = 70.0;
  app.add_option("--out", out_dir, "Output directory (created if missing)")->required();
  app.add_option("--big-size-m", spec.big_size_m, "Printed side of the big target, metres")->capture_default_str();
  app.add_option("--small-size-m", spec.small_size_m, "Printed side of the small target, metres")->capture_default_str();
  app.add_option("--png-px", png_px, "Side of big.png, pixels")->capture_default_str()->check(CLI::Range(16, 16384));
  app.add_option("--small-png-px", small_png_px, "Side of small.png, pixels")->capture_default_str()->check(CLI::Range(16, 16384));
  app.add_option("--print-dpi", print_dpi,
                 "Also write print_big.png / print_small.png at this resolution (dots per inch, 0 = no)")
      ->capture_default_str()->check(CLI::Range(0.0, 1200.0));
  app.add_option("--width-px", width_px, "Camera width for the usable-height table")->capture_default_str();
  app.add_option("--height-px", height_px, "Camera height for the usable-height table")->capture_default_str();
  app.add_option("--fov-x-deg", fov_x_deg, "Camera horizontal field of view, degrees")->capture_default_str();
  CLI11_PARSE(app, argc, argv);

  try {
    // Everything is checked before the first file is written, and the files are written
    // into a staging directory moved into --out only when all of them are complete.
    tvp::target::validate(spec);
    if (!(std::isfinite(fov_x_deg) && fov_x_deg > 0.0 && fov_x_deg < 180.0))
      throw std::runtime_error("--fov-x-deg " + std::to_string(fov_x_deg) + ": expected a number in (0, 180)");
    if (width_px < 1 || height_px < 1) throw std::runtime_error("--width-px and --height-px must be >= 1");
    if (print_dpi > 0) {
      for (const TargetKind k : {TargetKind::big, TargetKind::small}) {
        const int n = print_px(spec, k, print_dpi);
        if (n > kMaxPrintPx) {
          throw std::runtime_error("--print-dpi " + std::to_string(print_dpi) + " gives " + std::to_string(n) +
                                   " px per side for the " + (k == TargetKind::big ? "big" : "small") +
                                   " target (limit " + std::to_string(kMaxPrintPx) +
                                   "): lower it, or print the SVG (vector, physical size)");
        }
      }
    }
    tvp::recording::StagedDirectory staging(out_dir, "tvp-target");
    const fs::path out(staging.staging_dir());
    write_png(out / "big.png", tvp::target::render_pattern(spec, TargetKind::big, png_px, 4));
    write_png(out / "small.png", tvp::target::render_pattern(spec, TargetKind::small, small_png_px, 4));
    write_svg(out / "target_big.svg", spec, TargetKind::big);
    write_svg(out / "target_small.svg", spec, TargetKind::small);
    if (print_dpi > 0) {
      for (const TargetKind k : {TargetKind::big, TargetKind::small}) {
        const int n = print_px(spec, k, print_dpi);
        write_png(out / (k == TargetKind::big ? "print_big.png" : "print_small.png"),
                  tvp::target::render_pattern(spec, k, n, 2));
      }
    }
    // The template bank the detector correlates against, every 10°, as one image.
    {
      tvp::detector::DetectorParams p;
      tvp::detector::Detector det(spec, p, 64, 64);
      const int n = p.template_px, per_row = 12, step = std::max(1, det.template_count() / 36);
      cv::Mat sheet(3 * (n + 2), per_row * (n + 2), CV_8UC1, cv::Scalar(128));
      for (int i = 0; i < 36; ++i) {
        det.template_image(i * step).copyTo(sheet(cv::Rect((i % per_row) * (n + 2) + 1, (i / per_row) * (n + 2) + 1, n, n)));
      }
      write_png(out / "templates.png", sheet);
    }
    {
      std::ostringstream f;
      f.precision(10);
      f << "# Target definition written by tvp-target (config/tvpd.toml schema, [target] table).\n"
        << "[target]\n"
        << "# Printed side length of the big target's square extent, metres.\n"
        << "big_size_m = " << toml_float(spec.big_size_m) << "\n"
        << "# Printed side length of the small target nested at the big target's centre, metres.\n"
        << "small_size_m = " << toml_float(spec.small_size_m) << "\n";
      tvp::recording::write_file_atomically((out / "target.toml").string(), f.str(), "tvp-target");
    }
    staging.commit({});
    // Usable heights with the given camera (pinhole, nadir view): the apparent side is
    // fx·side/h; a target is detectable from 10 px and must fit in the image (side <= the
    // image height axis-aligned, its diagonal for any rotation).
    const double fx = 0.5 * width_px / std::tan(0.5 * fov_x_deg * M_PI / 180.0);
    std::printf("camera %dx%d, HFOV %.1f deg: fx = %.1f px\n", width_px, height_px, fov_x_deg, fx);
    for (const TargetKind k : {TargetKind::big, TargetKind::small}) {
      const double side = tvp::target::side_m(spec, k);
      std::printf("%-5s %.3f m: >= 10 px up to %.1f m (%.1f px at 320 m); fits the image down to %.2f m "
                  "(%.2f m at any rotation)\n",
                  k == TargetKind::big ? "big" : "small", side, fx * side / 10.0, fx * side / 320.0,
                  fx * side / height_px, fx * side * std::sqrt(2.0) / height_px);
    }
    std::printf("wrote big.png small.png target_big.svg target_small.svg templates.png target.toml to %s\n",
                out_dir.c_str());
  } catch (const std::exception& e) {
    std::fprintf(stderr, "tvp-target: %s\n", e.what());
    return 1;
  }
  return 0;
}
