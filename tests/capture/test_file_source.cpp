// The file backend: a recording read through the capture interface, fast (every frame) and
// paced at the recorded rate (newest wins), with its errors.
#include "tvp/capture/file.hpp"

#include <filesystem>
#include <string>
#include <thread>
#include <vector>

#include <unistd.h>

#include <gtest/gtest.h>
#include <opencv2/core.hpp>

#include "capture_error.hpp"
#include "tvp/recording/recording.hpp"

namespace tvp::capture {
namespace {

namespace fs = std::filesystem;
using namespace std::chrono_literals;

constexpr int kW = 64, kH = 48, kFrames = 12;
constexpr std::int64_t kT0 = 5'000'000'000, kDt = 33'333'333;

std::uint8_t pixel(int frame, int u, int v) { return static_cast<std::uint8_t>(frame * 17 + u * 3 + v * 5); }

class FileSource : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("tvp_capture_file_" + std::to_string(::getpid()));
    fs::remove_all(dir_);
    recording::RecordingWriterOptions o;
    o.format = recording::VideoFormat::png_sequence;
    o.width_px = kW;
    o.height_px = kH;
    recording::RecordingWriter w(dir_.string(), o);
    cv::Mat m(kH, kW, CV_8UC1);
    for (int i = 0; i < kFrames; ++i) {
      for (int v = 0; v < kH; ++v)
        for (int u = 0; u < kW; ++u) m.at<std::uint8_t>(v, u) = pixel(i, u, v);
      w.write_frame(m, kT0 + i * kDt);
    }
    w.close();
  }
  void TearDown() override { fs::remove_all(dir_); }

  CaptureParams params(FilePace pace) const {
    CaptureParams p;
    p.source = SourceKind::file;
    p.device = dir_.string();
    p.file_pace = pace;
    return p;
  }
  static std::string error_of(const CaptureParams& p) {
    return testing::capture_error_of([&] { file::open(p, Logger([](auto, auto, auto) {})); });
  }

  fs::path dir_;
};

bool frame_matches(const Frame& f, int index) {
  const LumaView& v = f.luma();
  if (v.width_px != kW || v.height_px != kH) return false;
  for (int r = 0; r < kH; ++r)
    for (int c = 0; c < kW; ++c)
      if (v.row(r)[c] != pixel(index, c, r)) return false;
  return true;
}

TEST_F(FileSource, FastDeliversEveryFrameWithItsRecordedTime) {
  auto source = file::open(params(FilePace::fast), Logger([](auto, auto, auto) {}));
  EXPECT_EQ(source->info().width_px, kW);
  EXPECT_EQ(source->info().height_px, kH);
  EXPECT_NEAR(source->info().fps, 30.0, 0.01);
  Frame f;
  int n = 0;
  Status s;
  while ((s = source->next(f, 1s)) == Status::ok) {
    EXPECT_EQ(f.t_ns(), kT0 + n * kDt);
    EXPECT_EQ(f.sequence(), static_cast<std::uint32_t>(n));
    EXPECT_EQ(f.dropped_before(), 0u);
    EXPECT_TRUE(frame_matches(f, n)) << "frame " << n;
    ++n;
  }
  EXPECT_EQ(s, Status::end_of_stream);
  EXPECT_EQ(n, kFrames);
  // A consumer may hold several frames (replay keeps one while it reads the next).
  EXPECT_GE(source->info().max_held, 2);
}

TEST_F(FileSource, RealtimeIsPacedAtTheRecordedIntervalsAndTheNewestWins) {
  const std::int64_t opened_ns = monotonic_now_ns();
  auto source = file::open(params(FilePace::realtime), Logger([](auto, auto, auto) {}));
  Frame f;
  int delivered = 0;
  std::uint64_t dropped = 0;
  std::int64_t last = -1;
  Status s;
  while ((s = source->next(f, 2s)) == Status::ok) {
    const std::int64_t now = monotonic_now_ns();
    const int index = static_cast<int>(f.sequence());
    // Never before its recorded offset from the first frame.
    EXPECT_GE(now - opened_ns, index * kDt) << "frame " << index;
    EXPECT_GT(index, last);
    EXPECT_TRUE(frame_matches(f, index));
    dropped += f.dropped_before();
    last = index;
    ++delivered;
    if (delivered == 2) std::this_thread::sleep_for(150ms);  // a slow consumer, once
  }
  EXPECT_EQ(s, Status::end_of_stream);
  EXPECT_EQ(last, kFrames - 1);
  EXPECT_GT(dropped, 0u) << "150 ms asleep spans ~4 frames at 30 Hz";
  EXPECT_EQ(static_cast<std::uint64_t>(delivered) + dropped, static_cast<std::uint64_t>(kFrames));
}

TEST_F(FileSource, ErrorsNameTheFileOrTheKey) {
  CaptureParams p = params(FilePace::fast);
  p.width_px = 1280;
  p.height_px = 720;
  EXPECT_EQ(error_of(p), "width_px: " + dir_.string() + " holds 64x48 frames; [capture] asks for 1280x720");
  p = params(FilePace::fast);
  p.device = (dir_ / "missing").string();
  EXPECT_NE(error_of(p).find(p.device), std::string::npos) << error_of(p);
  p = params(FilePace::fast);
  p.device = (dir_ / "frames").string();  // an image sequence without frames.csv
  p.fps = 0;
  EXPECT_EQ(error_of(p).rfind("fps: ", 0), 0u) << error_of(p);
  p.fps = 10;
  auto source = file::open(p, Logger([](auto, auto, auto) {}));
  Frame f;
  ASSERT_EQ(source->next(f, 1s), Status::ok);
  ASSERT_EQ(source->next(f, 1s), Status::ok);
  EXPECT_EQ(f.t_ns(), 100'000'000);  // index / fps
  p = params(FilePace::fast);
  p.pixel_format = PixelFormat::nv12;
  EXPECT_EQ(error_of(p).rfind("capture: pixel_format: a file source delivers grey frames", 0), 0u) << error_of(p);
}

TEST_F(FileSource, ATruncatedRecordingFailsWithTheReason) {
  fs::remove(dir_ / "frames" / "000011.png");
  // RecordingReader checks the image count against frames.csv on open.
  const std::string e = error_of(params(FilePace::fast));
  EXPECT_NE(e.find("11 images"), std::string::npos) << e;
}

}  // namespace
}  // namespace tvp::capture
