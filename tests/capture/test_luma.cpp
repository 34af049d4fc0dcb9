// Luma from every format the backends deliver, byte for byte against OpenCV's cvtColor (the
// oracle lives only in this test; the capture library does not use OpenCV).
#include "tvp/capture/luma.hpp"

#include <cstdint>
#include <random>
#include <vector>

#include <gtest/gtest.h>
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

namespace tvp::capture {
namespace {

std::vector<std::uint8_t> random_bytes(std::size_t n, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_int_distribution<int> d(0, 255);
  std::vector<std::uint8_t> v(n);
  for (auto& b : v) b = static_cast<std::uint8_t>(d(rng));
  return v;
}

cv::Mat view_as_mat(const LumaView& v) {
  // The consumer's zero-copy wrap (frame_source.hpp).
  return cv::Mat(v.height_px, v.width_px, CV_8UC1, const_cast<std::uint8_t*>(v.data), static_cast<std::size_t>(v.stride_bytes));
}

void expect_identical(const cv::Mat& got, const cv::Mat& want) {
  ASSERT_EQ(got.size(), want.size());
  ASSERT_EQ(got.type(), CV_8UC1);
  ASSERT_EQ(want.type(), CV_8UC1);
  EXPECT_EQ(cv::countNonZero(got != want), 0);
}

struct Size {
  int w, h;
};
// 1080p, 720p, and a small odd-height frame; row padding on top of the tight pitch.
const Size kSizes[] = {{1920, 1080}, {1280, 720}, {64, 37}};
const int kPads[] = {0, 64};

TEST(Luma, PackedYuyvAndUyvyMatchCvtColor) {
  for (const Size s : kSizes)
    for (const int pad : kPads)
      for (const PixelFormat f : {PixelFormat::yuyv, PixelFormat::uyvy}) {
        SCOPED_TRACE(std::string(to_string(f)) + " " + std::to_string(s.w) + "x" + std::to_string(s.h) + " pad " +
                     std::to_string(pad));
        const auto layout = *luma_layout(f);
        ASSERT_FALSE(layout.planar);
        const std::ptrdiff_t stride = min_stride_bytes(f, s.w) + pad;
        auto src = random_bytes(static_cast<std::size_t>(stride) * s.h, 11);
        const cv::Mat packed(s.h, s.w, CV_8UC2, src.data(), static_cast<std::size_t>(stride));
        cv::Mat want;
        cv::cvtColor(packed, want, f == PixelFormat::yuyv ? cv::COLOR_YUV2GRAY_YUYV : cv::COLOR_YUV2GRAY_UYVY);
        const std::ptrdiff_t dst_stride = s.w + pad / 2;
        std::vector<std::uint8_t> dst(static_cast<std::size_t>(dst_stride) * s.h, 0);
        extract_packed_luma(src.data(), stride, s.w, s.h, layout.luma_offset, dst.data(), dst_stride);
        expect_identical(view_as_mat(LumaView{dst.data(), s.w, s.h, dst_stride}), want);
      }
}

TEST(Luma, PlanarFormatsAreAViewOfPlaneZeroMatchingCvtColor) {
  for (const Size s : kSizes) {
    if (s.h % 2 != 0) continue;  // 4:2:0 needs an even height
    for (const int pad : kPads) {
      SCOPED_TRACE(std::to_string(s.w) + "x" + std::to_string(s.h) + " pad " + std::to_string(pad));
      // NV12 and YU12 (I420) in the V4L2 single-buffer layout: luma rows, then chroma.
      const std::ptrdiff_t stride = s.w + pad;
      auto nv12 = random_bytes(static_cast<std::size_t>(stride) * s.h * 3 / 2, 12);
      const LumaView v{nv12.data(), s.w, s.h, stride};
      cv::Mat want;
      cv::cvtColor(cv::Mat(s.h * 3 / 2, s.w, CV_8UC1, nv12.data(), static_cast<std::size_t>(stride)), want,
                   cv::COLOR_YUV2GRAY_NV12);
      expect_identical(view_as_mat(v), want);
      cv::cvtColor(cv::Mat(s.h * 3 / 2, s.w, CV_8UC1, nv12.data(), static_cast<std::size_t>(stride)), want,
                   cv::COLOR_YUV2GRAY_I420);
      expect_identical(view_as_mat(v), want);
      EXPECT_EQ(luma_bytes(PixelFormat::nv12, s.w, s.h, stride), static_cast<std::size_t>(stride) * (s.h - 1) + s.w);
    }
  }
  for (PixelFormat f : {PixelFormat::grey, PixelFormat::nv12, PixelFormat::nv16, PixelFormat::yuv420}) {
    const auto layout = *luma_layout(f);
    EXPECT_TRUE(layout.planar) << to_string(f);
    EXPECT_EQ(min_stride_bytes(f, 1920), 1920);
  }
  EXPECT_EQ(min_stride_bytes(PixelFormat::yuyv, 1920), 3840);
  EXPECT_EQ(luma_bytes(PixelFormat::yuyv, 1920, 1080, 3840), 3840u * 1080u);
  EXPECT_FALSE(luma_layout(PixelFormat::auto_select).has_value());
}

TEST(Luma, FormatNamesRoundTrip) {
  for (PixelFormat f : {PixelFormat::auto_select, PixelFormat::grey, PixelFormat::nv12, PixelFormat::nv16,
                        PixelFormat::yuv420, PixelFormat::yuyv, PixelFormat::uyvy})
    EXPECT_EQ(pixel_format_from_string(to_string(f)), f);
  EXPECT_FALSE(pixel_format_from_string("GREY").has_value());
  EXPECT_FALSE(pixel_format_from_string("mjpeg").has_value());
}

}  // namespace
}  // namespace tvp::capture
