// The V4L2 backend on a machine without a camera: the errors a field engineer sees, and the
// fourcc table. (The backend against a real driver: tests/capture/vm, under QEMU with vivid.)
#include "tvp/capture/v4l2.hpp"

#include <linux/videodev2.h>

#include <gtest/gtest.h>

#include "capture_error.hpp"

namespace tvp::capture {
namespace {

std::string open_error(const CaptureParams& p) {
  return testing::capture_error_of([&] { v4l2::open(p, Logger([](auto, auto, auto) {})); });
}

TEST(V4l2Host, MissingNodeSaysSo) {
  CaptureParams p;
  p.device = "/dev/video-that-does-not-exist";
  EXPECT_EQ(open_error(p),
            "/dev/video-that-does-not-exist: no such device node (camera unplugged, or another /dev/video number?)");
}

TEST(V4l2Host, ANonV4l2FileIsNamed) {
  CaptureParams p;
  p.device = "/dev/null";
  EXPECT_EQ(open_error(p).rfind("/dev/null: not a V4L2 device (VIDIOC_QUERYCAP", 0), 0u) << open_error(p);
  EXPECT_THROW(v4l2::describe("/dev/null"), CaptureError);
}

TEST(V4l2Host, InvalidParametersNameTheKey) {
  CaptureParams p;
  p.buffers = 1;
  EXPECT_EQ(open_error(p).rfind("capture: buffers: expected 4 to 32", 0), 0u) << open_error(p);
}

TEST(V4l2Host, FourccTable) {
  using v4l2::from_fourcc;
  EXPECT_EQ(from_fourcc(V4L2_PIX_FMT_GREY), PixelFormat::grey);
  EXPECT_EQ(from_fourcc(V4L2_PIX_FMT_YUYV), PixelFormat::yuyv);
  EXPECT_EQ(from_fourcc(V4L2_PIX_FMT_UYVY), PixelFormat::uyvy);
  EXPECT_EQ(from_fourcc(V4L2_PIX_FMT_NV12), PixelFormat::nv12);
  EXPECT_EQ(from_fourcc(V4L2_PIX_FMT_NV12M), PixelFormat::nv12);
  EXPECT_EQ(from_fourcc(V4L2_PIX_FMT_NV16), PixelFormat::nv16);
  EXPECT_EQ(from_fourcc(V4L2_PIX_FMT_YUV420), PixelFormat::yuv420);
  EXPECT_FALSE(from_fourcc(V4L2_PIX_FMT_MJPEG).has_value());
  EXPECT_EQ(v4l2::to_fourcc(PixelFormat::nv12), V4L2_PIX_FMT_NV12);  // the contiguous one first
  EXPECT_EQ(v4l2::fourcc_text(V4L2_PIX_FMT_YUYV), "YUYV");
  EXPECT_EQ(v4l2::fourcc_text(V4L2_PIX_FMT_GREY), "GREY");
}

TEST(V4l2Host, OfferSummaryListsReadableFormatsWithSizesAndRates) {
  v4l2::NodeReport r;
  v4l2::FormatOffer grey;
  grey.fourcc = V4L2_PIX_FMT_GREY;
  grey.format = PixelFormat::grey;
  v4l2::SizeOffer s;
  s.min_width_px = s.max_width_px = 640;
  s.min_height_px = s.max_height_px = 480;
  s.fps = {30, 15};
  grey.sizes.push_back(s);
  v4l2::FormatOffer mjpg;
  mjpg.fourcc = V4L2_PIX_FMT_MJPEG;
  v4l2::FormatOffer yuyv = grey;
  yuyv.fourcc = V4L2_PIX_FMT_YUYV;
  yuyv.format = PixelFormat::yuyv;
  v4l2::FormatOffer nv12 = grey;
  nv12.fourcc = V4L2_PIX_FMT_NV12;
  nv12.format = PixelFormat::nv12;
  nv12.sizes[0].fps = {12.5};
  r.formats = {grey, mjpg, yuyv, nv12};
  // Same sizes and rates listed together; the highest rate at each size.
  EXPECT_EQ(v4l2::offer_summary(r),
            "GREY, YUYV 640x480 @30; NV12 640x480 @12.5; and 1 format(s) tvp does not read (MJPG)");
  EXPECT_EQ(v4l2::rates_at(r, V4L2_PIX_FMT_GREY, 640, 480), "@30, 15");
  EXPECT_EQ(v4l2::rates_at(r, V4L2_PIX_FMT_GREY, 1280, 720), "");
}

}  // namespace
}  // namespace tvp::capture
