// CaptureParams::validate(): each inconsistency names the key at fault.
#include "tvp/capture/params.hpp"

#include <gtest/gtest.h>

namespace tvp::capture {
namespace {

std::string problem(const CaptureParams& p) {
  try {
    validate(p);
  } catch (const tvp::ParamError& e) {
    return e.key() + ": " + e.message();
  }
  return "ok";
}

TEST(CaptureParams, DefaultsAreValid) {
  EXPECT_EQ(problem(CaptureParams{}), "ok");
  EXPECT_EQ(CaptureParams{}.device_or_default(), "/dev/video0");
  CaptureParams lc;
  lc.source = SourceKind::libcamera;
  EXPECT_EQ(lc.device_or_default(), "0");
  EXPECT_TRUE(CaptureParams{}.exposure_auto());
  EXPECT_TRUE(CaptureParams{}.gain_auto());
}

TEST(CaptureParams, EachProblemNamesItsKey) {
  auto with = [](auto change) {
    CaptureParams p;
    change(p);
    return problem(p);
  };
  EXPECT_EQ(with([](CaptureParams& p) { p.source = SourceKind::file; }),
            "device: a file source needs a recording directory or a video file");
  EXPECT_EQ(with([](CaptureParams& p) {
              p.source = SourceKind::file;
              p.device = "rec";
              p.pixel_format = PixelFormat::yuyv;
            }).substr(0, 13),
            "pixel_format:");
  EXPECT_EQ(with([](CaptureParams& p) { p.width_px = 640; }).substr(0, 10), "height_px:");
  EXPECT_EQ(with([](CaptureParams& p) {
              p.width_px = 641;
              p.height_px = 480;
              p.pixel_format = PixelFormat::yuyv;
            }),
            "width_px: chroma-subsampled formats need an even width, got 641");
  EXPECT_EQ(with([](CaptureParams& p) { p.fps = -1; }).substr(0, 4), "fps:");
  EXPECT_EQ(with([](CaptureParams& p) { p.fps = 3000; }).substr(0, 4), "fps:");
  EXPECT_EQ(with([](CaptureParams& p) {
              p.exposure_us = 40000;
              p.max_exposure_us = 20000;
            }),
            "exposure_us: 40000 exceeds max_exposure_us 20000");
  EXPECT_EQ(with([](CaptureParams& p) { p.exposure_us = 40000; }),
            "exposure_us: 40000 µs is longer than one frame at 30 Hz (33333 µs)");
  EXPECT_EQ(with([](CaptureParams& p) { p.gain = -2; }).substr(0, 5), "gain:");
  EXPECT_EQ(with([](CaptureParams& p) { p.buffers = 2; }).substr(0, 8), "buffers:");
  EXPECT_EQ(with([](CaptureParams& p) { p.buffers = 64; }).substr(0, 8), "buffers:");
  EXPECT_EQ(with([](CaptureParams& p) { p.stall_timeout_ms = 50; }),
            "stall_timeout_ms: 50 ms is shorter than 3 frames at 30 Hz");
  EXPECT_EQ(with([](CaptureParams& p) { p.readout_us = 40000; }).substr(0, 11), "readout_us:");
  // fps = 0 (the device's rate): no frame-interval checks are possible.
  EXPECT_EQ(with([](CaptureParams& p) {
              p.fps = 0;
              p.exposure_us = 100000;
              p.stall_timeout_ms = 10;
            }),
            "ok");
}

TEST(CaptureParams, NamesRoundTrip) {
  for (SourceKind k : {SourceKind::v4l2, SourceKind::libcamera, SourceKind::file})
    EXPECT_EQ(source_kind_from_string(to_string(k)), k);
  EXPECT_FALSE(source_kind_from_string("usb").has_value());
  EXPECT_EQ(file_pace_from_string("fast"), FilePace::fast);
  EXPECT_EQ(file_pace_from_string("realtime"), FilePace::realtime);
  EXPECT_FALSE(file_pace_from_string("slow").has_value());
}

}  // namespace
}  // namespace tvp::capture
