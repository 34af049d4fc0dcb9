#pragma once
// What the capture edge is asked for: the [capture] section of tvpd.toml (documented there
// key by key). Pure values with units in their names; validate() checks one set of
// parameters as a whole and names the key that is wrong. A backend that cannot honour a
// valid request says so when it opens the device, naming what the device offers.

#include <optional>
#include <string>
#include <string_view>

#include "tvp/capture/luma.hpp"
#include "tvp/core/params.hpp"

namespace tvp::capture {

enum class SourceKind : std::uint8_t {
  v4l2,       ///< a V4L2 video node (mmap streaming)
  libcamera,  ///< a libcamera camera (Raspberry Pi, ISPs with a libcamera pipeline, UVC)
  file,       ///< a recording directory or a video file (tvp-replay, tests)
};
std::string_view to_string(SourceKind k) noexcept;
std::optional<SourceKind> source_kind_from_string(std::string_view s) noexcept;

/// How a file source delivers frames.
enum class FilePace : std::uint8_t {
  realtime,  ///< at the recorded intervals, newest frame wins like a camera (daemon rehearsal)
  fast,      ///< every frame, as fast as the consumer takes them (replay, tests)
};
std::string_view to_string(FilePace p) noexcept;
std::optional<FilePace> file_pace_from_string(std::string_view s) noexcept;

struct CaptureParams {
  SourceKind source = SourceKind::v4l2;
  /// v4l2: a node path, e.g. /dev/video0 or /dev/v4l/by-id/usb-…-video-index0 ("" =
  /// /dev/video0). libcamera: a camera id or its index in the camera manager's list ("" =
  /// the first). file: a recording directory or a video file (required).
  std::string device;
  PixelFormat pixel_format = PixelFormat::auto_select;
  /// Frame size; 0 × 0 = the [camera] section's (the config reader enforces agreement).
  int width_px = 0;
  int height_px = 0;
  /// Frame rate asked of the device, Hz; 0 = whatever the device is set to.
  double fps = 30.0;
  /// Fixed exposure time, µs; 0 = automatic exposure.
  int exposure_us = 0;
  /// Longest exposure allowed (motion blur), µs; 0 = no limit. With a fixed exposure it
  /// bounds exposure_us; with automatic exposure the backend must be able to enforce it.
  int max_exposure_us = 0;
  /// Fixed analogue gain; 0 = automatic. V4L2: the device's V4L2_CID_GAIN units;
  /// libcamera: the AnalogueGain multiplier (>= 1).
  double gain = 0.0;
  /// Driver buffers: one being filled, one in the hand-off, one with the consumer, one spare.
  int buffers = 4;
  /// No frame for this long while streaming = a stalled device: closed and reopened, ms.
  int stall_timeout_ms = 1000;
  /// Rolling-shutter readout, first row to last, µs (timestamp.hpp); 0 = global shutter/unknown.
  int readout_us = 0;
  /// File source only.
  FilePace file_pace = FilePace::realtime;

  bool exposure_auto() const noexcept { return exposure_us == 0; }
  bool gain_auto() const noexcept { return gain == 0.0; }
  /// device with the per-source default filled in.
  std::string device_or_default() const;
};

/// Smallest driver buffer count (see CaptureParams::buffers).
inline constexpr int kMinBuffers = 4;
/// Largest buffer count asked of a driver (each 1080p buffer is 2–4 MB of kernel memory).
inline constexpr int kMaxBuffers = 32;
/// A stall timeout must span this many frame intervals, else a slow frame looks like a stall.
inline constexpr int kStallMinFrames = 3;

/// Longest exposure a key may ask for, µs: 10 s, beyond any video exposure.
inline constexpr int kMaxExposureKeyUs = 10'000'000;
/// Largest frame side a key may give, px (a typo guard; the device refuses what it lacks).
inline constexpr int kMaxFrameSidePx = 100'000;
/// Largest stall timeout, ms (10 min: longer is no longer a stall watchdog).
inline constexpr int kMaxStallTimeoutMs = 600'000;
/// Longest rolling-shutter readout a key may give, µs.
inline constexpr int kMaxReadoutUs = 1'000'000;
/// Fastest frame rate a key may ask for, Hz (a typo, 300 for 30, is caught).
inline constexpr double kMaxFps = 1000.0;

inline constexpr Choice<SourceKind> kSourceKindChoices[] = {
    {"v4l2", SourceKind::v4l2}, {"libcamera", SourceKind::libcamera}, {"file", SourceKind::file}};
inline constexpr Choice<PixelFormat> kPixelFormatChoices[] = {
    {"auto", PixelFormat::auto_select}, {"grey", PixelFormat::grey},     {"nv12", PixelFormat::nv12},
    {"nv16", PixelFormat::nv16},        {"yuv420", PixelFormat::yuv420}, {"yuyv", PixelFormat::yuyv},
    {"uyvy", PixelFormat::uyvy}};
inline constexpr Choice<FilePace> kFilePaceChoices[] = {{"realtime", FilePace::realtime}, {"fast", FilePace::fast}};

/// The keys of [capture] with their allowed values (tvp/core/params.hpp); the rules
/// between keys are validate()'s.
template <class V>
void visit_params(V& v, CaptureParams& c) {
  v.choice("source", c.source, kSourceKindChoices);
  v.text("device", c.device);
  v.choice("pixel_format", c.pixel_format, kPixelFormatChoices);
  v.integer("width_px", c.width_px, IntRange{0, kMaxFrameSidePx});
  v.integer("height_px", c.height_px, IntRange{0, kMaxFrameSidePx});
  v.number("fps", c.fps, between(0.0, kMaxFps));
  v.integer("exposure_us", c.exposure_us, IntRange{0, kMaxExposureKeyUs});
  v.integer("max_exposure_us", c.max_exposure_us, IntRange{0, kMaxExposureKeyUs});
  v.number("gain", c.gain, at_least(0.0));
  v.integer("buffers", c.buffers, IntRange{kMinBuffers, kMaxBuffers});
  v.integer("stall_timeout_ms", c.stall_timeout_ms, IntRange{1, kMaxStallTimeoutMs});
  v.integer("readout_us", c.readout_us, IntRange{0, kMaxReadoutUs});
  v.choice("file_pace", c.file_pace, kFilePaceChoices);
}

/// Checks one set of parameters as a whole; throws tvp::ParamError naming the [capture]
/// key at fault, e.g. key "exposure_us", message "40000 exceeds max_exposure_us 20000".
void validate(const CaptureParams& p);

}  // namespace tvp::capture
