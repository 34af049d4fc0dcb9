// [capture]: keys, defaults, agreement with [camera], errors naming file, line and key.
#include "tvp/config/config.hpp"

#include <gtest/gtest.h>

namespace tvp::config {
namespace {

std::string error_of(const std::string& text, const std::vector<Override>& overrides = {}) {
  try {
    (void)load_string(text, "t.toml", "/etc/tvp", overrides);
  } catch (const ConfigError& e) {
    return e.what();
  }
  return "(no error)";
}

TEST(CaptureSection, ShippedFileAndDefaultsAgree) {
  const Config c = load_file(TVP_SOURCE_DIR "/config/tvpd.toml");
  const Config d = defaults();
  const capture::CaptureParams p;
  for (const auto* cap : {&c.capture, &d.capture}) {
    EXPECT_EQ(cap->source, p.source);
    EXPECT_EQ(cap->device, p.device);
    EXPECT_EQ(cap->pixel_format, p.pixel_format);
    EXPECT_EQ(cap->width_px, 1920);  // from [camera]
    EXPECT_EQ(cap->height_px, 1080);
    EXPECT_DOUBLE_EQ(cap->fps, p.fps);
    EXPECT_EQ(cap->exposure_us, p.exposure_us);
    EXPECT_EQ(cap->max_exposure_us, p.max_exposure_us);
    EXPECT_DOUBLE_EQ(cap->gain, p.gain);
    EXPECT_EQ(cap->buffers, p.buffers);
    EXPECT_EQ(cap->stall_timeout_ms, p.stall_timeout_ms);
    EXPECT_EQ(cap->readout_us, p.readout_us);
    EXPECT_EQ(cap->file_pace, p.file_pace);
  }
}

TEST(CaptureSection, KeysAreRead) {
  const Config c = load_string(R"(
[camera]
width_px = 1280
height_px = 720
[capture]
source = "file"
device = "flights/hover"
pixel_format = "grey"
fps = 12.5
exposure_us = 2000
max_exposure_us = 4000
gain = 8
buffers = 6
stall_timeout_ms = 800
readout_us = 15000
file_pace = "fast"
)",
                               "t.toml", "/etc/tvp");
  EXPECT_EQ(c.capture.source, capture::SourceKind::file);
  EXPECT_EQ(c.capture.device, "/etc/tvp/flights/hover");  // relative to the config file
  EXPECT_EQ(c.capture.pixel_format, capture::PixelFormat::grey);
  EXPECT_EQ(c.capture.width_px, 1280);  // from [camera]
  EXPECT_EQ(c.capture.height_px, 720);
  EXPECT_DOUBLE_EQ(c.capture.fps, 12.5);
  EXPECT_EQ(c.capture.exposure_us, 2000);
  EXPECT_EQ(c.capture.max_exposure_us, 4000);
  EXPECT_DOUBLE_EQ(c.capture.gain, 8.0);
  EXPECT_EQ(c.capture.buffers, 6);
  EXPECT_EQ(c.capture.stall_timeout_ms, 800);
  EXPECT_EQ(c.capture.readout_us, 15000);
  EXPECT_EQ(c.capture.file_pace, capture::FilePace::fast);
  // A V4L2 path stays as written.
  const Config v = load_string("[capture]\ndevice = \"/dev/v4l/by-id/usb-cam-video-index0\"\n", "t.toml", "/etc/tvp");
  EXPECT_EQ(v.capture.device, "/dev/v4l/by-id/usb-cam-video-index0");
  const Config o = load_string("", "t.toml", "", {Override::parse("capture.device=/dev/video2")});
  EXPECT_EQ(o.capture.device, "/dev/video2");
}

TEST(CaptureSection, SizeMustAgreeWithCamera) {
  EXPECT_EQ(load_string("[capture]\nwidth_px = 1920\nheight_px = 1080\n", "t.toml", "").capture.width_px, 1920);
  EXPECT_EQ(error_of("[camera]\nwidth_px = 1280\nheight_px = 720\n[capture]\nwidth_px = 1920\nheight_px = 1080\n"),
            "t.toml:5: [capture] width_px: 1920x1080 disagrees with [camera] 1280x720 (set both, or leave [capture] "
            "width_px/height_px at 0)");
}

TEST(CaptureSection, ErrorsNameFileLineAndKey) {
  EXPECT_EQ(error_of("[capture]\nsource = \"usb\"\n"),
            "t.toml:2: [capture] source: expected one of \"v4l2\" \"libcamera\" \"file\", got \"usb\"");
  EXPECT_EQ(error_of("[capture]\npixel_format = \"mjpeg\"\n").substr(0, 34), "t.toml:2: [capture] pixel_format: ");
  EXPECT_EQ(error_of("[capture]\nbuffers = 2\n"), "t.toml:2: [capture] buffers: expected an integer in [4, 32], got 2");
  EXPECT_EQ(error_of("[capture]\nexposure_us = 40000\nmax_exposure_us = 20000\n"),
            "t.toml:2: [capture] exposure_us: 40000 exceeds max_exposure_us 20000");
  EXPECT_EQ(error_of("[capture]\nfps = 30\nstall_timeout_ms = 50\n"),
            "t.toml:3: [capture] stall_timeout_ms: 50 ms is shorter than 3 frames at 30 Hz");
  // device is left at its default: the message points at the section (TomlSection::fail_param).
  EXPECT_EQ(error_of("[capture]\nsource = \"file\"\n"),
            "t.toml:1: [capture] device: a file source needs a recording directory or a video file");
  EXPECT_EQ(error_of("[capture]\nexposure = 5\n").rfind("t.toml:2: [capture] exposure: unknown key (known keys: source, ", 0),
            0u);
  EXPECT_EQ(error_of("", {Override::parse("capture.buffers=1")}),
            "--set capture.buffers=1: [capture] buffers: expected an integer in [4, 32], got 1");
}

}  // namespace
}  // namespace tvp::config
