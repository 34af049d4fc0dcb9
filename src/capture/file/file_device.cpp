// Recordings and video files as a Device (file.hpp).
#include <algorithm>
#include <atomic>
#include <bit>
#include <cerrno>
#include <cmath>
#include <filesystem>
#include <optional>
#include <thread>
#include <vector>

#include <opencv2/core.hpp>

#include "tvp/capture/file.hpp"
#include "tvp/recording/recording.hpp"

namespace tvp::capture::file {
namespace {

namespace fs = std::filesystem;
constexpr double kNsPerS = 1e9;

class FileDevice final : public Device {
 public:
  FileDevice(const CaptureParams& params, const Logger& log) : params_(params), log_(log) {
    info_.source = SourceKind::file;
    info_.device = params.device;
    info_.format = PixelFormat::grey;
    info_.device_format = "grey";
    info_.readout_us = params.readout_us;
  }

  int open(std::string& error) override {
    close();
    const std::string& path = params_.device;
    try {
      if (fs::is_directory(path) && fs::exists(fs::path(path) / recording::RecordingLayout::frames_csv)) {
        reader_.emplace(path);
        rows_ = reader_->frames().size();
        info_.description = "recording " + path + " (" + fs::path(reader_->video_path()).filename().string() + ", " +
                            std::to_string(rows_) + " frames)";
        const auto& f = reader_->frames();
        info_.fps = f.size() > 1 ? (static_cast<double>(f.size()) - 1.0) * kNsPerS /
                                       static_cast<double>(f.back().t_ns - f.front().t_ns)
                                 : 0.0;
      } else {
        if (params_.fps <= 0.0) {
          error = "fps: " + path + " is a plain video or image sequence; its timestamps need fps > 0 (or give a "
                  "recording directory with frames.csv)";
          return -EINVAL;
        }
        video_ = recording::FrameSource::open(path);
        rows_ = 0;
        info_.description = "video " + path;
        info_.fps = params_.fps;
      }
      slots_.assign(static_cast<std::size_t>(params_.buffers), cv::Mat());
      free_.store((1ULL << slots_.size()) - 1);
      next_index_ = 0;
      // Decode the first frame now: its size is checked at open, not mid-stream.
      if (!read_into(0)) {
        error = path + ": holds no frame";
        close();
        return -EINVAL;
      }
    } catch (const std::exception& e) {
      error = e.what();
      close();
      return -EIO;
    }
    const cv::Mat& first = slots_[0];
    info_.width_px = first.cols;
    info_.height_px = first.rows;
    if (params_.width_px > 0 && (first.cols != params_.width_px || first.rows != params_.height_px)) {
      error = "width_px: " + path + " holds " + std::to_string(first.cols) + "x" + std::to_string(first.rows) +
              " frames; [capture] asks for " + std::to_string(params_.width_px) + "x" + std::to_string(params_.height_px);
      close();
      return -EINVAL;
    }
    free_.fetch_and(~1ULL);
    prefetched_ = 0;
    open_ = true;
    info_.buffers = static_cast<int>(slots_.size());
    start_ns_ = monotonic_now_ns();
    log_.log(LogLevel::info, log_category::file,
             "opened " + info_.description + ": " + std::to_string(info_.width_px) + "x" +
                 std::to_string(info_.height_px) + ", " +
                 (params_.file_pace == FilePace::realtime ? "paced at the recorded rate" : "as fast as read"));
    return 0;
  }

