#include "tvp/capture/params.hpp"

#include <cmath>
#include <string>

namespace tvp::capture {
namespace {

constexpr double kUsPerS = 1e6;

std::string num(double v) {
  std::string s = std::to_string(v);
  // to_string gives 6 decimals; drop the trailing zeros for readable messages.
  while (!s.empty() && s.back() == '0') s.pop_back();
  if (!s.empty() && s.back() == '.') s.pop_back();
  return s;
}

}  // namespace

std::string_view to_string(SourceKind k) noexcept {
  switch (k) {
    case SourceKind::v4l2: return "v4l2";
    case SourceKind::libcamera: return "libcamera";
    case SourceKind::file: return "file";
  }
  return "?";
}

std::optional<SourceKind> source_kind_from_string(std::string_view s) noexcept {
  for (SourceKind k : {SourceKind::v4l2, SourceKind::libcamera, SourceKind::file})
    if (to_string(k) == s) return k;
  return std::nullopt;
}

std::string_view to_string(FilePace p) noexcept { return p == FilePace::fast ? "fast" : "realtime"; }

std::optional<FilePace> file_pace_from_string(std::string_view s) noexcept {
  if (s == "realtime") return FilePace::realtime;
  if (s == "fast") return FilePace::fast;
  return std::nullopt;
}

std::string CaptureParams::device_or_default() const {
  if (!device.empty()) return device;
  switch (source) {
    case SourceKind::v4l2: return "/dev/video0";
    case SourceKind::libcamera: return "0";
    case SourceKind::file: break;
  }
  return {};
}

void validate(const CaptureParams& p) {
  auto err = [](const char* key, std::string msg) { return tvp::ParamError(key, std::move(msg)); };
  if (p.source == SourceKind::file && p.device.empty())
    throw err("device", "a file source needs a recording directory or a video file");
  if (p.source == SourceKind::file && p.pixel_format != PixelFormat::auto_select &&
      p.pixel_format != PixelFormat::grey)
    throw err("pixel_format", "a file source delivers grey frames; expected \"auto\" or \"grey\", got \"" +
                                   std::string(to_string(p.pixel_format)) + "\"");
  if ((p.width_px == 0) != (p.height_px == 0))
    throw err(p.width_px == 0 ? "width_px" : "height_px", "width_px and height_px are set together (or both 0)");
  if (p.width_px < 0) throw err("width_px", "expected >= 0, got " + std::to_string(p.width_px));
  if (p.height_px < 0) throw err("height_px", "expected >= 0, got " + std::to_string(p.height_px));
  if (p.width_px % 2 != 0 && (p.pixel_format == PixelFormat::yuyv || p.pixel_format == PixelFormat::uyvy ||
                              p.pixel_format == PixelFormat::nv12 || p.pixel_format == PixelFormat::nv16 ||
                              p.pixel_format == PixelFormat::yuv420))
    throw err("width_px", "chroma-subsampled formats need an even width, got " + std::to_string(p.width_px));
  if (!std::isfinite(p.fps) || p.fps < 0.0 || p.fps > kMaxFps)
    throw err("fps", "expected a rate in [0, " + num(kMaxFps) + "] Hz (0 = the device's), got " + num(p.fps));
  const double frame_us = p.fps > 0.0 ? kUsPerS / p.fps : 0.0;
  if (p.exposure_us < 0) throw err("exposure_us", "expected >= 0 (0 = automatic), got " + std::to_string(p.exposure_us));
  if (p.max_exposure_us < 0)
    throw err("max_exposure_us", "expected >= 0 (0 = no limit), got " + std::to_string(p.max_exposure_us));
  if (p.exposure_us > 0 && p.max_exposure_us > 0 && p.exposure_us > p.max_exposure_us)
    throw err("exposure_us", std::to_string(p.exposure_us) + " exceeds max_exposure_us " +
                                  std::to_string(p.max_exposure_us));
  if (p.exposure_us > 0 && frame_us > 0.0 && p.exposure_us > frame_us)
    throw err("exposure_us", std::to_string(p.exposure_us) + " µs is longer than one frame at " + num(p.fps) +
                                  " Hz (" + num(std::floor(frame_us)) + " µs)");
  if (!std::isfinite(p.gain) || p.gain < 0.0) throw err("gain", "expected >= 0 (0 = automatic), got " + num(p.gain));
  if (p.buffers < kMinBuffers || p.buffers > kMaxBuffers)
    throw err("buffers", "expected " + std::to_string(kMinBuffers) + " to " + std::to_string(kMaxBuffers) +
                              " (one being filled, one in the hand-off, one with the consumer, one spare), got " +
                              std::to_string(p.buffers));
  if (p.stall_timeout_ms <= 0) throw err("stall_timeout_ms", "expected > 0, got " + std::to_string(p.stall_timeout_ms));
  if (frame_us > 0.0 && p.stall_timeout_ms * 1000.0 < kStallMinFrames * frame_us)
    throw err("stall_timeout_ms", std::to_string(p.stall_timeout_ms) + " ms is shorter than " +
                                       std::to_string(kStallMinFrames) + " frames at " + num(p.fps) + " Hz");
  if (p.readout_us < 0) throw err("readout_us", "expected >= 0, got " + std::to_string(p.readout_us));
  if (frame_us > 0.0 && p.readout_us >= frame_us)
    throw err("readout_us", std::to_string(p.readout_us) + " µs is not shorter than one frame at " + num(p.fps) +
                                 " Hz");
}

}  // namespace tvp::capture
