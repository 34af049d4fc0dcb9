#pragma once
// The one-frame mailbox between the capture thread and the consumer: newest frame wins.
// The producer publishes every frame it dequeues; if the consumer has not taken the previous
// one yet, that one comes back to the producer, which returns it to the device at once. So a
// slow consumer always gets the newest frame, the device never runs out of buffers because
// of it, and no buffer is ever written while the consumer reads it (a frame is owned by
// exactly one of: the device, the mailbox, the consumer). Drops are counted and reported
// with the next delivered frame.
//
// The mailbox also carries the events a consumer must see: a device loss (once per loss),
// and the end of a stream or an unrecoverable failure (sticky). It counts the frames the
// consumer holds, so that the capture thread can wait for them before unmapping buffers.
//
// Threads: publish/post_*/wait_all_released from the producer; take/taken_released from
// the consumer (taken_released may come from any thread). No allocation.

#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <mutex>
#include <optional>

#include "tvp/capture/frame_source.hpp"

namespace tvp::capture {

class HandoffMailbox {
 public:
  /// Offers the newest frame; `driver_gap` frames were lost in the driver just before it.
  /// Returns the frame it displaced (not taken in time), which the caller gives back.
  std::optional<FrameData> publish(const FrameData& frame, std::uint32_t driver_gap = 0);
  /// Marks a device loss for the consumer (Status::device_lost, once). Returns the frame
  /// that was waiting, which the caller gives back (it is stale now).
  std::optional<FrameData> post_loss();
  /// end_of_stream or failed: every later take() returns it once nothing is waiting.
  void post_final(Status status);

  /// Waits up to timeout. Status::ok: `frame` is the newest frame, now held by the consumer
  /// (call taken_released() when it is given back), `dropped_before` the frames lost since
  /// the previous take.
  Status take(FrameData& frame, std::uint32_t& dropped_before, std::chrono::nanoseconds timeout);
  /// A frame from take() was given back.
  void taken_released();
  /// Frames the consumer holds now.
  int held() const;
  /// Waits until the consumer holds no frame, or until timeout; true when none is held.
  bool wait_all_released(std::chrono::nanoseconds timeout);
  /// Wakes every waiter (shutdown).
  void wake_all();

  std::uint64_t delivered() const;
  std::uint64_t dropped_handoff() const;

 private:
  mutable std::mutex mutex_;
  std::condition_variable frame_cv_;     // consumer waits for a frame or an event
  std::condition_variable released_cv_;  // producer waits for held_ == 0
  std::optional<FrameData> pending_;
  std::uint32_t dropped_since_take_ = 0;
  bool loss_pending_ = false;
  Status final_ = Status::ok;  // ok = none yet
  int held_ = 0;
  std::uint64_t delivered_ = 0;
  std::uint64_t dropped_handoff_ = 0;
};

}  // namespace tvp::capture
