#pragma once
// The recorder's one use of recording::RecordingWriter (and FixesCsvWriter): one part of a
// session, a recording directory in the conventions' layout with the daemon's columns. Kept
// behind this small class so that the writer's modes (issue 13: FFV1/H.264/H.265, the
// lossless search-region mode that needs each frame's detector search region) plug in here:
// frame() already receives the search region.

#include <cstdint>
#include <memory>
#include <string>

#include <opencv2/core.hpp>

#include "tvp/core/fix.hpp"
#include "tvp/recording/files.hpp"
#include "tvp/recording/params.hpp"
#include "tvp/recording/recording.hpp"
#include "tvp/runloop/run_loop.hpp"

namespace tvp::daemon {

class PartWriter {
 public:
  struct Geometry {
    int width_px = 0;
    int height_px = 0;
    double fps = 30.0;  ///< container metadata (and lossy rate control)
    recording::RecordingParams format;  ///< the recording mode and its encoder settings
  };
  /// Creates dir (must not hold a recording) with config.toml = config_toml. Throws
  /// recording::CsvError (or std::exception) naming the file.
  PartWriter(const std::string& dir, const Geometry& geometry, const std::string& config_toml);
  ~PartWriter();

  /// search_region: the detector's region this frame (the search-region mode stores it;
  /// the full-frame modes ignore it).
  void frame(const cv::Mat& grey, const recording::FrameRow& row, const cv::Rect& search_region);
  void telemetry(const runloop::FedSample& sample);
  void fix(const Fix& fix);
  /// The frames file's size so far (video.mkv, regions.tvpr; 0 for a directory of PNGs), bytes.
  [[nodiscard]] std::uint64_t video_bytes() const;
  [[nodiscard]] int frames() const noexcept { return writer_->frames_written(); }
  [[nodiscard]] const std::string& dir() const noexcept { return dir_; }
  /// Finishes every file (the part then replays). Throws on a write error.
  void close();

 private:
  std::string dir_;
  std::unique_ptr<recording::RecordingWriter> writer_;
  std::unique_ptr<recording::FixesCsvWriter> fixes_;
  bool closed_ = false;
};

}  // namespace tvp::daemon
