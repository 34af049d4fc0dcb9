#include "tvp/capture/handoff.hpp"

#include <utility>

namespace tvp::capture {

std::optional<FrameData> HandoffMailbox::publish(const FrameData& frame, std::uint32_t driver_gap) {
  std::optional<FrameData> displaced;
  {
    const std::lock_guard lock(mutex_);
    dropped_since_take_ += driver_gap;
    if (pending_) {
      displaced = pending_;
      ++dropped_since_take_;
      ++dropped_handoff_;
    }
    pending_ = frame;
  }
  frame_cv_.notify_one();
  return displaced;
}

std::optional<FrameData> HandoffMailbox::post_loss() {
  std::optional<FrameData> stale;
  {
    const std::lock_guard lock(mutex_);
    stale = std::exchange(pending_, std::nullopt);
    if (stale) ++dropped_since_take_;
    loss_pending_ = true;
  }
  frame_cv_.notify_one();
  return stale;
}

void HandoffMailbox::post_final(Status status) {
  {
    const std::lock_guard lock(mutex_);
    final_ = status;
  }
  frame_cv_.notify_one();
}

Status HandoffMailbox::take(FrameData& frame, std::uint32_t& dropped_before, std::chrono::nanoseconds timeout) {
  std::unique_lock lock(mutex_);
  const bool ready = frame_cv_.wait_for(lock, timeout, [this] { return pending_ || loss_pending_ || final_ != Status::ok; });
  if (!ready) return Status::timeout;
  if (loss_pending_) {
    loss_pending_ = false;
    return Status::device_lost;
  }
  if (pending_) {
    frame = *pending_;
    pending_.reset();
    dropped_before = std::exchange(dropped_since_take_, 0);
    ++held_;
    ++delivered_;
    return Status::ok;
  }
  return final_;
}

void HandoffMailbox::taken_released() {
  {
    const std::lock_guard lock(mutex_);
    --held_;
  }
  released_cv_.notify_all();
}

int HandoffMailbox::held() const {
  const std::lock_guard lock(mutex_);
  return held_;
}

bool HandoffMailbox::wait_all_released(std::chrono::nanoseconds timeout) {
  std::unique_lock lock(mutex_);
  return released_cv_.wait_for(lock, timeout, [this] { return held_ == 0; });
}

void HandoffMailbox::wake_all() {
  frame_cv_.notify_all();
  released_cv_.notify_all();
}

std::uint64_t HandoffMailbox::delivered() const {
  const std::lock_guard lock(mutex_);
  return delivered_;
}

std::uint64_t HandoffMailbox::dropped_handoff() const {
  const std::lock_guard lock(mutex_);
  return dropped_handoff_;
}

}  // namespace tvp::capture
