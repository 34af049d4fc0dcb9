#pragma once
// A recording directory (docs/conventions.md):
//   video.mkv (FFV1, H.264 or H.265) | regions.tvpr (search regions, regions.hpp)
//   | frames/000000.png … | video.<any libav-readable>
//   frames.csv, telemetry.csv, config.toml, [truth.csv], [fixes.csv]
// Written by the daemon and by tvp-sim, read by tvp-replay.

#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include <opencv2/core.hpp>

#include "tvp/recording/files.hpp"
#include "tvp/recording/frames.hpp"

namespace tvp::recording {

/// File names inside a recording directory.
struct RecordingLayout {
  static constexpr const char* video_mkv = "video.mkv";
  static constexpr const char* regions_file = "regions.tvpr";
  static constexpr const char* frames_dir = "frames";
  static constexpr const char* frames_csv = "frames.csv";
  static constexpr const char* telemetry_csv = "telemetry.csv";
  static constexpr const char* config_toml = "config.toml";
  static constexpr const char* truth_csv = "truth.csv";
  static constexpr const char* fixes_csv = "fixes.csv";
};

/// Reads a recording: the CSV files are read and validated on construction, frames are
/// decoded one at a time by next().
class RecordingReader {
 public:
  /// Throws CsvError naming the file when the directory, frames.csv, telemetry.csv or the
  /// frames are missing or invalid, or when an image sequence has a different number of
  /// images than frames.csv has rows.
  explicit RecordingReader(const std::string& dir, const FrameReadOptions& read_options = {});

  const std::string& dir() const noexcept { return dir_; }
  const std::vector<FrameRow>& frames() const noexcept { return frames_; }
  const TelemetryLog& telemetry() const noexcept { return telemetry_; }
  /// Path of config.toml, or "" when the recording has none.
  const std::string& config_path() const noexcept { return config_path_; }
  /// The video file, the region file or the frames/ directory.
  const std::string& video_path() const noexcept { return video_path_; }
  /// What decodes the frames (FrameSource::decoder_description).
  std::string decoder_description() const { return source_->decoder_description(); }
  /// truth.csv / fixes.csv if present (validated when read).
  std::optional<std::vector<TruthRow>> read_truth() const;
  std::optional<std::vector<Fix>> read_fixes() const;

  /// Decodes the next frame and gives its frames.csv row; false once every row has been
  /// delivered and the video is exhausted. Throws CsvError when the video ends before
  /// frames.csv does (a truncated file) or holds more frames than frames.csv has rows.
  bool next(cv::Mat& grey, FrameRow& row);
  /// Frames delivered so far.
  int position() const noexcept { return static_cast<int>(next_row_); }

 private:
  std::string dir_;
  std::string frames_csv_path_;
  std::string config_path_;
  std::string video_path_;
  std::vector<FrameRow> frames_;
  TelemetryLog telemetry_;
  std::unique_ptr<FrameSource> source_;
  cv::Mat extra_;
  std::size_t next_row_ = 0;
  bool finished_ = false;
};

struct RecordingWriterOptions {
  RecordingMode format = RecordingMode::ffv1_mkv;  ///< the recording mode
  int width_px = 0;
  int height_px = 0;
  double fps = 30.0;  ///< container metadata (and lossy rate control); the true times are in frames.csv
  /// Bitrate, keyframe interval, encoder selection, region margin (RecordingParams::encoder_options()).
  EncoderOptions encoder{};
  /// frames.csv gets the utc_ns column (each frame's UTC as the recorder knew it).
  bool utc_column = false;
  /// A daemon recording: frames.csv gets sequence, proc_ns and unrecorded_before, and
  /// telemetry.csv rx_ns (files.hpp), so that a replay reproduces what the daemon did.
  bool daemon_columns = false;
};

/// Writes a recording directory: frames + frames.csv as they come, telemetry.csv through
/// telemetry(), config.toml as text. Creates the directory; refuses to write into one that
/// already holds frames.csv (so a recording is never silently mixed with another).
class RecordingWriter {
 public:
  RecordingWriter(const std::string& dir, const RecordingWriterOptions& options);
  /// Throws CsvError when t_ns does not increase or the frame has the wrong size/type.
  /// utc_ns goes into the utc_ns column (empty cell when nullopt; ignored without the column).
  /// In region mode a frame without its search region stores no pixels (unless a full
  /// frame is due): use the overload below.
  void write_frame(const cv::Mat& grey, std::int64_t t_ns, std::optional<std::int64_t> utc_ns = std::nullopt);
  /// The same with every frames.csv column of the row (index is the writer's own count;
  /// the daemon columns are written only with RecordingWriterOptions::daemon_columns).
  void write_frame(const cv::Mat& grey, const FrameRow& row, const cv::Rect& search_region = cv::Rect());
  /// search_region: the region the detector searched in this frame (Detection::search_region,
  /// full-resolution pixels; empty when the detector did not run). Only region mode uses it.
  /// Does not allocate in steady state.
  void write_frame(const cv::Mat& grey, std::int64_t t_ns, const cv::Rect& search_region,
                   std::optional<std::int64_t> utc_ns = std::nullopt);
  /// The writer's own cost: bytes, wall and CPU time of encoding and writing the frames.
  const SinkStats& stats() const noexcept { return sink_->stats(); }
  /// The encoder in use ("ffv1", "libx264", "h264_v4l2m2m", "regions/zstd", "png").
  const std::string& encoder_name() const noexcept { return sink_->encoder_name(); }
  RecordingMode mode() const noexcept { return mode_; }
  TelemetryCsvWriter& telemetry() noexcept { return telemetry_; }
  void write_config(const std::string& toml_text);
  int frames_written() const noexcept { return static_cast<int>(index_); }
  const std::string& dir() const noexcept { return dir_; }
  void close();

 private:
  std::string dir_;
  RecordingMode mode_;
  std::unique_ptr<FrameSink> sink_;
  CsvWriter frames_csv_;
  TelemetryCsvWriter telemetry_;
  std::int64_t index_ = 0;
  std::int64_t last_t_ns_ = 0;
  bool utc_column_ = false;
  bool daemon_columns_ = false;
};

}  // namespace tvp::recording