  int dequeue(FrameData& frame, std::chrono::nanoseconds timeout) noexcept override {
    if (!open_) return -ENODEV;
    const std::int64_t deadline = monotonic_now_ns() + timeout.count();
    if (!prefetched_) {
      std::uint64_t mask = free_.load();
      while (mask != 0 && !free_.compare_exchange_weak(mask, mask & (mask - 1))) {
      }
      if (mask == 0) return -ETIMEDOUT;  // every slot held (max_outstanding prevents this)
      const int slot = std::countr_zero(mask);
      try {
        if (!read_into(slot)) {
          free_.fetch_or(1ULL << slot);
          return -EPIPE;
        }
      } catch (const std::exception& e) {
        free_.fetch_or(1ULL << slot);
        error_ = e.what();
        return -ENOTRECOVERABLE;
      }
      if (slots_[slot].cols != info_.width_px || slots_[slot].rows != info_.height_px) {
        free_.fetch_or(1ULL << slot);
        error_ = params_.device + ": frame " + std::to_string(current_.index) + " changes size";
        return -ENOTRECOVERABLE;
      }
      prefetched_ = slot;
    }
    if (params_.file_pace == FilePace::realtime) {
      // Due at the recorded offset from the first frame; wait (at most the timeout).
      const std::int64_t due = start_ns_ + (current_.t_ns - first_t_ns_);
      const std::int64_t wait = std::min(due, deadline) - monotonic_now_ns();
      if (wait > 0) std::this_thread::sleep_for(std::chrono::nanoseconds(wait));
      if (monotonic_now_ns() < due) return -ETIMEDOUT;
    }
    const int slot = *prefetched_;
    prefetched_.reset();
    const cv::Mat& m = slots_[slot];
    frame.luma = LumaView{m.data, m.cols, m.rows, static_cast<std::ptrdiff_t>(m.step)};
    frame.t_ns = current_.t_ns;
    frame.exposure_us = 0;
    frame.sequence = static_cast<std::uint32_t>(current_.index);
    frame.slot = static_cast<std::uint32_t>(slot);
    // Handed over now (after decoding and pacing): dequeue → view is the hand-over alone;
    // decoding is the file's own cost (src/capture/README.md, "Measured").
    frame.dequeue_ns = monotonic_now_ns();
    return 0;
  }

  void release(std::uint32_t slot) noexcept override { free_.fetch_or(1ULL << slot); }

  void close() noexcept override {
    reader_.reset();
    video_.reset();
    prefetched_.reset();
    open_ = false;
  }

  const StreamInfo& info() const noexcept override { return info_; }
  int max_outstanding() const noexcept override { return std::max(2, static_cast<int>(slots_.size()) - 1); }
  std::string error_text() const override { return error_; }

 private:
  /// Decodes the next frame into slots_[slot]; false at the end. Throws on a corrupt file.
  bool read_into(int slot) {
    recording::FrameRow row;
    if (reader_) {
      if (!reader_->next(slots_[slot], row)) return false;
    } else {
      if (!video_->read(slots_[slot])) return false;
      row.index = next_index_;
      row.t_ns = std::llround(static_cast<double>(next_index_) * kNsPerS / params_.fps);
    }
    if (next_index_ == 0) first_t_ns_ = row.t_ns;
    ++next_index_;
    current_ = row;
    return true;
  }

  CaptureParams params_;
  Logger log_;
  StreamInfo info_;
  std::optional<recording::RecordingReader> reader_;
  std::unique_ptr<recording::FrameSource> video_;
  std::size_t rows_ = 0;
  std::vector<cv::Mat> slots_;  // decoded frames; a cv::Mat reuses its memory for the same size
  std::atomic<std::uint64_t> free_{0};
  std::optional<int> prefetched_;  // slot holding current_, decoded but not yet delivered
  recording::FrameRow current_;
  std::int64_t next_index_ = 0;
  std::int64_t first_t_ns_ = 0;
  std::int64_t start_ns_ = 0;
  bool open_ = false;
  std::string error_;
};

}  // namespace

std::unique_ptr<Device> make_device(const CaptureParams& params, const Logger& log) {
  return std::make_unique<FileDevice>(params, log);
}

std::unique_ptr<FrameSource> open(const CaptureParams& params, const Logger& log) {
  require_valid(params);
  if (params.file_pace == FilePace::fast) return make_direct_source(make_device(params, log), log);
  SourceOptions options = source_options(params);
  // A recording may have gaps longer than the stall timeout (frames the camera dropped);
  // waiting for the next one is not a stall, and reopening would restart the file.
  options.detect_stalls = false;
  return make_threaded_source(make_device(params, log), log, options);
}

}  // namespace tvp::capture::file
