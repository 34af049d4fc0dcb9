#include "tvp/capture/luma.hpp"

#include <array>
#include <utility>

namespace tvp::capture {
namespace {

constexpr std::array<std::pair<PixelFormat, std::string_view>, 7> kNames = {{
    {PixelFormat::auto_select, "auto"},
    {PixelFormat::grey, "grey"},
    {PixelFormat::nv12, "nv12"},
    {PixelFormat::nv16, "nv16"},
    {PixelFormat::yuv420, "yuv420"},
    {PixelFormat::yuyv, "yuyv"},
    {PixelFormat::uyvy, "uyvy"},
}};

}  // namespace

std::string_view to_string(PixelFormat f) noexcept {
  for (const auto& [format, name] : kNames)
    if (format == f) return name;
  return "?";
}

std::optional<PixelFormat> pixel_format_from_string(std::string_view s) noexcept {
  for (const auto& [format, name] : kNames)
    if (name == s) return format;
  return std::nullopt;
}

std::optional<LumaLayout> luma_layout(PixelFormat f) noexcept {
  switch (f) {
    case PixelFormat::grey:
    case PixelFormat::nv12:
    case PixelFormat::nv16:
    case PixelFormat::yuv420: return LumaLayout{true, 1, 0};
    case PixelFormat::yuyv: return LumaLayout{false, 2, 0};
    case PixelFormat::uyvy: return LumaLayout{false, 2, 1};
    case PixelFormat::auto_select: break;
  }
  return std::nullopt;
}

std::ptrdiff_t min_stride_bytes(PixelFormat f, int width_px) noexcept {
  const auto layout = luma_layout(f);
  return layout ? static_cast<std::ptrdiff_t>(width_px) * layout->bytes_per_pixel : 0;
}

std::size_t luma_bytes(PixelFormat f, int width_px, int height_px, std::ptrdiff_t stride_bytes) noexcept {
  if (width_px <= 0 || height_px <= 0) return 0;
  return static_cast<std::size_t>(stride_bytes) * static_cast<std::size_t>(height_px - 1) +
         static_cast<std::size_t>(min_stride_bytes(f, width_px));
}

void extract_packed_luma(const std::uint8_t* src, std::ptrdiff_t src_stride_bytes, int width_px, int height_px,
                         int luma_offset, std::uint8_t* dst, std::ptrdiff_t dst_stride_bytes) noexcept {
  for (int v = 0; v < height_px; ++v) {
    // __restrict: source and destination never overlap (driver buffer → our buffer), which
    // lets the compiler vectorise the stride-2 gather without a runtime alias check.
    const std::uint8_t* __restrict in = src + static_cast<std::ptrdiff_t>(v) * src_stride_bytes + luma_offset;
    std::uint8_t* __restrict out = dst + static_cast<std::ptrdiff_t>(v) * dst_stride_bytes;
    for (int u = 0; u < width_px; ++u) out[u] = in[2 * u];
  }
}

}  // namespace tvp::capture
