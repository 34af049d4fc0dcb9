#pragma once
// A scripted Device for the capture tests: frames filled with their sequence number, a
// schedule of losses, stalls and failed reopens, and a record of every contract violation
// (a slot handed out twice, released twice, or the device closed while a slot was out).

#include <cerrno>
#include <chrono>
#include <atomic>
#include <condition_variable>
#include <memory>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include "tvp/capture/device.hpp"

namespace tvp::capture::testing {

struct FakeScript {
  int slots = 4;
  int width_px = 64, height_px = 48;
  std::chrono::microseconds interval{1000};  ///< between frames
  int lose_at = -1;          ///< dequeue of this frame number returns -ENODEV (once)
  int stall_from = -1;       ///< from this frame number no frames until reopened ...
  int stall_reopens = 1;     ///< ... this many times (a stall that outlives reopens)
  int failed_reopens = 0;    ///< open() fails this many times after a loss
  int end_after = -1;        ///< -EPIPE after this many frames
  int unrecoverable_after = -1;
  bool first_open_fails = false;
};

class FakeDevice final : public Device {
 public:
  explicit FakeDevice(FakeScript script) : s_(script), owned_(static_cast<std::size_t>(script.slots), false) {
    buffers_.resize(static_cast<std::size_t>(script.slots) * static_cast<std::size_t>(script.width_px * script.height_px));
    info_.device = "fake0";
    info_.width_px = script.width_px;
    info_.height_px = script.height_px;
    info_.buffers = script.slots;
  }

  int open(std::string& error) override {
    const std::lock_guard lock(m_);
    ++opens_;
    if (s_.first_open_fails && opens_ == 1) {
      error = "fake0: no such device node";
      return -ENOENT;
    }
    if (opens_ > 1 && failed_reopens_so_far_ < s_.failed_reopens) {
      ++failed_reopens_so_far_;
      error = "fake0: no such device node";
      return -ENOENT;
    }
    open_ = true;
    stalled_ = false;
    return 0;
  }

  int dequeue(FrameData& frame, std::chrono::nanoseconds timeout) noexcept override {
    std::this_thread::sleep_for(std::min<std::chrono::nanoseconds>(s_.interval, timeout));
    const std::lock_guard lock(m_);
    if (!open_) {
      ++*violations_;
      return -ENODEV;
    }
    if (s_.end_after >= 0 && produced_ >= s_.end_after) return -EPIPE;
    if (s_.unrecoverable_after >= 0 && produced_ >= s_.unrecoverable_after) return -ENOTRECOVERABLE;
    if (s_.lose_at >= 0 && produced_ == s_.lose_at && !lost_once_) {
      lost_once_ = true;
      return -ENODEV;
    }
    if (s_.stall_from >= 0 && produced_ >= s_.stall_from && !stall_done_) {
      stalled_ = true;
      return -ETIMEDOUT;
    }
    int slot = -1;
    for (int i = 0; i < s_.slots; ++i)
      if (!owned_[static_cast<std::size_t>(i)]) {
        slot = i;
        break;
      }
    if (slot < 0) return -ETIMEDOUT;  // all out: the source let too many out (checked by tests)
    owned_[static_cast<std::size_t>(slot)] = true;
    std::uint8_t* p = data(slot);
    const auto value = static_cast<std::uint8_t>(produced_ & 0xff);
    std::fill(p, p + s_.width_px * s_.height_px, value);
    frame.luma = LumaView{p, s_.width_px, s_.height_px, s_.width_px};
    frame.sequence = static_cast<std::uint32_t>(produced_);
    frame.t_ns = 1'000'000'000 + static_cast<std::int64_t>(produced_) * 1'000'000;
    frame.slot = static_cast<std::uint32_t>(slot);
    frame.dequeue_ns = monotonic_now_ns();
    ++produced_;
    return 0;
  }

  void release(std::uint32_t slot) noexcept override {
    const std::lock_guard lock(m_);
    if (slot >= owned_.size() || !owned_[slot]) ++*violations_;
    else owned_[slot] = false;
  }

  void close() noexcept override {
    const std::lock_guard lock(m_);
    for (bool o : owned_)
      if (o) ++*violations_;  // closed with a buffer still outside
    if (open_) ++closes_;
    open_ = false;
    if (stalled_ && ++stalled_closes_ >= s_.stall_reopens) stall_done_ = true;  // enough reopens cure it
  }

  const StreamInfo& info() const noexcept override { return info_; }
  int max_outstanding() const noexcept override { return s_.slots - 1; }

  std::uint8_t* data(int slot) { return buffers_.data() + static_cast<std::size_t>(slot * s_.width_px * s_.height_px); }
  int produced() const {
    const std::lock_guard lock(m_);
    return produced_;
  }
  /// Contract violations so far; the counter outlives the device (it is destroyed, and
  /// closed, with its source).
  std::shared_ptr<const std::atomic<int>> violations() const { return violations_; }
  int closes() const {
    const std::lock_guard lock(m_);
    return closes_;
  }
  int opens() const {
    const std::lock_guard lock(m_);
    return opens_;
  }

 private:
  FakeScript s_;
  mutable std::mutex m_;
  std::vector<bool> owned_;
  std::vector<std::uint8_t> buffers_;
  StreamInfo info_;
  std::shared_ptr<std::atomic<int>> violations_ = std::make_shared<std::atomic<int>>(0);
  int produced_ = 0, opens_ = 0, closes_ = 0, failed_reopens_so_far_ = 0, stalled_closes_ = 0;
  bool open_ = false, lost_once_ = false, stalled_ = false, stall_done_ = false;
};

}  // namespace tvp::capture::testing
