#pragma once
// Internal: the frame sources and sinks behind FrameSource::open / FrameSink::open.

#include <chrono>
#include <ctime>
#include <memory>
#include <string>

#include "tvp/recording/frames.hpp"

namespace tvp::recording::detail {

/// A video through libavformat/libavcodec, or nullptr (with why) when libav cannot open it
/// or gives no 8-bit luma plane for it (then OpenCV's reader is tried).
std::unique_ptr<FrameSource> open_libav_source(const std::string& path, int decoder_threads, std::string& why);
/// FFV1 / H.264 / H.265 into Matroska.
std::unique_ptr<FrameSink> open_libav_sink(RecordingMode mode, const std::string& path, int width_px, int height_px,
                                           double fps, const EncoderOptions& options);
std::unique_ptr<FrameSource> open_region_source(const std::string& path);
std::unique_ptr<FrameSink> open_region_sink(const std::string& path, int width_px, int height_px, double fps,
                                            const EncoderOptions& options);
/// Runs source's read() on a decode thread, `depth` frames ahead of the consumer.
std::unique_ptr<FrameSource> make_prefetching(std::unique_ptr<FrameSource> source, int depth);

/// CPU time of the calling thread, ms.
inline double thread_cpu_ms() noexcept {
  timespec ts{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return static_cast<double>(ts.tv_sec) * 1e3 + static_cast<double>(ts.tv_nsec) * 1e-6;
}

/// Measures one write() into SinkStats (wall and thread CPU).
class SinkTimer {
 public:
  explicit SinkTimer(SinkStats& s) noexcept : s_(s), wall0_(std::chrono::steady_clock::now()), cpu0_(thread_cpu_ms()) {}
  ~SinkTimer() {
    const double wall = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - wall0_).count();
    s_.last_wall_ms = wall;
    s_.total_wall_ms += wall;
    s_.max_wall_ms = wall > s_.max_wall_ms ? wall : s_.max_wall_ms;
    s_.total_cpu_ms += thread_cpu_ms() - cpu0_;
  }
  SinkTimer(const SinkTimer&) = delete;
  SinkTimer& operator=(const SinkTimer&) = delete;

 private:
  SinkStats& s_;
  std::chrono::steady_clock::time_point wall0_;
  double cpu0_;
};

/// Throws CsvError unless grey is CV_8UC1 of size.
void check_frame(const cv::Mat& grey, cv::Size size, const std::string& path);

}  // namespace tvp::recording::detail
