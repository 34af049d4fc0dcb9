#pragma once
// Logging for the capture edge, after libcamera's model: every message has a category
// ("capture", "capture.v4l2", "capture.libcamera", "capture.file") and a level, and the
// threshold is set at run time. No global logger: a Logger is passed to each backend.
// Messages are built only for events (open, loss, reopen, a changed setting), never per
// frame, so logging does not allocate in the steady state.
//
// Threads: log() is called from the capture thread and from the consumer's; the sink must
// be safe to call from both (stderr_sink() is).

#include <cstdint>
#include <functional>
#include <string>
#include <string_view>

namespace tvp::capture {

enum class LogLevel : std::uint8_t { debug, info, warning, error };

const char* to_string(LogLevel level) noexcept;

using LogSink = std::function<void(LogLevel level, std::string_view category, std::string_view message)>;

/// Category names used by this library.
namespace log_category {
inline constexpr std::string_view capture = "capture";
inline constexpr std::string_view v4l2 = "capture.v4l2";
inline constexpr std::string_view libcamera = "capture.libcamera";
inline constexpr std::string_view file = "capture.file";
}  // namespace log_category

class Logger {
 public:
  /// sink empty = stderr_sink(); messages below threshold are dropped before formatting.
  explicit Logger(LogSink sink = {}, LogLevel threshold = LogLevel::info);

  bool enabled(LogLevel level) const noexcept { return level >= threshold_; }
  void log(LogLevel level, std::string_view category, std::string_view message) const;
  void set_threshold(LogLevel level) noexcept { threshold_ = level; }

  /// One line per message on stderr: "tvp capture.v4l2 WARN: <message>".
  static LogSink stderr_sink();

 private:
  LogSink sink_;
  LogLevel threshold_;
};

}  // namespace tvp::capture
