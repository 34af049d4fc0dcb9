#pragma once
// The backend contract. A backend (V4L2, libcamera, a recording, a vendor SDK's VI/VPSS
// channel) implements Device: open, wait for a filled buffer, take a buffer back, close.
// Everything else a FrameSource does — the capture thread, the newest-frame-wins hand-off,
// counting drops, noticing a stall, closing and reopening with backoff, logging each event
// once — is written once, here, for every backend (src/capture/README.md).
//
// Return codes follow libcamera's streaming-path style: 0 or a negative errno, never an
// exception once open() has succeeded.
//
// Threads: open(), dequeue() and close() run on one thread (the capture thread, or the
// consumer's for a direct source); release() may run on any thread, concurrently with
// dequeue() (V4L2: QBUF and DQBUF on one file are serialised by the kernel), but never
// after close() for a slot of that session: the caller gives every slot back first.

#include <chrono>
#include <cstdint>
#include <memory>
#include <string>

#include "tvp/capture/frame_source.hpp"
#include "tvp/capture/log.hpp"

namespace tvp::capture {

class Device {
 public:
  virtual ~Device() = default;

  /// Opens the device, configures it and starts streaming. 0, or a negative errno with a
  /// one-line reason in `error` ("YUYV 1280x720 not offered by /dev/video0; it offers …").
  /// Called again after close() to reopen with the same request.
  virtual int open(std::string& error) = 0;
  /// Waits up to timeout for a filled buffer and describes it in `frame`. Returns 0,
  /// -ETIMEDOUT (nothing yet), -EAGAIN (a buffer came back unusable, e.g. flagged corrupt:
  /// counted, try again), -ENODEV (the device is gone), -EPIPE (end of stream),
  /// -ENOTRECOVERABLE (cannot go on, e.g. a corrupt recording: error_text() says why), or
  /// another negative errno (the device failed; the source will close and reopen it).
  virtual int dequeue(FrameData& frame, std::chrono::nanoseconds timeout) noexcept = 0;
  /// Takes back the buffer of a frame dequeue() returned. Thread-safe (see above).
  virtual void release(std::uint32_t slot) noexcept = 0;
  /// Stops streaming and closes; no-op when closed. Every slot has been released.
  virtual void close() noexcept = 0;

  /// Valid after a successful open(): what was negotiated.
  virtual const StreamInfo& info() const noexcept = 0;
  /// Frames that may be outside the device at once (in the hand-off plus with the
  /// consumer) without starving it; at least 2.
  virtual int max_outstanding() const noexcept = 0;
  /// Buffers the driver reported as corrupt since open (counted by the device).
  virtual std::uint64_t errored() const noexcept { return 0; }
  /// Why the last dequeue() returned -ENOTRECOVERABLE.
  virtual std::string error_text() const { return {}; }
};

/// Reopening after a loss: wait initial, then double up to max between attempts.
struct ReopenPolicy {
  std::chrono::milliseconds initial{100};
  std::chrono::milliseconds max{5000};
};

struct SourceOptions {
  /// No frame for this long while streaming = stalled (CaptureParams::stall_timeout_ms).
  std::chrono::milliseconds stall_timeout{1000};
  /// false: waiting is never a stall (paced file sources).
  bool detect_stalls = true;
  ReopenPolicy reopen;
};

/// A live source: the device streams on its own capture thread; the newest frame waits in a
/// one-frame mailbox for the consumer, and a frame the consumer did not take before the next
/// arrived goes straight back to the device (counted in dropped_handoff). A loss (ENODEV, an
/// I/O error, no frame for stall_timeout) is reported once as Status::device_lost, then the
/// device is closed and reopened with backoff until it is back. The first open happens here,
/// synchronously: a failure throws CaptureError with the device's reason.
std::unique_ptr<FrameSource> make_threaded_source(std::unique_ptr<Device> device, const Logger& log,
                                                  const SourceOptions& options);

/// A source without a thread: next() dequeues on the consumer's thread, so every frame is
/// delivered (file sources at full speed). A device error ends it (Status::failed).
std::unique_ptr<FrameSource> make_direct_source(std::unique_ptr<Device> device, const Logger& log);

/// SourceOptions from the parameters.
SourceOptions source_options(const CaptureParams& params);

/// Throws CaptureError "capture: <key>: <problem>" when validate(params) finds one.
void require_valid(const CaptureParams& params);

}  // namespace tvp::capture
