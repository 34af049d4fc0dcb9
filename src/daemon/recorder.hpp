#pragma once
// The recorder ([recording]): what the daemon saw and sent, written on its own thread so
// that a slow disk never delays a fix. One directory per session under [recording]
// directory, split into parts (NNN/), each a recording in the conventions' layout that
// tvp-replay reproduces (src/daemon/README.md, "Recording"):
//   video.mkv, frames.csv (+ utc_ns, sequence, proc_ns, unrecorded_before),
//   telemetry.csv (as received, on our clock, + rx_ns), fixes.csv (as sent), config.toml
//   (the effective configuration; a calibration file is copied beside it).
//
// The processing thread hands over a copy of each frame into one of queue_frames
// preallocated slots; when none is free the frame is left out (counted, and marked in the
// next row's unrecorded_before), its fix still goes into fixes.csv. Free space is checked
// every second: below min_free_mb the part is closed and recording stops (positioning never
// does); it resumes in a new part at min_free_mb + 10 %. A write error (a full disk) stops it
// the same way. A part is split at split_mb of video.
//
// Threads: frame(), fix_only(), telemetry(), reload() from the processing thread; utc()
// from the I/O thread; status() from any thread; the files only on the recorder's thread.

#include <atomic>
#include <condition_variable>
#include <cstdint>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include <opencv2/core.hpp>

#include "tvp/daemon/log.hpp"
#include "tvp/daemon/params.hpp"
#include "tvp/recording/files.hpp"
#include "tvp/runloop/run_loop.hpp"

namespace tvp::daemon {

class PartWriter;

struct RecorderStatus {
  bool enabled = false;
  bool recording = false;     ///< a part is open
  std::string problem;        ///< why not, when enabled and not recording
  int part = 0;               ///< index of the open (or last) part
  double free_mb = -1.0;      ///< free space of the recording file system; < 0 unknown
  std::uint64_t frames_recorded = 0;
  std::uint64_t frames_dropped = 0;    ///< left out because no slot was free (slow disk)
  std::uint64_t frames_not_recorded = 0;  ///< while recording was stopped
  std::uint64_t parts = 0;
  std::string session_dir;
};

class Recorder {
 public:
  struct Setup {
    RecorderParams params;
    recording::RecordingParams format;  ///< [recording] mode, bitrate, keyframes, encoder
    int width_px = 0, height_px = 0;
    double fps = 30.0;
    std::string effective_toml;    ///< config.toml of the parts
    std::string calibration_path;  ///< copied into each part ("" = none)
  };
  /// Starts the recorder's thread (nothing is written until the first frame).
  Recorder(Setup setup, Log& log);
  ~Recorder();  ///< stop()
  Recorder(const Recorder&) = delete;
  Recorder& operator=(const Recorder&) = delete;

  /// A processed frame and its fix. Copies the frame into a free slot, or leaves it out.
  void frame(const cv::Mat& grey, const recording::FrameRow& row, const Fix& fix, const cv::Rect& search_region);
  /// A telemetry sample as the run loop fed it.
  void telemetry(const runloop::FedSample& sample);
  /// A reloaded configuration: the current part is closed and a new one started with this
  /// config.toml and these samples first (what the new pipeline was given).
  void reload(std::string effective_toml, std::string calibration_path, std::vector<runloop::FedSample> history);
  /// The UTC a frame's outputs were stamped with (from the I/O thread), for frames.csv.
  void utc(std::int64_t t_ns, std::int64_t utc_ns);

  [[nodiscard]] RecorderStatus status() const;
  /// Closes the open part (it replays) and joins the thread.
  void stop();

 private:
  enum class Kind : std::uint8_t { frame, telemetry, reload };
  struct Event {
    Kind kind = Kind::frame;
    int slot = -1;  ///< frame: its image slot, −1 = not recorded (fix only)
    recording::FrameRow row;
    Fix fix;
    cv::Rect roi;
    runloop::FedSample sample;
  };
  struct Reload {
    std::string toml, calibration;
    std::vector<runloop::FedSample> history;
  };

  void run();
  void handle(Event& e);
  void periodic(std::int64_t now_ns);
  bool open_part(const std::string& reason);
  void close_part(const std::string& why_stopped);
  void fail(const std::string& what);
  void flush_telemetry(bool all);
  std::string part_config(const std::string& dir);
  void log(LogLevel level, const std::string& text) { log_.write(LogCategory::recording, level, text); }

  Setup setup_;
  Log& log_;

  // shared with the producers
  mutable std::mutex mutex_;
  std::condition_variable cv_;
  std::vector<cv::Mat> slots_;
  std::vector<bool> slot_free_;
  std::vector<Event> ring_;  // fixed capacity
  std::size_t head_ = 0, size_ = 0;
  std::uint64_t events_dropped_ = 0;
  std::int64_t unrecorded_run_ = 0;  // frames left out since the last recorded one
  std::optional<Reload> reload_;
  struct Utc {
    std::int64_t t_ns = 0, utc_ns = 0;
  };
  std::vector<Utc> utc_ring_;
  std::size_t utc_next_ = 0;
  RecorderStatus status_;
  bool stop_ = false;

  // recorder thread only
  std::unique_ptr<PartWriter> part_;
  std::uint64_t checked_at_bytes_ = 0;  // the part's video bytes at the last free-space check
  std::string session_dir_;
  int next_part_ = 0;
  std::vector<runloop::FedSample> pending_tel_;   // sorted into time order before writing
  std::vector<runloop::FedSample> recent_tel_;    // the last ones written: the next part starts with them
  std::int64_t newest_tel_ns_ = 0;
  std::int64_t last_written_att_ns_ = -1, last_written_hgt_ns_ = -1;
  std::int64_t last_frame_t_ns_ = -1;
  std::int64_t retry_at_ns_ = 0;
  bool stopped_for_space_ = false;
  std::string effective_toml_;
  std::string calibration_;
  std::thread thread_;
};

}  // namespace tvp::daemon
