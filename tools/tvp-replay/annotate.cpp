#include "annotate.hpp"

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <numbers>
#include <stdexcept>

#include <opencv2/imgproc.hpp>

namespace tvp::replay {

Annotator::Annotator(std::string path, std::string name, const config::Config& /*cfg*/,
                     const geometry::CameraModel& /*camera*/)
    : path_(std::move(path)), name_(std::move(name)) {
  const std::string ext = std::filesystem::path(path_).extension().string();
  if (ext == ".mkv") {
    fourcc_ = cv::VideoWriter::fourcc('F', 'F', 'V', '1');
  } else if (ext == ".avi") {
    fourcc_ = cv::VideoWriter::fourcc('M', 'J', 'P', 'G');
  } else if (ext == ".mp4") {
    fourcc_ = cv::VideoWriter::fourcc('m', 'p', '4', 'v');
  } else {
    throw std::runtime_error(name_ + ": --video-out must end in .mkv, .avi or .mp4");
  }
}

void Annotator::write(const cv::Mat& grey, const pipeline::FrameResult& r) {
  const Fix& f = r.fix;
  if (!writer_.isOpened()) {
    // The frame rate is only metadata; take it from the first two frames when possible.
    writer_.open(path_, cv::CAP_FFMPEG, fourcc_, fps_, grey.size(), true);
    if (!writer_.isOpened()) throw std::runtime_error(name_ + ": cannot open the annotated video for writing");
    t0_ns_ = f.t_ns;
  }
  cv::cvtColor(grey, bgr_, cv::COLOR_GRAY2BGR);
  const detector::Detection& d = *r.detection;
  const double scale = std::max(0.5, grey.rows / 720.0);
  const int thick = std::max(1, static_cast<int>(std::lround(scale * 1.5)));

  cv::rectangle(bgr_, d.search_region, cv::Scalar(0, 220, 255), thick);
  if (d.found) {
    const cv::Point2d c(d.centre_px.x(), d.centre_px.y());
    const cv::Point2d up(std::sin(d.angle_rad), -std::cos(d.angle_rad));
    const cv::Point2d right(std::cos(d.angle_rad), std::sin(d.angle_rad));
    const double h = d.size_px / 2.0;
    const cv::Point2d corners_d[4] = {c + h * (up - right), c + h * (up + right), c + h * (-up + right),
                                      c + h * (-up - right)};
    cv::Point corners[4];
    for (int i = 0; i < 4; ++i) corners[i] = cv::Point(static_cast<int>(std::lround(corners_d[i].x)),
                                                       static_cast<int>(std::lround(corners_d[i].y)));
    const cv::Scalar green(40, 220, 40);
    cv::polylines(bgr_, std::vector<cv::Point>(corners, corners + 4), true, green, thick, cv::LINE_AA);
    const cv::Point ci(static_cast<int>(std::lround(c.x)), static_cast<int>(std::lround(c.y)));
    const cv::Point tip(static_cast<int>(std::lround(c.x + up.x * h * 1.3)), static_cast<int>(std::lround(c.y + up.y * h * 1.3)));
    cv::arrowedLine(bgr_, ci, tip, green, thick, cv::LINE_AA, 0, 0.2);
    const int arm = std::max(6, static_cast<int>(h / 4));
    cv::line(bgr_, ci - cv::Point(arm, 0), ci + cv::Point(arm, 0), cv::Scalar(0, 0, 255), thick);
    cv::line(bgr_, ci - cv::Point(0, arm), ci + cv::Point(0, arm), cv::Scalar(0, 0, 255), thick);
  }

  char l1[200], l2[200];
  std::snprintf(l1, sizeof l1, "t %.3f s  mode %s  target %s  score %.3f  angle %.1f deg  size %.1f px",
                static_cast<double>(f.t_ns - t0_ns_) * 1e-9, std::string(to_string(d.mode)).c_str(),
                d.found ? std::string(to_string(d.target)).c_str() : "none", d.score,
                d.angle_rad * 180.0 / std::numbers::pi, d.size_px);
  if (f.valid) {
    std::snprintf(l2, sizeof l2, "FIX  N %.3f  E %.3f  D %.3f m  yaw %.2f deg  sigma_h %.3f m  height %s",
                  f.uav_ned_m.x(), f.uav_ned_m.y(), f.uav_ned_m.z(), f.yaw_rad * 180.0 / std::numbers::pi, f.sigma_h_m,
                  std::string(to_string(f.height_source)).c_str());
  } else {
    std::snprintf(l2, sizeof l2, "NO FIX  (%s)", std::string(to_string(f.status)).c_str());
  }
  const double fs = 0.6 * scale;
  const int y1 = static_cast<int>(30 * scale), y2 = static_cast<int>(60 * scale);
  for (const auto& [text, y, colour] : {std::tuple{l1, y1, cv::Scalar(255, 255, 255)},
                                        std::tuple{l2, y2, f.valid ? cv::Scalar(80, 255, 80) : cv::Scalar(80, 80, 255)}}) {
    cv::putText(bgr_, text, {10, y}, cv::FONT_HERSHEY_SIMPLEX, fs, cv::Scalar(0, 0, 0), thick + 2, cv::LINE_AA);
    cv::putText(bgr_, text, {10, y}, cv::FONT_HERSHEY_SIMPLEX, fs, colour, thick, cv::LINE_AA);
  }
  writer_.write(bgr_);
  ++frames_;
}

void Annotator::close() {
  if (!writer_.isOpened()) return;
  writer_.release();
  // Read the file back: a truncated file (full disk, I/O error) has fewer frames or none.
  cv::VideoCapture check(path_, cv::CAP_FFMPEG);
  int frames = 0;
  while (check.isOpened() && check.grab()) ++frames;
  if (frames != frames_)
    throw std::runtime_error(name_ + ": the annotated video holds " + std::to_string(frames) + " of the " +
                             std::to_string(frames_) + " frames written (disk full or an I/O error?)");
}

}  // namespace tvp::replay
