// Recording directories: writing and reading back frames bit-exactly (FFV1 and PNG), and
// refusing recordings whose frames and frames.csv disagree.

#include <filesystem>
#include <fstream>

#include <unistd.h>

#include <gtest/gtest.h>
#include <opencv2/core.hpp>

#include "tvp/recording/recording.hpp"

namespace tvp::recording {
namespace {

namespace fs = std::filesystem;

class TempDir {
 public:
  TempDir() {
    path_ = fs::temp_directory_path() /
            ("tvp-rec-test-" + std::string(::testing::UnitTest::GetInstance()->current_test_info()->name()) + "-" +
             std::to_string(::getpid()));
    fs::remove_all(path_);
    fs::create_directories(path_);
  }
  ~TempDir() { fs::remove_all(path_); }
  std::string sub(const std::string& name) const { return (path_ / name).string(); }

 private:
  fs::path path_;
};

constexpr int kW = 96, kH = 64;

std::vector<cv::Mat> make_frames(int n) {
  std::vector<cv::Mat> frames;
  cv::RNG rng(7);
  for (int i = 0; i < n; ++i) {
    cv::Mat m(kH, kW, CV_8UC1);
    rng.fill(m, cv::RNG::UNIFORM, 0, 256);  // worst case for a codec: pure noise
    frames.push_back(m);
  }
  return frames;
}

void write_recording(const std::string& dir, VideoFormat format, const std::vector<cv::Mat>& frames) {
  RecordingWriter w(dir, {format, kW, kH, 30.0});
  for (std::size_t i = 0; i < frames.size(); ++i) w.write_frame(frames[i], 1'000'000'000LL + 33'333'333LL * i);
  w.telemetry().write_attitude({990'000'000, 0.01, 0.02, 0.03});
  w.telemetry().write_height({995'000'000, 12.5});
  w.write_config("[target]\nbig_size_m = 3.0\n");
  w.close();
}

class RoundTrip : public ::testing::TestWithParam<VideoFormat> {};

TEST_P(RoundTrip, FramesAreBitExactAndRowsMatch) {
  TempDir d;
  if (GetParam() == VideoFormat::ffv1_mkv && !ffv1_round_trip_works(d.sub("")))
    GTEST_SKIP() << "this OpenCV build cannot write FFV1";
  const auto frames = make_frames(12);
  const std::string dir = d.sub("rec");
  write_recording(dir, GetParam(), frames);
  RecordingReader r(dir);
  EXPECT_EQ(r.frames().size(), 12u);
  EXPECT_EQ(r.telemetry().attitude.size(), 1u);
  EXPECT_EQ(r.telemetry().height.size(), 1u);
  EXPECT_FALSE(r.config_path().empty());
  EXPECT_FALSE(r.read_truth().has_value());
  cv::Mat g;
  FrameRow row;
  int n = 0;
  while (r.next(g, row)) {
    ASSERT_EQ(g.type(), CV_8UC1);
    EXPECT_EQ(row.index, n);
    EXPECT_EQ(cv::norm(g, frames[n], cv::NORM_INF), 0.0) << "frame " << n;
    ++n;
  }
  EXPECT_EQ(n, 12);
  EXPECT_FALSE(r.next(g, row));
}

INSTANTIATE_TEST_SUITE_P(Formats, RoundTrip, ::testing::Values(VideoFormat::ffv1_mkv, VideoFormat::png_sequence));

TEST(Recording, WriterRefusesAnExistingRecordingAndBackwardsTime) {
  TempDir d;
  const std::string dir = d.sub("rec");
  write_recording(dir, VideoFormat::png_sequence, make_frames(2));
  EXPECT_THROW(RecordingWriter(dir, {VideoFormat::png_sequence, kW, kH, 30.0}), CsvError);
  RecordingWriter w(d.sub("rec2"), {VideoFormat::png_sequence, kW, kH, 30.0});
  const auto f = make_frames(1);
  w.write_frame(f[0], 100);
  EXPECT_THROW(w.write_frame(f[0], 100), CsvError);
  EXPECT_THROW(w.write_frame(cv::Mat(10, 10, CV_8UC1), 200), CsvError);
}

TEST(Recording, ImageCountMustMatchFramesCsv) {
  TempDir d;
  const std::string dir = d.sub("rec");
  write_recording(dir, VideoFormat::png_sequence, make_frames(5));
  fs::remove(fs::path(dir) / "frames" / "000004.png");
  try {
    RecordingReader r(dir);
    ADD_FAILURE() << "no exception";
  } catch (const CsvError& e) {
    EXPECT_NE(std::string(e.what()).find("4 images"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("5 rows"), std::string::npos) << e.what();
  }
  fs::remove(fs::path(dir) / "frames" / "000002.png");
  try {
    RecordingReader r(dir);
    ADD_FAILURE() << "no exception";
  } catch (const CsvError& e) {
    EXPECT_NE(std::string(e.what()).find("000002.png"), std::string::npos) << e.what();
  }
}

TEST(Recording, TruncatedVideoIsAnErrorNamingTheFile) {
  TempDir d;
  if (!ffv1_round_trip_works(d.sub(""))) GTEST_SKIP() << "this OpenCV build cannot write FFV1";
  const std::string dir = d.sub("rec");
  write_recording(dir, VideoFormat::ffv1_mkv, make_frames(20));
  const fs::path video = fs::path(dir) / "video.mkv";
  fs::resize_file(video, fs::file_size(video) / 2);
  RecordingReader r(dir);
  cv::Mat g;
  FrameRow row;
  try {
    while (r.next(g, row)) {
    }
    ADD_FAILURE() << "no exception";
  } catch (const CsvError& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("video.mkv"), std::string::npos) << what;
    EXPECT_NE(what.find("truncated"), std::string::npos) << what;
    EXPECT_NE(what.find("20 rows"), std::string::npos) << what;
  }
}

TEST(Recording, VideoWithMoreFramesThanRowsIsAnError) {
  TempDir d;
  const std::string dir = d.sub("rec");
  write_recording(dir, VideoFormat::png_sequence, make_frames(3));
  // Make frames.csv one row short, but keep the image sequence valid: the image count
  // check at open catches it.
  std::ofstream(fs::path(dir) / "frames.csv") << "index,t_ns\n0,1\n1,2\n";
  EXPECT_THROW(RecordingReader r(dir), CsvError);
  if (!ffv1_round_trip_works(d.sub(""))) return;
  // A video's frame count is only known by decoding: the reader notices after the last row.
  const std::string vdir = d.sub("vrec");
  write_recording(vdir, VideoFormat::ffv1_mkv, make_frames(3));
  std::ofstream(fs::path(vdir) / "frames.csv") << "index,t_ns\n0,1\n1,2\n";
  RecordingReader r(vdir);
  cv::Mat g;
  FrameRow row;
  EXPECT_TRUE(r.next(g, row));
  EXPECT_TRUE(r.next(g, row));
  try {
    r.next(g, row);
    ADD_FAILURE() << "no exception";
  } catch (const CsvError& e) {
    EXPECT_NE(std::string(e.what()).find("more frames than the 2 rows"), std::string::npos) << e.what();
  }
}

TEST(Recording, MissingPiecesAreNamed) {
  TempDir d;
  EXPECT_THROW(RecordingReader(d.sub("nope")), CsvError);
  const std::string dir = d.sub("rec");
  write_recording(dir, VideoFormat::png_sequence, make_frames(1));
  fs::remove_all(fs::path(dir) / "frames");
  try {
    RecordingReader r(dir);
    ADD_FAILURE();
  } catch (const CsvError& e) {
    EXPECT_NE(std::string(e.what()).find("no video.mkv"), std::string::npos) << e.what();
  }
  fs::remove(fs::path(dir) / "telemetry.csv");
  try {
    RecordingReader r(dir);
    ADD_FAILURE();
  } catch (const CsvError& e) {
    EXPECT_NE(std::string(e.what()).find("telemetry.csv"), std::string::npos) << e.what();
  }
}

// A daemon recording carries what its run loop decided on: per frame the driver's sequence,
// the time it entered the pipeline and the frames the recorder had to drop before it; per
// telemetry sample the time it reached the pipeline. Read back exactly.
TEST(Recording, DaemonColumnsRoundTrip) {
  TempDir d;
  const auto frames = make_frames(3);
  RecordingWriterOptions o{VideoFormat::png_sequence, kW, kH, 30.0};
  o.utc_column = true;
  o.daemon_columns = true;
  {
    RecordingWriter w(d.sub("rec"), o);
    for (int i = 0; i < 3; ++i) {
      FrameRow row;
      row.t_ns = 1'000'000'000LL + 33'333'333LL * i;
      row.utc_ns = 1'717'236'000'000'000'000LL + 33'333'333LL * i;
      row.sequence = 40 + 2 * i;
      row.proc_ns = row.t_ns + 7'000'000 + i;
      row.unrecorded_before = i == 2 ? 1 : 0;
      w.write_frame(frames[static_cast<std::size_t>(i)], row);
    }
    const AttitudeSample a{990'000'000, 0.01, 0.02, 0.03};
    const HeightSample h{995'000'000, 12.5};
    w.telemetry().write(a.t_ns, &a, nullptr, 1'001'000'000);
    w.telemetry().write(h.t_ns, nullptr, &h, 1'002'000'000);
    w.write_config("[target]\nbig_size_m = 3.0\n");
    w.close();
  }
  RecordingReader r(d.sub("rec"));
  ASSERT_EQ(r.frames().size(), 3U);
  EXPECT_EQ(r.frames()[1].sequence, 42);
  EXPECT_EQ(r.frames()[1].proc_ns, 1'000'000'000LL + 33'333'333LL + 7'000'001);
  EXPECT_EQ(r.frames()[2].unrecorded_before, 1);
  EXPECT_EQ(r.frames()[0].utc_ns, 1'717'236'000'000'000'000LL);
  ASSERT_EQ(r.telemetry().attitude_rx_ns.size(), 1U);
  EXPECT_EQ(r.telemetry().attitude_rx_ns[0], 1'001'000'000);
  ASSERT_EQ(r.telemetry().height_rx_ns.size(), 1U);
  EXPECT_EQ(r.telemetry().height_rx_ns[0], 1'002'000'000);
}

// as_recorded() gives bit for bit what telemetry.csv reads back, so that a daemon feeding
// its pipeline these values and a replay of its recording compute with identical inputs.
TEST(Recording, AsRecordedIsWhatTheCsvReadsBack) {
  TempDir d;
  const std::string path = d.sub("t.csv");
  std::vector<AttitudeSample> att;
  std::vector<HeightSample> hgt;
  cv::RNG rng(3);
  {
    TelemetryCsvWriter w(path);
    for (int i = 0; i < 200; ++i) {
      const AttitudeSample a{i * 1000LL, rng.uniform(-3.14, 3.14), rng.uniform(-1.5, 1.5), rng.uniform(-3.14, 3.14)};
      const HeightSample h{i * 1000LL, rng.uniform(-50.0, 400.0)};
      att.push_back(as_recorded(a));
      hgt.push_back(as_recorded(h));
      w.write(a.t_ns, &a, &h);
    }
    w.close();
  }
  const TelemetryLog back = read_telemetry_csv(path);
  ASSERT_EQ(back.attitude.size(), att.size());
  for (std::size_t i = 0; i < att.size(); ++i) {
    EXPECT_EQ(back.attitude[i].roll_rad, att[i].roll_rad) << i;
    EXPECT_EQ(back.attitude[i].pitch_rad, att[i].pitch_rad) << i;
    EXPECT_EQ(back.attitude[i].yaw_rad, att[i].yaw_rad) << i;
    EXPECT_EQ(back.height[i].height_m, hgt[i].height_m) << i;
  }
  EXPECT_TRUE(back.attitude_rx_ns.empty());
}

}  // namespace
}  // namespace tvp::recording
