// Drives the tvp-capture CLI with a file source (the one source every machine has): the
// recording it writes is the input again (frames and times), its config.toml loads, and bad
// input gives one line, exit 1 and nothing written.
#include <gtest/gtest.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include <unistd.h>

#include <opencv2/core.hpp>

#include "tvp/config/config.hpp"
#include "tvp/recording/recording.hpp"

namespace {
namespace fs = std::filesystem;

struct CliResult {
  int rc;
  std::string out;  // stdout + stderr
};
CliResult run(const std::string& args) {
  const std::string cmd = std::string(TVP_CAPTURE_CLI) + " " + args + " 2>&1";
  CliResult r{-1, {}};
  FILE* p = ::popen(cmd.c_str(), "r");
  char buf[4096];
  while (p != nullptr && std::fgets(buf, sizeof buf, p) != nullptr) r.out += buf;
  const int status = p ? ::pclose(p) : -1;
  r.rc = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  return r;
}

class TvpCaptureCli : public ::testing::Test {
 protected:
  void SetUp() override {
    base_ = fs::temp_directory_path() / ("tvp_capture_cli_" + std::to_string(::getpid()));
    fs::remove_all(base_);
    fs::create_directories(base_);
    tvp::recording::RecordingWriterOptions o;
    o.format = tvp::recording::VideoFormat::png_sequence;
    o.width_px = 96;
    o.height_px = 64;
    tvp::recording::RecordingWriter w((base_ / "in").string(), o);
    cv::Mat m(64, 96, CV_8UC1);
    for (int i = 0; i < 20; ++i) {
      m.setTo(i * 10);
      m.at<std::uint8_t>(i, i) = 255;
      w.write_frame(m, 2'000'000'000 + i * 40'000'000LL);  // 25 Hz
    }
    w.close();
  }
  void TearDown() override { fs::remove_all(base_); }
  fs::path base_;
};

TEST_F(TvpCaptureCli, RecordsWhatTheSourceDeliveredAndMeasuresIt) {
  const fs::path out = base_ / "out";
  const CliResult r = run("--source file --device " + (base_ / "in").string() +
                    " --size 96x64 --set capture.file_pace=fast --seconds 30 --out " + out.string());
  ASSERT_EQ(r.rc, 0) << r.out;
  EXPECT_NE(r.out.find("frames: 20 in 0.76 s"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("rate: 25.000 Hz measured"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("jitter σ 0.000 ms"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("drops: 0 by the camera/driver"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("recorded: 20 frames"), std::string::npos) << r.out;
  tvp::recording::RecordingReader in((base_ / "in").string()), rec(out.string());
  ASSERT_EQ(rec.frames().size(), 20u);
  cv::Mat a, b;
  tvp::recording::FrameRow ra, rb;
  while (in.next(a, ra)) {
    ASSERT_TRUE(rec.next(b, rb));
    EXPECT_EQ(ra.t_ns, rb.t_ns);
    EXPECT_EQ(cv::norm(a, b, cv::NORM_INF), 0.0) << "frame " << ra.index;
  }
  // Its config.toml is a valid configuration of the same size and source.
  const tvp::config::Config cfg = tvp::config::load_file((out / "config.toml").string());
  EXPECT_EQ(cfg.camera.width_px, 96);
  EXPECT_EQ(cfg.capture.width_px, 96);
  EXPECT_EQ(cfg.capture.source, tvp::capture::SourceKind::file);
  EXPECT_TRUE(rec.telemetry().attitude.empty());
}

TEST_F(TvpCaptureCli, BadInputIsOneLineAndWritesNothing) {
  const fs::path out = base_ / "out";
  CliResult r = run("--source file --device " + (base_ / "missing").string() + " --seconds 1 --out " + out.string());
  EXPECT_EQ(r.rc, 1);
  EXPECT_EQ(std::count(r.out.begin(), r.out.end(), '\n'), 1) << r.out;
  EXPECT_EQ(r.out.rfind("tvp-capture: ", 0), 0u) << r.out;
  EXPECT_FALSE(fs::exists(out));
  for (const auto& e : fs::directory_iterator(base_)) EXPECT_EQ(e.path().filename().string().find(".out"), std::string::npos);

  r = run("--source file --device " + (base_ / "in").string() + " --size 96by64 --seconds 1");
  EXPECT_EQ(r.rc, 1);
  EXPECT_EQ(r.out, "tvp-capture: --size 96by64: expected WIDTHxHEIGHT, e.g. 1280x720\n");

  r = run("--source file --device " + (base_ / "in").string() + " --size 96x64 --set capture.buffers=2 --seconds 1");
  EXPECT_EQ(r.rc, 1);
  EXPECT_EQ(r.out, "tvp-capture: --set capture.buffers=2: [capture] buffers: expected an integer in [4, 32], got 2\n");

  // An existing recording is never overwritten.
  r = run("--source file --device " + (base_ / "in").string() + " --size 96x64 --seconds 1 --out " +
          (base_ / "in").string());
  EXPECT_EQ(r.rc, 1);
  EXPECT_NE(r.out.find("exists and is not empty"), std::string::npos) << r.out;
  EXPECT_EQ(tvp::recording::RecordingReader((base_ / "in").string()).frames().size(), 20u);

  r = run("--seconds 0");
  EXPECT_NE(r.rc, 0);
}

}  // namespace
