#pragma once
// The capture interface the daemon (tvpd) and tvp-replay read frames through, whatever the
// backend (V4L2, libcamera, a recording, a vendor SDK): a FrameSource hands out Frames, each a
// view of one frame's luma plane plus its exposure-midpoint time. Releasing a Frame (its
// destructor, or release()) hands the buffer back to the backend.
//
// Steady state has no exceptions and no heap allocation: next() returns a Status. Opening a
// source (the backends' open_*() functions) throws CaptureError with one line a field
// engineer can act on, e.g.
//   capture: YUYV 1280x720 not offered by /dev/video0 (vivid); it offers GREY 640x480 @30, …
//
// Threads: next(), info(), stats() and last_error() are called from one consumer thread.
// A Frame may be released from any thread, but must be released before its source is
// destroyed. A consumer that holds frames delays a reopen after a device loss (the buffers
// they point into are unmapped only once they are back).

#include <chrono>
#include <cstdint>
#include <stdexcept>
#include <string>
#include <utility>

#include "tvp/capture/luma.hpp"
#include "tvp/capture/params.hpp"
#include "tvp/capture/timestamp.hpp"

namespace tvp::capture {

/// Opening a source failed (device missing, request not offered, file unreadable).
class CaptureError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// What a backend fills in for each frame (the backend contract, device.hpp).
struct FrameData {
  LumaView luma;
  std::int64_t t_ns = 0;         ///< exposure midpoint, CLOCK_MONOTONIC (timestamp.hpp)
  std::int64_t exposure_us = 0;  ///< E used by the timestamp model; 0 = unknown
  std::uint32_t sequence = 0;    ///< the driver's frame counter (V4L2 sequence, libcamera sequence, file index)
  std::uint32_t slot = 0;        ///< backend's buffer id, given back through release
  std::int64_t dequeue_ns = 0;   ///< CLOCK_MONOTONIC when the backend took the frame from the driver
};

/// Implemented by sources: takes a frame's buffer back. Thread-safe.
class FrameOwner {
 public:
  virtual void release_frame(std::uint32_t slot) noexcept = 0;

 protected:
  ~FrameOwner() = default;
};

/// One delivered frame: a luma view valid until release. Move-only.
class Frame {
 public:
  Frame() = default;
  Frame(FrameOwner& owner, const FrameData& data, std::uint32_t dropped_before) noexcept
      : owner_(&owner), data_(data), dropped_before_(dropped_before) {}
  Frame(Frame&& o) noexcept : owner_(std::exchange(o.owner_, nullptr)), data_(o.data_), dropped_before_(o.dropped_before_) {}
  Frame& operator=(Frame&& o) noexcept {
    if (this != &o) {
      release();
      owner_ = std::exchange(o.owner_, nullptr);
      data_ = o.data_;
      dropped_before_ = o.dropped_before_;
    }
    return *this;
  }
  Frame(const Frame&) = delete;
  Frame& operator=(const Frame&) = delete;
  ~Frame() { release(); }

  /// Whether this holds a frame (false after release or when default-constructed).
  bool valid() const noexcept { return owner_ != nullptr; }
  explicit operator bool() const noexcept { return valid(); }

  /// 8-bit luma; wrap without a copy: cv::Mat(h, w, CV_8UC1, const_cast<uint8_t*>(data), stride).
  const LumaView& luma() const noexcept { return data_.luma; }
  /// Exposure midpoint, ns, CLOCK_MONOTONIC (file source: the recording's frames.csv t_ns).
  std::int64_t t_ns() const noexcept { return data_.t_ns; }
  /// The exposure time the timestamp model used, µs (0 = unknown).
  std::int64_t exposure_us() const noexcept { return data_.exposure_us; }
  /// The driver's sequence number (not necessarily continuous).
  std::uint32_t sequence() const noexcept { return data_.sequence; }
  /// Frames lost between the previously delivered frame and this one: overwritten in the
  /// hand-off because the consumer was slower, plus gaps in the driver's sequence.
  std::uint32_t dropped_before() const noexcept { return dropped_before_; }
  /// CLOCK_MONOTONIC when the backend dequeued it; now − dequeue_ns = hand-off latency.
  std::int64_t dequeue_ns() const noexcept { return data_.dequeue_ns; }

  /// Hands the buffer back now (the destructor does it otherwise).
  void release() noexcept {
    if (owner_ != nullptr) std::exchange(owner_, nullptr)->release_frame(data_.slot);
  }

 private:
  FrameOwner* owner_ = nullptr;
  FrameData data_;
  std::uint32_t dropped_before_ = 0;
};

enum class Status : std::uint8_t {
  ok,              ///< a frame was delivered
  timeout,         ///< nothing within the timeout (streaming, or reopening after a loss)
  device_lost,     ///< the device vanished or stalled; reported once per loss, reopening runs
  end_of_stream,   ///< a file source has delivered its last frame (every later call too)
  too_many_held,   ///< the consumer holds SourceInfo::max_held frames; release one first
  failed,          ///< unrecoverable (last_error() says why); every later call too
};
const char* to_string(Status s) noexcept;

/// What was negotiated with the device when it opened (a reopen asks for the same).
struct StreamInfo {
  SourceKind source = SourceKind::v4l2;
  std::string device;       ///< as opened (path, camera id, recording directory)
  std::string description;  ///< driver and card name, camera model, or the video file
  PixelFormat format = PixelFormat::grey;
  std::string device_format;  ///< the device's own name for it (V4L2 fourcc "YUYV", libcamera "NV12")
  /// Luma encoding and range as the device reports them ("ITU-R 601, limited range 16–235"):
  /// the same scene gives different DN in full and limited range.
  std::string colorimetry;
  int width_px = 0;
  int height_px = 0;
  double fps = 0.0;             ///< nominal rate the device reports; 0 = unknown
  int buffers = 0;              ///< driver buffers in use
  int max_held = 1;             ///< frames the consumer may hold at once
  std::int64_t exposure_us = 0; ///< read back (or configured) at open; 0 = automatic and not reported
  bool exposure_auto = true;
  double gain = 0.0;            ///< read back at open; 0 = automatic / unknown
  bool gain_auto = true;
  std::int64_t readout_us = 0;  ///< R of the timestamp model
};

struct SourceStats {
  std::uint64_t frames_captured = 0;   ///< taken from the driver
  std::uint64_t frames_delivered = 0;  ///< handed to the consumer
  std::uint64_t dropped_handoff = 0;   ///< overwritten because the consumer was slower (newest wins)
  std::uint64_t dropped_driver = 0;    ///< gaps in the driver's sequence numbers
  std::uint64_t frames_errored = 0;    ///< buffers the driver marked as corrupt (given back unread)
  std::uint64_t losses = 0;            ///< device lost or stalled
  std::uint64_t reopens = 0;           ///< successful reopens after a loss
  bool streaming = false;
  /// Capture-thread work per frame from dequeue to luma view (timestamp model, packed luma
  /// extraction, hand-off), summed, ns; divide by frames_captured.
  std::int64_t capture_work_ns = 0;
};

class FrameSource {
 public:
  virtual ~FrameSource() = default;
  /// Waits up to timeout for the next frame. On Status::ok `frame` holds it (whatever it
  /// held before is released first); otherwise `frame` is left empty.
  virtual Status next(Frame& frame, std::chrono::nanoseconds timeout) noexcept = 0;
  virtual const StreamInfo& info() const noexcept = 0;
  virtual SourceStats stats() const noexcept = 0;
  /// One line on the last loss or failure ("" if none).
  virtual std::string last_error() const = 0;
};

}  // namespace tvp::capture
