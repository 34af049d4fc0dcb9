#pragma once
// The V4L2 backend: mmap streaming from a video capture node (single- or multi-planar API),
// opened by path or by a stable /dev/v4l/by-id/… link. Open = QUERYCAP, S_FMT, S_PARM, the
// exposure and gain controls (set, then read back), REQBUFS (CaptureParams::buffers, >= 4),
// mmap, QBUF, STREAMON; each frame = poll with a timeout, DQBUF, the timestamp model
// (timestamp.hpp), the luma view. GREY, NV12, NV16 and YU12 luma is a view into the driver's
// buffer; YUYV and UYVY luma is extracted in one pass into a buffer the backend owns and the
// driver buffer is queued again at once. A request the device does not offer fails on open
// with what it offers instead.
//
// No OpenCV; only <linux/videodev2.h> (in the .cpp).

#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "tvp/capture/device.hpp"

namespace tvp::capture::v4l2 {

/// A Device for the parameters (nothing is opened until open()).
class V4l2Device : public Device {
 public:
  /// VIDIOC_STREAMOFF, every buffer queued again, VIDIOC_STREAMON, without closing the node.
  /// Only with no frame outstanding. 0 or a negative errno with the reason in `error`.
  virtual int restart_stream(std::string& error) = 0;
};
std::unique_ptr<V4l2Device> make_device(const CaptureParams& params, const Logger& log);

/// The live source tvpd uses: make_device() behind the capture thread (device.hpp). Throws
/// CaptureError when the first open fails.
std::unique_ptr<FrameSource> open(const CaptureParams& params, const Logger& log);

// ------------------------------------------------------------------- what a node offers
struct SizeOffer {
  /// Discrete size: min = max. Stepwise/continuous: the range and step.
  int min_width_px = 0, max_width_px = 0, step_width_px = 0;
  int min_height_px = 0, max_height_px = 0, step_height_px = 0;
  /// Frame rates at max size, Hz (discrete intervals), highest first; a stepwise interval
  /// range is given as its two ends.
  std::vector<double> fps;
  bool discrete() const noexcept { return min_width_px == max_width_px && min_height_px == max_height_px; }
};

struct FormatOffer {
  std::uint32_t fourcc = 0;
  std::string description;            ///< the driver's, e.g. "YUYV 4:2:2"
  std::optional<PixelFormat> format;  ///< nullopt: tvp cannot read it (MJPG, RGB, Bayer …)
  std::vector<SizeOffer> sizes;
};

struct ControlOffer {
  std::uint32_t id = 0;
  std::string name;
  std::string type;  ///< "int", "bool", "menu", "button", "int64", "string", …
  std::int64_t minimum = 0, maximum = 0, step = 0, default_value = 0;
  std::optional<std::int64_t> value;  ///< current value where it can be read
  std::vector<std::string> menu;      ///< "index: name" of each menu item
  bool inactive = false, read_only = false;
};

struct NodeReport {
  std::string path;
  std::string driver, card, bus_info;
  std::uint32_t device_caps = 0;
  bool video_capture = false;  ///< a capture node (single- or multi-planar) that can stream
  bool multiplanar = false;
  std::vector<std::string> inputs;
  std::vector<FormatOffer> formats;
  std::vector<ControlOffer> controls;
  /// Current format as "YUYV 1280x720 @12.5".
  std::string current;
};

/// Queries a node (no streaming). Throws CaptureError naming the path when it cannot be
/// opened or is not a V4L2 device.
NodeReport describe(const std::string& path);

/// /dev/video* in numeric order.
std::vector<std::string> list_nodes();
/// The /dev/v4l/by-id and by-path links that point at a node.
std::vector<std::string> stable_links(const std::string& node);

/// "GREY 640x480 @30, 1280x720 @12.5/10; YUYV …" — the formats tvp reads, with their sizes
/// and rates, plus the names of the ones it does not (the "it offers" part of errors).
std::string offer_summary(const NodeReport& r);
/// Rates a format offers at one size, "@12.5, 10, 5" ("" if the driver does not say).
std::string rates_at(const NodeReport& r, std::uint32_t fourcc, int width_px, int height_px);

/// V4L2 fourcc ↔ PixelFormat (NV12M, NV16M, YM12 — the multi-planar variants — map too).
std::optional<PixelFormat> from_fourcc(std::uint32_t fourcc) noexcept;
std::uint32_t to_fourcc(PixelFormat f) noexcept;
std::string fourcc_text(std::uint32_t fourcc);

/// The timestamp model's event for a v4l2_buffer's flags (timestamp.hpp).
StampEvent stamp_event(std::uint32_t buffer_flags) noexcept;

}  // namespace tvp::capture::v4l2
