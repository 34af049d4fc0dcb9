#pragma once
// Annotated video of a replay: the detected target's outline, centre and angle, the
// search region, the search mode and the fix of every frame.

#include <string>

#include <opencv2/core.hpp>
#include <opencv2/videoio.hpp>

#include "tvp/config/config.hpp"
#include "tvp/geometry/camera.hpp"
#include "tvp/pipeline/pipeline.hpp"

namespace tvp::replay {

class Annotator {
 public:
  /// The container follows the extension: .mkv (FFV1, lossless), .avi (MJPG), .mp4 (mp4v).
  /// path: the file written (a temporary beside the final one); name: the final name, for
  /// messages. Throws std::runtime_error naming it for any other extension.
  Annotator(std::string path, std::string name, const config::Config& cfg, const geometry::CameraModel& camera);
  void write(const cv::Mat& grey, const pipeline::FrameResult& r);
  /// Finishes the file and checks that it holds every frame written (OpenCV's writer does
  /// not report write errors such as a full disk): throws std::runtime_error naming it.
  void close();

 private:
  std::string path_;
  std::string name_;
  int frames_ = 0;
  int fourcc_ = 0;
  double fps_ = 30.0;
  cv::VideoWriter writer_;
  cv::Mat bgr_;
  std::int64_t t0_ns_ = -1;
};

}  // namespace tvp::replay
