// Recording modes (issue 13): round trips of every mode (lossless ones bit-exact, lossy
// ones within a stated error), the region file's reconstruction, decode threading (in
// order, identical to the single-threaded decode), bad and truncated files (one clear
// line), encoder selection, [recording] parameters, and the writer's steady state.

#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <functional>
#include <set>

#include <gtest/gtest.h>
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

#include "alloc_counter.hpp"
#include "tvp/config/config.hpp"
#include "tvp/recording/params.hpp"
#include "tvp/recording/recording.hpp"
#include "tvp/recording/regions.hpp"

namespace tvp::recording {
namespace {

namespace fs = std::filesystem;

class TempDir {
 public:
  TempDir() {
    path_ = fs::temp_directory_path() /
            ("tvp-modes-test-" + std::string(::testing::UnitTest::GetInstance()->current_test_info()->name()) + "-" +
             std::to_string(::getpid()));
    fs::remove_all(path_);
    fs::create_directories(path_);
  }
  ~TempDir() { fs::remove_all(path_); }
  std::string sub(const std::string& name) const { return (path_ / name).string(); }

 private:
  fs::path path_;
};

constexpr int kW = 320, kH = 240;

/// Camera-like frames: a smooth scene moving 3 px per frame, a dark square, σ 2 DN noise.
std::vector<cv::Mat> scene_frames(int n, int w = kW, int h = kH) {
  cv::RNG rng(11);
  cv::Mat big(h + 64, w + 3 * n + 64, CV_32F);
  rng.fill(big, cv::RNG::NORMAL, 0, 1);
  cv::GaussianBlur(big, big, cv::Size(0, 0), 6.0);
  cv::normalize(big, big, 60, 200, cv::NORM_MINMAX);
  std::vector<cv::Mat> out;
  for (int i = 0; i < n; ++i) {
    cv::Mat f;
    big(cv::Rect(3 * i, 16, w, h)).convertTo(f, CV_8U);
    cv::rectangle(f, cv::Rect(w / 3 + i, h / 3, 40, 40), cv::Scalar(20), cv::FILLED);
    cv::Mat noise(h, w, CV_16S);
    rng.fill(noise, cv::RNG::NORMAL, 0, 2);
    cv::Mat g16;
    f.convertTo(g16, CV_16S);
    g16 += noise;
    g16.convertTo(f, CV_8U);
    out.push_back(f);
  }
  return out;
}

std::int64_t t_of(std::size_t i) { return 1'000'000'000LL + 33'333'333LL * static_cast<std::int64_t>(i); }

void write_recording(const std::string& dir, RecordingMode mode, const std::vector<cv::Mat>& frames,
                     const EncoderOptions& enc = {}, const std::vector<cv::Rect>& regions = {}) {
  RecordingWriter w(dir, {mode, frames[0].cols, frames[0].rows, 30.0, enc});
  for (std::size_t i = 0; i < frames.size(); ++i)
    w.write_frame(frames[i], t_of(i), regions.empty() ? cv::Rect() : regions[i]);
  w.telemetry().write_attitude({990'000'000, 0.01, 0.02, 0.03});
  w.write_config("[target]\nbig_size_m = 3.0\n");
  w.close();
}

std::vector<cv::Mat> read_all(const std::string& dir, const FrameReadOptions& o = {}) {
  RecordingReader r(dir, o);
  std::vector<cv::Mat> out;
  cv::Mat g;
  FrameRow row;
  while (r.next(g, row)) {
    EXPECT_EQ(row.index, static_cast<std::int64_t>(out.size()));
    out.push_back(g.clone());
  }
  return out;
}

double psnr_db(const cv::Mat& a, const cv::Mat& b) { return cv::PSNR(a, b); }

std::string error_of(const std::function<void()>& f) {
  try {
    f();
  } catch (const CsvError& e) {
    return e.what();
  }
  return "(no error)";
}

// ------------------------------------------------------------------ round trips
TEST(Modes, LosslessModesAreBitExact) {
  TempDir d;
  const auto frames = scene_frames(15);
  for (RecordingMode m : {RecordingMode::ffv1_mkv, RecordingMode::png_sequence, RecordingMode::regions}) {
    const std::string dir = d.sub(to_string(m));
    // Region mode with the whole frame as the region is every frame in full.
    const std::vector<cv::Rect> whole(frames.size(), cv::Rect(0, 0, kW, kH));
    write_recording(dir, m, frames, {}, whole);
    const auto back = read_all(dir);
    ASSERT_EQ(back.size(), frames.size()) << to_string(m);
    for (std::size_t i = 0; i < frames.size(); ++i)
      EXPECT_EQ(cv::norm(back[i], frames[i], cv::NORM_INF), 0.0) << to_string(m) << " frame " << i;
  }
}

// Lossy: at 4 Mbit/s for 320×240 (≈ 1.3 bit/pixel, more than the 0.13 bit/pixel of 8 Mbit/s at
// 1080p30) the frames must come back with PSNR ≥ 38 dB and no pixel off by more than 40 DN.
TEST(Modes, LossyModesAreCloseAndKeepTheFrameCount) {
  TempDir d;
  const auto frames = scene_frames(40);
  for (RecordingMode m : {RecordingMode::h264_mkv, RecordingMode::h265_mkv}) {
    EncoderOptions enc;
    enc.bitrate_kbps = 4000;
    enc.encoder = "software";
    const std::string dir = d.sub(to_string(m));
    write_recording(dir, m, frames, enc);
    const auto back = read_all(dir);
    ASSERT_EQ(back.size(), frames.size()) << to_string(m);
    for (std::size_t i = 0; i < frames.size(); ++i) {
      EXPECT_GE(psnr_db(back[i], frames[i]), 38.0) << to_string(m) << " frame " << i;
      EXPECT_LE(cv::norm(back[i], frames[i], cv::NORM_INF), 40.0) << to_string(m) << " frame " << i;
    }
  }
}

// ------------------------------------------------------------------ region file
TEST(Regions, ReplayRebuildsEachFrameOnTheCanvas) {
  TempDir d;
  const auto frames = scene_frames(8);
  EncoderOptions enc;
  enc.region_margin = 0.0;          // store exactly the given rectangles
  enc.keyframe_interval_s = 4.0 / 30.0;  // a full frame at 0 and 4
  std::vector<cv::Rect> regions = {cv::Rect(), cv::Rect(10, 20, 30, 40), cv::Rect(),         cv::Rect(100, 50, 64, 64),
                                   cv::Rect(5, 5, 5, 5), cv::Rect(300, 200, 100, 100), cv::Rect(0, 0, kW, kH), cv::Rect()};
  const std::string dir = d.sub("rec");
  write_recording(dir, RecordingMode::regions, frames, enc, regions);
  const auto back = read_all(dir);
  ASSERT_EQ(back.size(), frames.size());
  // The canvas rule: start from the last full frame, paste every stored rectangle.
  cv::Mat canvas;
  const auto index = read_region_index(dir + "/regions.tvpr");
  ASSERT_EQ(index.size(), frames.size());
  for (std::size_t i = 0; i < frames.size(); ++i) {
    if (i == 0) canvas = frames[0].clone();
    const cv::Rect r = index[i].rect;
    if (!r.empty()) frames[i](r).copyTo(canvas(r));
    EXPECT_EQ(cv::norm(back[i], canvas, cv::NORM_INF), 0.0) << "frame " << i;
  }
  EXPECT_TRUE(index[0].full);
  EXPECT_TRUE(index[4].full);  // keyframe interval
  EXPECT_TRUE(index[6].full);  // the region was the whole frame
  EXPECT_FALSE(index[7].full);
  EXPECT_TRUE(index[2].rect.empty());
  EXPECT_EQ(index[5].rect, cv::Rect(300, 200, 20, 40));  // clipped to the frame
  EXPECT_EQ(index[1].rect, regions[1]);
}

TEST(Regions, MarginGrowsByTheLargerSideAndClips) {
  EXPECT_EQ(grow_region(cv::Rect(100, 100, 20, 10), 1.0, 1920, 1080), cv::Rect(80, 80, 60, 50));
  EXPECT_EQ(grow_region(cv::Rect(0, 0, 20, 10), 0.5, 1920, 1080), cv::Rect(0, 0, 30, 20));
  EXPECT_TRUE(grow_region(cv::Rect(), 1.0, 1920, 1080).empty());
  EXPECT_TRUE(grow_region(cv::Rect(2000, 0, 5, 5), 1.0, 1920, 1080).empty());
}

TEST(Regions, WriterDoesNotAllocatePerFrame) {
  TempDir d;
  const auto frames = scene_frames(4);
  RecordingWriter w(d.sub("rec"), {RecordingMode::regions, kW, kH, 30.0});
  w.write_frame(frames[0], t_of(0), cv::Rect(10, 10, 40, 40));
  w.write_frame(frames[1], t_of(1), cv::Rect(12, 10, 40, 40));
  const long before = tvp_test_allocation_count();
  for (int i = 2; i < 200; ++i) w.write_frame(frames[i % 4], t_of(static_cast<std::size_t>(i)), cv::Rect(10 + i % 7, 10, 44, 40));
  EXPECT_EQ(tvp_test_allocation_count() - before, 0);
  EXPECT_EQ(w.stats().frames, 200);
  EXPECT_GT(w.stats().bytes, 0);
  EXPECT_GE(w.stats().keyframes, 7);  // 200 frames, one full frame a second at 30 fps
  w.close();
}

// The lossless and lossy libav writers: no C++ heap allocation per frame in our code (libav's
// own packet buffers come from av_malloc, which this counter does not see; FFmpeg reuses
// them from its pools).
TEST(Modes, LibavWritersDoNotAllocatePerFrame) {
  TempDir d;
  const auto frames = scene_frames(4);
  for (RecordingMode m : {RecordingMode::ffv1_mkv, RecordingMode::h264_mkv}) {
    EncoderOptions enc;
    enc.encoder = "software";
    RecordingWriter w(d.sub(to_string(m)), {m, kW, kH, 30.0, enc});
    w.write_frame(frames[0], t_of(0));
    w.write_frame(frames[1], t_of(1));
    const long before = tvp_test_allocation_count();
    for (int i = 2; i < 60; ++i) w.write_frame(frames[i % 4], t_of(static_cast<std::size_t>(i)));
    EXPECT_EQ(tvp_test_allocation_count() - before, 0) << to_string(m);
    w.close();
  }
}

// ------------------------------------------------------------------ decode threading
TEST(Decoding, ThreadedDecodeIsInOrderAndIdenticalToSingleThreaded) {
  TempDir d;
  const auto frames = scene_frames(48);
  for (RecordingMode m : {RecordingMode::ffv1_mkv, RecordingMode::h264_mkv, RecordingMode::regions}) {
    EncoderOptions enc;
    enc.encoder = "software";
    const std::string dir = d.sub(to_string(m));
    std::vector<cv::Rect> regions;
    for (int i = 0; i < 48; ++i) regions.push_back(cv::Rect(i * 3, i * 2, 60, 50));
    write_recording(dir, m, frames, enc, regions);
    const auto single = read_all(dir, {0, 1});
    ASSERT_EQ(single.size(), frames.size());
    for (const FrameReadOptions o : {FrameReadOptions{4, 2}, FrameReadOptions{2, 0}, FrameReadOptions{0, 4}}) {
      const auto threaded = read_all(dir, o);
      ASSERT_EQ(threaded.size(), single.size()) << to_string(m);
      for (std::size_t i = 0; i < single.size(); ++i)
        ASSERT_EQ(cv::norm(threaded[i], single[i], cv::NORM_INF), 0.0)
            << to_string(m) << " frame " << i << " prefetch " << o.prefetch_frames << " threads " << o.decoder_threads;
    }
  }
}

TEST(Decoding, PrefetchingSourceDoesNotShareBuffersWithTheConsumer) {
  TempDir d;
  const auto frames = scene_frames(10);
  const std::string dir = d.sub("rec");
  write_recording(dir, RecordingMode::ffv1_mkv, frames);
  RecordingReader r(dir, {3, 1});
  cv::Mat g, kept;
  FrameRow row;
  ASSERT_TRUE(r.next(g, row));
  kept = g;  // shares g's buffer: the decode thread must never write into it
  const cv::Mat snapshot = kept.clone();
  while (r.next(g, row)) {
  }
  EXPECT_EQ(cv::norm(kept, snapshot, cv::NORM_INF), 0.0);
  EXPECT_EQ(cv::norm(kept, frames[0], cv::NORM_INF), 0.0);
}

// ------------------------------------------------------------------ bad files
TEST(BadFiles, TruncatedFilesGiveOneLineNamingTheFile) {
  TempDir d;
  const auto frames = scene_frames(30);
  for (RecordingMode m : {RecordingMode::ffv1_mkv, RecordingMode::h264_mkv, RecordingMode::regions}) {
    EncoderOptions enc;
    enc.encoder = "software";
    const std::string dir = d.sub(to_string(m));
    write_recording(dir, m, frames, enc);
    const fs::path file = fs::path(dir) / frames_file_name(m);
    fs::resize_file(file, fs::file_size(file) * 2 / 3);
    const std::string what = error_of([&] { read_all(dir); });
    EXPECT_NE(what.find(file.filename().string()), std::string::npos) << to_string(m) << ": " << what;
    EXPECT_EQ(what.find('\n'), std::string::npos) << what;
    EXPECT_TRUE(what.find("truncated") != std::string::npos || what.find("damaged") != std::string::npos)
        << to_string(m) << ": " << what;
  }
}

TEST(BadFiles, CorruptRegionPayloadIsDetected) {
  TempDir d;
  const auto frames = scene_frames(5);
  const std::string dir = d.sub("rec");
  write_recording(dir, RecordingMode::regions, frames, {}, std::vector<cv::Rect>(5, cv::Rect(0, 0, kW, kH)));
  const std::string path = dir + "/regions.tvpr";
  const auto index = read_region_index(path);
  // Flip a byte in the middle of the third record's payload.
  std::size_t at = kRegionFileHeaderBytes;
  for (int i = 0; i < 2; ++i) at += kRegionRecordHeaderBytes + index[static_cast<std::size_t>(i)].payload_bytes;
  at += kRegionRecordHeaderBytes + index[2].payload_bytes / 2;
  std::fstream f(path, std::ios::in | std::ios::out | std::ios::binary);
  f.seekg(static_cast<std::streamoff>(at));
  char c = 0;
  f.read(&c, 1);
  c = static_cast<char>(c ^ 0x5A);
  f.seekp(static_cast<std::streamoff>(at));
  f.write(&c, 1);
  f.close();
  const std::string what = error_of([&] { read_all(dir); });
  EXPECT_NE(what.find("regions.tvpr: frame 2"), std::string::npos) << what;
}

TEST(BadFiles, NotAVideoSaysSo) {
  TempDir d;
  const std::string p = d.sub("video.mkv");
  std::ofstream(p) << "this is not a video\n";
  const std::string what = error_of([&] { FrameSource::open(p); });
  EXPECT_NE(what.find(p), std::string::npos) << what;
  EXPECT_NE(what.find("cannot read this video"), std::string::npos) << what;
  const std::string r = d.sub("x.tvpr");
  std::ofstream(r) << "TVPREGN2 and then some more bytes to fill a header.";
  EXPECT_NE(error_of([&] { FrameSource::open(r); }).find("bad magic"), std::string::npos);
}

TEST(BadFiles, WriterNeverOverwritesFramesOfAnotherRecording) {
  TempDir d;
  const std::string dir = d.sub("rec");
  fs::create_directories(dir);
  std::ofstream(dir + "/video.mkv") << "someone's video";
  EXPECT_NE(error_of([&] { RecordingWriter w(dir, {RecordingMode::regions, kW, kH}); }).find("already holds video.mkv"),
            std::string::npos);
  EXPECT_EQ(std::ifstream(dir + "/video.mkv").get(), 's');
}

TEST(BadFiles, BothVideoAndRegionsIsAnError) {
  TempDir d;
  const auto frames = scene_frames(2);
  const std::string dir = d.sub("rec");
  write_recording(dir, RecordingMode::ffv1_mkv, frames);
  std::ofstream(dir + "/regions.tvpr") << "x";
  EXPECT_NE(error_of([&] { RecordingReader r(dir); }).find("both video.mkv and regions.tvpr"), std::string::npos);
}

// ------------------------------------------------------------------ encoder selection
TEST(EncoderSelection, AutoPrefersHardwareThatOpens) {
  const auto only = [](std::set<std::string> ok) { return [ok](const std::string& n) { return ok.count(n) > 0; }; };
  EXPECT_EQ(select_encoder(RecordingMode::h264_mkv, "auto", 1920, 1080, only({"h264_v4l2m2m", "libx264"})).name,
            "h264_v4l2m2m");
  EXPECT_TRUE(select_encoder(RecordingMode::h264_mkv, "auto", 1920, 1080, only({"h264_v4l2m2m", "libx264"})).hardware);
  EXPECT_EQ(select_encoder(RecordingMode::h264_mkv, "auto", 1920, 1080, only({"libx264"})).name, "libx264");
  EXPECT_EQ(select_encoder(RecordingMode::h264_mkv, "software", 1920, 1080, only({"h264_v4l2m2m", "libx264"})).name,
            "libx264");
  EXPECT_EQ(select_encoder(RecordingMode::h265_mkv, "auto", 1920, 1080, only({"hevc_v4l2m2m", "libx265"})).name,
            "hevc_v4l2m2m");
  EXPECT_EQ(select_encoder(RecordingMode::h265_mkv, "hevc_v4l2m2m", 1920, 1080, only({"hevc_v4l2m2m"})).name,
            "hevc_v4l2m2m");
  // A named encoder that does not open is an error, never a silent fallback.
  EXPECT_NE(error_of([&] { select_encoder(RecordingMode::h264_mkv, "h264_v4l2m2m", 1920, 1080, only({"libx264"})); })
                .find("does not open here"),
            std::string::npos);
  EXPECT_NE(error_of([&] { select_encoder(RecordingMode::h264_mkv, "auto", 1920, 1080, only({})); }).find("tried h264_v4l2m2m"),
            std::string::npos);
  EXPECT_NE(error_of([&] { select_encoder(RecordingMode::h264_mkv, "libx265", 1920, 1080, only({"libx265"})); })
                .find("not h264"),
            std::string::npos);
  EXPECT_NE(error_of([&] { select_encoder(RecordingMode::h264_mkv, "no_such_encoder", 1920, 1080); })
                .find("no encoder of that name"),
            std::string::npos);
}

TEST(EncoderSelection, HereTheSoftwareEncodersOpenAndNoV4l2DeviceDoes) {
  // This machine has libx264/libx265 and no V4L2 M2M encoder device: auto falls back.
  EXPECT_EQ(select_encoder(RecordingMode::h264_mkv, "auto", 640, 480).name, "libx264");
  EXPECT_EQ(select_encoder(RecordingMode::h265_mkv, "auto", 640, 480).name, "libx265");
}

// ------------------------------------------------------------------ [recording]
/// The key validate() names ("" if it accepts the parameters).
std::string problem_key(const RecordingParams& p) {
  try {
    validate(p);
  } catch (const tvp::ParamError& e) {
    return e.key();
  }
  return "";
}

TEST(RecordingParamsTest, ValidateNamesTheKey) {
  RecordingParams p;
  EXPECT_EQ(problem_key(p), "");
  p.bitrate_kbps = 50;
  EXPECT_EQ(problem_key(p), "bitrate_kbps");
  p = {};
  p.keyframe_interval_s = 0.0;
  EXPECT_EQ(problem_key(p), "keyframe_interval_s");
  p = {};
  p.mode = RecordingMode::ffv1_mkv;
  p.encoder = "libx264";
  EXPECT_EQ(problem_key(p), "encoder");
  p.mode = RecordingMode::h265_mkv;
  EXPECT_EQ(problem_key(p), "encoder");
  p.encoder = "hevc_v4l2m2m";
  EXPECT_EQ(problem_key(p), "");
}

TEST(RecordingParamsTest, ConfigSectionReadsAndRejectsWithFileLineKey) {
  const auto cfg = config::load_string("[recording]\nmode = \"h264\"\nbitrate_kbps = 6000\nkeyframe_interval_s = 2.0\n"
                                       "encoder = \"software\"\n",
                                       "t.toml", "", {});
  EXPECT_EQ(cfg.recording.mode, RecordingMode::h264_mkv);
  EXPECT_EQ(cfg.recording.bitrate_kbps, 6000);
  EXPECT_DOUBLE_EQ(cfg.recording.keyframe_interval_s, 2.0);
  EXPECT_EQ(cfg.recording.encoder, "software");
  EXPECT_EQ(config::load_string("", "t.toml", "", {}).recording.mode, RecordingMode::regions);
  const auto err = [](const std::string& text) {
    try {
      config::load_string(text, "t.toml", "", {});
    } catch (const std::exception& e) {
      return std::string(e.what());
    }
    return std::string("(no error)");
  };
  EXPECT_NE(err("[recording]\nmode = \"mjpeg\"\n").find("t.toml:2: [recording] mode"), std::string::npos)
      << err("[recording]\nmode = \"mjpeg\"\n");
  EXPECT_NE(err("[recording]\n\nbitrate_kbps = 10\n").find("t.toml:3: [recording] bitrate_kbps"), std::string::npos);
  EXPECT_NE(err("[recording]\nmode = \"ffv1\"\nencoder = \"libx264\"\n").find("[recording] encoder"), std::string::npos);
  EXPECT_NE(err("[recording]\nbogus = 1\n").find("unknown key"), std::string::npos);
}

}  // namespace
}  // namespace tvp::recording
