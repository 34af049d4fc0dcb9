#include "tvp/capture/log.hpp"

#include <cstdio>

namespace tvp::capture {

const char* to_string(LogLevel level) noexcept {
  switch (level) {
    case LogLevel::debug: return "DEBUG";
    case LogLevel::info: return "INFO";
    case LogLevel::warning: return "WARN";
    case LogLevel::error: return "ERROR";
  }
  return "?";
}

Logger::Logger(LogSink sink, LogLevel threshold)
    : sink_(sink ? std::move(sink) : stderr_sink()), threshold_(threshold) {}

void Logger::log(LogLevel level, std::string_view category, std::string_view message) const {
  if (enabled(level)) sink_(level, category, message);
}

LogSink Logger::stderr_sink() {
  return [](LogLevel level, std::string_view category, std::string_view message) {
    // One fprintf per line: stdio locks the stream for the call, so lines from the capture
    // and consumer threads stay whole.
    std::fprintf(stderr, "tvp %.*s %s: %.*s\n", static_cast<int>(category.size()), category.data(), to_string(level),
                 static_cast<int>(message.size()), message.data());
  };
}

}  // namespace tvp::capture
