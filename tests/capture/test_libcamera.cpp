// The libcamera backend without a camera (Debian's kernel has no vimc, so no virtual camera
// exists here): the camera manager starts, and asking for a camera that is not there gives
// one clear line. With a real camera attached (a bench, src/capture/README.md) the no-camera
// expectations are skipped, not failed.
#include "tvp/capture/libcamera.hpp"

#include <gtest/gtest.h>

#include "capture_error.hpp"

namespace tvp::capture {
namespace {

std::string open_error(const CaptureParams& p) {
  return testing::capture_error_of([&] { libcamera::open(p, Logger([](auto, auto, auto) {})); });
}

TEST(Libcamera, CameraManagerStartsAndListsCameras) {
  const auto cameras = libcamera::list_cameras(Logger([](auto, auto, auto) {}));
  for (const auto& c : cameras) EXPECT_FALSE(c.id.empty());
  EXPECT_EQ(libcamera::version().rfind("v0.", 0), 0u) << libcamera::version();
  // A second list after the first manager is gone works (one manager at a time).
  EXPECT_EQ(libcamera::list_cameras(Logger([](auto, auto, auto) {})).size(), cameras.size());
}

TEST(Libcamera, NoCameraIsOneClearError) {
  if (!libcamera::list_cameras(Logger([](auto, auto, auto) {})).empty()) GTEST_SKIP() << "a camera is attached";
  CaptureParams p;
  p.source = SourceKind::libcamera;
  const std::string e = open_error(p);
  std::string want = "libcamera: ";
  want += libcamera::version();
  want += " found no camera";
  EXPECT_EQ(e.rfind(want, 0), 0u) << e;
}

TEST(Libcamera, AnUnknownCameraIsNamedWithTheOnesFound) {
  CaptureParams p;
  p.source = SourceKind::libcamera;
  p.device = "/base/i2c@ffff/nonexistent@10";
  const std::string e = open_error(p);
  const bool none = e.find("found no camera") != std::string::npos;
  const bool named = e.find("no camera \"/base/i2c@ffff/nonexistent@10\" (found: ") != std::string::npos;
  EXPECT_TRUE(none || named) << e;
  CaptureParams by_index;  // (a fresh object: GCC 12 -Wrestrict misfires on re-assigning p.device)
  by_index.source = SourceKind::libcamera;
  by_index.device = "7";
  const std::string e7 = open_error(by_index);
  EXPECT_TRUE(e7.find("found no camera") != std::string::npos || e7.find("no camera 7 (") != std::string::npos) << e7;
}

TEST(Libcamera, InvalidParametersAreCaughtBeforeTheCameraManager) {
  CaptureParams p;
  p.source = SourceKind::libcamera;
  p.exposure_us = 50000;  // longer than a frame at 30 Hz
  EXPECT_EQ(open_error(p).rfind("capture: exposure_us: ", 0), 0u) << open_error(p);
}

}  // namespace
}  // namespace tvp::capture
