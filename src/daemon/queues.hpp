#pragma once
// How data crosses between tvpd's threads (src/daemon/README.md, "Threads"). Each queue is
// bounded and preallocated; a producer never waits for a consumer (a full queue drops its
// oldest entry, counted); the locks are held only to copy an entry.

#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <mutex>
#include <vector>

#include "tvp/core/telemetry.hpp"

namespace tvp::daemon {

std::int64_t mono_ns() noexcept;

/// FC telemetry, I/O thread → processing thread, with its receive time.
class TelemetryQueue {
 public:
  struct Item {
    bool attitude = true;
    AttitudeSample att;
    HeightSample hgt;
    std::int64_t rx_ns = 0;
  };
  /// 1024 entries: 15 s of 50 Hz attitude and 10 Hz heights if the processing thread stalls.
  explicit TelemetryQueue(std::size_t capacity = 1024) : ring_(capacity) {}

  void push(const Item& item) {
    {
      std::lock_guard lock(mutex_);
      if (size_ == ring_.size()) {
        head_ = (head_ + 1) % ring_.size();
        --size_;
        ++dropped_;
      }
      ring_[(head_ + size_) % ring_.size()] = item;
      ++size_;
    }
    cv_.notify_one();
  }
  /// Appends everything queued to out (out keeps its capacity: no allocation in steady state).
  void drain(std::vector<Item>& out) {
    std::lock_guard lock(mutex_);
    for (; size_ > 0; --size_, head_ = (head_ + 1) % ring_.size()) out.push_back(ring_[head_]);
  }
  /// Waits until something is queued, the deadline (CLOCK_MONOTONIC ns) passes or wake().
  void wait_until(std::int64_t deadline_ns) {
    std::unique_lock lock(mutex_);
    const std::int64_t wait = deadline_ns - mono_ns();
    if (size_ > 0 || woken_ || wait <= 0) return;
    cv_.wait_for(lock, std::chrono::nanoseconds(wait), [this] { return size_ > 0 || woken_; });
  }
  void wake() {
    {
      std::lock_guard lock(mutex_);
      woken_ = true;
    }
    cv_.notify_all();
  }
  [[nodiscard]] std::uint64_t dropped() const {
    std::lock_guard lock(mutex_);
    return dropped_;
  }

 private:
  mutable std::mutex mutex_;
  std::condition_variable cv_;
  std::vector<Item> ring_;
  std::size_t head_ = 0, size_ = 0;
  std::uint64_t dropped_ = 0;
  bool woken_ = false;
};

}  // namespace tvp::daemon
