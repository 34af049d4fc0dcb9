#pragma once
// Pixel formats a capture backend delivers and the one thing the pipeline reads from them:
// the 8-bit luma plane. Planar formats (GREY, NV12, NV16, YUV420) already hold luma as one
// plane, so their view points into the driver's buffer (no copy). Packed 4:2:2 formats
// (YUYV, UYVY) interleave luma with chroma; their luma is extracted in one pass over the
// frame into a buffer the backend owns. No OpenCV here: the consumer wraps a LumaView as
// cv::Mat(height_px, width_px, CV_8UC1, data, stride_bytes), a header over the same memory.

#include <cstddef>
#include <cstdint>
#include <optional>
#include <string_view>

namespace tvp::capture {

enum class PixelFormat : std::uint8_t {
  auto_select,  ///< configuration only: the first the device offers in preferred_formats() order
  grey,         ///< 8-bit luma only (V4L2 GREY, libcamera R8)
  nv12,         ///< luma plane + interleaved CbCr plane, 4:2:0
  nv16,         ///< luma plane + interleaved CbCr plane, 4:2:2
  yuv420,       ///< luma plane + Cb plane + Cr plane, 4:2:0 (V4L2 YU12, libcamera YUV420)
  yuyv,         ///< packed 4:2:2, bytes Y0 Cb Y1 Cr
  uyvy,         ///< packed 4:2:2, bytes Cb Y0 Cr Y1
};

/// Names as written in the configuration ("grey", "nv12", …, "auto").
std::string_view to_string(PixelFormat f) noexcept;
std::optional<PixelFormat> pixel_format_from_string(std::string_view s) noexcept;

/// The order auto_select tries: planar luma first (no copy), packed last.
inline constexpr PixelFormat kPreferredFormats[] = {PixelFormat::grey,   PixelFormat::nv12, PixelFormat::nv16,
                                                     PixelFormat::yuv420, PixelFormat::yuyv, PixelFormat::uyvy};

/// Where luma sits in a format's first plane.
struct LumaLayout {
  bool planar = true;        ///< luma is plane 0 itself (a view, no copy)
  int bytes_per_pixel = 1;   ///< in plane 0 (2 for packed 4:2:2)
  int luma_offset = 0;       ///< byte of the first luma sample within a pixel pair (packed)
};
/// nullopt for auto_select.
std::optional<LumaLayout> luma_layout(PixelFormat f) noexcept;

/// Smallest plane-0 row pitch for a width (bytes).
std::ptrdiff_t min_stride_bytes(PixelFormat f, int width_px) noexcept;

/// Bytes of plane 0 that hold every luma sample: stride × (height − 1) + width × bytes per
/// pixel. A driver buffer with fewer bytes used is rejected rather than read past its data.
std::size_t luma_bytes(PixelFormat f, int width_px, int height_px, std::ptrdiff_t stride_bytes) noexcept;

/// A view of 8-bit luma: sample (u, v) is data[v * stride_bytes + u]. The memory belongs to
/// whoever handed out the view (a Frame keeps it alive).
struct LumaView {
  const std::uint8_t* data = nullptr;
  int width_px = 0;
  int height_px = 0;
  std::ptrdiff_t stride_bytes = 0;

  const std::uint8_t* row(int v) const noexcept { return data + static_cast<std::ptrdiff_t>(v) * stride_bytes; }
};

/// Copies the luma samples of a packed 4:2:2 frame (YUYV: luma_offset 0; UYVY: 1) into dst,
/// one pass, row by row. width_px must be even (4:2:2 pairs); dst_stride_bytes >= width_px.
/// Plain loops the compiler vectorises (SSE2/AVX2 on x86-64, NEON ld2 on aarch64).
void extract_packed_luma(const std::uint8_t* src, std::ptrdiff_t src_stride_bytes, int width_px, int height_px,
                         int luma_offset, std::uint8_t* dst, std::ptrdiff_t dst_stride_bytes) noexcept;

}  // namespace tvp::capture
