#include "tvp/daemon/log.hpp"

#include <algorithm>
#include <pthread.h>

#include <cerrno>
#include <cstring>
#include <string>
#include <utility>
#include <unistd.h>

namespace tvp::daemon {

Log::Log(const LoggingParams& levels, int fd) : fd_(fd), ring_(kRecords) {
  set_levels(levels);
  thread_ = std::thread([this] {
    ::pthread_setname_np(::pthread_self(), "tvp-log");
    run();
  });
}

Log::~Log() {
  {
    std::lock_guard lock(mutex_);
    stop_ = true;
  }
  cv_.notify_all();
  if (thread_.joinable()) thread_.join();
}

int Log::priority(LogLevel level) noexcept {
  switch (level) {
    case LogLevel::debug: return 7;
    case LogLevel::info: return 6;
    case LogLevel::notice: return 5;
    case LogLevel::warning: return 4;
    case LogLevel::error: return 3;
  }
  return 6;
}

void Log::set_levels(const LoggingParams& p) noexcept {
  for (std::size_t c = 0; c < levels_.size(); ++c)
    levels_[c].store(static_cast<std::uint8_t>(p.level_of(static_cast<LogCategory>(c))), std::memory_order_relaxed);
}

void Log::write(LogCategory category, LogLevel level, std::string_view text) noexcept {
  if (!enabled(category, level)) return;
  {
    std::lock_guard lock(mutex_);
    if (size_ == ring_.size()) {
      ++dropped_pending_;
      dropped_total_.fetch_add(1);
      return;
    }
    Record& r = ring_[(head_ + size_) % ring_.size()];
    r.category = category;
    r.level = level;
    r.length = static_cast<std::uint16_t>(std::min(text.size(), kTextBytes));
    std::memcpy(r.text.data(), text.data(), r.length);
    ++size_;
  }
  cv_.notify_one();
}

bool Log::flush(std::chrono::milliseconds timeout) {
  std::unique_lock lock(mutex_);
  return idle_cv_.wait_for(lock, timeout, [this] { return size_ == 0 && !writing_; });
}

capture::LogSink Log::capture_sink() {
  return [this](capture::LogLevel level, std::string_view category, std::string_view message) {
    LogLevel l = LogLevel::info;
    switch (level) {
      case capture::LogLevel::debug: l = LogLevel::debug; break;
      case capture::LogLevel::info: l = LogLevel::info; break;
      case capture::LogLevel::warning: l = LogLevel::warning; break;
      case capture::LogLevel::error: l = LogLevel::error; break;
    }
    if (!enabled(LogCategory::capture, l)) return;
    std::string line;
    line.reserve(category.size() + message.size() + 2);
    line.append(category).append(": ").append(message);
    write(LogCategory::capture, l, line);
  };
}

void Log::run() {
  std::string out;
  out.reserve(kTextBytes + 64);
  for (;;) {
    Record r{};
    std::uint64_t dropped = 0;
    {
      std::unique_lock lock(mutex_);
      writing_ = false;
      if (size_ == 0) idle_cv_.notify_all();
      cv_.wait(lock, [this] { return stop_ || size_ > 0; });
      if (size_ == 0 && stop_) break;
      r = ring_[head_];
      head_ = (head_ + 1) % ring_.size();
      --size_;
      dropped = std::exchange(dropped_pending_, 0);
      writing_ = true;
    }
    out.clear();
    if (dropped > 0)
      out += "<4>daemon: " + std::to_string(dropped) + " log line(s) dropped: the log output was blocked\n";
    out += '<';
    out += static_cast<char>('0' + priority(r.level));
    out += '>';
    out += kLogCategoryNames[static_cast<std::size_t>(r.category)];
    out += ": ";
    out.append(r.text.data(), r.length);
    out += '\n';
    // The only blocking write of the daemon, on this thread alone.
    for (std::size_t off = 0; off < out.size();) {
      const ssize_t n = ::write(fd_, out.data() + off, out.size() - off);
      if (n < 0 && errno == EINTR) continue;
      if (n <= 0) break;  // stderr closed: nothing sensible to do
      off += static_cast<std::size_t>(n);
    }
  }
  std::lock_guard lock(mutex_);
  writing_ = false;
  idle_cv_.notify_all();
}

}  // namespace tvp::daemon
