// The recorder on a disk that fills (a small tmpfs, needs root; skipped otherwise):
// recording stops, positioning does not, and what was written replays.
#include <fcntl.h>
#include <sys/mount.h>
#include <unistd.h>

#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <random>
#include <string>
#include <thread>

#include <gtest/gtest.h>
#include <opencv2/core.hpp>

#include "recorder.hpp"
#include "tvp/daemon/log.hpp"
#include "tvp/recording/recording.hpp"

namespace tvp::daemon {
namespace {

namespace fs = std::filesystem;
using namespace std::chrono_literals;

class SmallDisk : public ::testing::Test {
 protected:
  void SetUp() override {
    char tmpl[] = "/tmp/tvp-recorder-disk-XXXXXX";
    ASSERT_NE(::mkdtemp(tmpl), nullptr);
    dir_ = tmpl;
    // 8 MB: room for a handful of 640×480 noise frames stored whole.
    mounted_ = ::mount("tmpfs", dir_.c_str(), "tmpfs", 0, "size=8m") == 0;
  }
  void TearDown() override {
    if (mounted_) ::umount2(dir_.c_str(), MNT_DETACH);
    std::error_code ec;
    fs::remove_all(dir_, ec);
  }
  std::string dir_;
  bool mounted_ = false;
};

TEST_F(SmallDisk, AFullDiskStopsRecordingNeverPositioningAndWhatWasWrittenReplays) {
  if (!mounted_) GTEST_SKIP() << "cannot mount a tmpfs here (needs root): the full-disk case is not exercised";
  constexpr int kWidth = 640, kHeight = 480, kFrames = 90;
  Recorder::Setup setup;
  setup.params.enabled = true;
  setup.params.directory = dir_;
  setup.params.min_free_mb = 3.0;
  setup.width_px = kWidth;
  setup.height_px = kHeight;
  setup.fps = 30.0;
  setup.effective_toml = "# test\n";
  LoggingParams levels;
  levels.level = LogLevel::error;
  const int devnull = ::open("/dev/null", O_WRONLY | O_CLOEXEC);
  ASSERT_GE(devnull, 0);
  RecorderStatus final_status;
  {
    Log log(levels, devnull);
    Recorder rec(setup, log);
    std::mt19937 rng(7);
    cv::Mat grey(kHeight, kWidth, CV_8UC1);
    for (int i = 0; i < kFrames; ++i) {
      // Noise: nothing to compress, every frame whole (search region = the frame).
      for (int y = 0; y < kHeight; ++y) {
        auto* row = grey.ptr<std::uint8_t>(y);
        for (int x = 0; x < kWidth; ++x) row[x] = static_cast<std::uint8_t>(rng());
      }
      recording::FrameRow row;
      row.index = i;
      row.t_ns = 1'000'000'000LL + i * 33'333'333LL;
      Fix fix;
      fix.t_ns = row.t_ns;
      fix.valid = true;
      fix.status = FixStatus::ok;
      rec.frame(grey, row, fix, cv::Rect(0, 0, kWidth, kHeight));
      std::this_thread::sleep_for(25ms);  // the free-space check runs once a second
    }
    std::this_thread::sleep_for(300ms);
    final_status = rec.status();
    rec.stop();
  }
  ::close(devnull);
  EXPECT_FALSE(final_status.recording) << "recording must stop on a full disk";
  EXPECT_FALSE(final_status.problem.empty());
  EXPECT_GT(final_status.frames_recorded, 0u);
  EXPECT_GT(final_status.frames_not_recorded + final_status.frames_dropped, 0u);
  EXPECT_LT(final_status.frames_recorded, static_cast<std::uint64_t>(kFrames));
  // Every part written replays: frames.csv and the frames agree.
  int parts = 0;
  for (const auto& session : fs::directory_iterator(dir_)) {
    if (!session.is_directory()) continue;
    for (const auto& part : fs::directory_iterator(session.path())) {
      if (!part.is_directory() || !fs::exists(part.path() / "frames.csv")) continue;
      ++parts;
      recording::RecordingReader reader(part.path().string());
      cv::Mat g;
      recording::FrameRow r;
      int n = 0;
      while (reader.next(g, r)) ++n;
      EXPECT_EQ(n, static_cast<int>(reader.frames().size())) << part.path();
      EXPECT_GT(n, 0) << part.path();
    }
  }
  EXPECT_GE(parts, 1);
}

}  // namespace
}  // namespace tvp::daemon
