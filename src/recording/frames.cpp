#include "tvp/recording/frames.hpp"

#include <cstdio>
#include <filesystem>
#include <system_error>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/videoio.hpp>

#include "tvp/recording/csv.hpp"

namespace tvp::recording {

namespace fs = std::filesystem;

namespace {

std::string sequence_name(int index, const char* ext) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%06d.%s", index, ext);
  return buf;
}

void to_grey(const cv::Mat& in, cv::Mat& grey, const std::string& path, int index) {
  if (in.depth() != CV_8U)
    throw CsvError(path + ": frame " + std::to_string(index) + " is not 8-bit (OpenCV depth " +
                   std::to_string(in.depth()) + ")");
  // A grey FFV1 stream decodes as three equal channels; BGR→grey with OpenCV's fixed-point
  // weights (which sum to exactly 1) gives back the original values bit for bit.
  switch (in.channels()) {
    case 1: in.copyTo(grey); break;
    case 3: cv::cvtColor(in, grey, cv::COLOR_BGR2GRAY); break;
    case 4: cv::cvtColor(in, grey, cv::COLOR_BGRA2GRAY); break;
    default:
      throw CsvError(path + ": frame " + std::to_string(index) + " has " + std::to_string(in.channels()) +
                     " channels");
  }
}

class VideoSource final : public FrameSource {
 public:
  explicit VideoSource(const std::string& path) : path_(path) {
    if (!fs::is_regular_file(path)) throw CsvError(path + ": no such video file");
    if (!cap_.open(path, cv::CAP_FFMPEG) || !cap_.isOpened())
      throw CsvError(path + ": OpenCV (FFmpeg) cannot open this video");
  }
  bool read(cv::Mat& grey) override {
    if (!cap_.read(raw_) || raw_.empty()) return false;
    to_grey(raw_, grey, path_, n_);
    if (n_ == 0) size_ = grey.size();
    if (grey.size() != size_)
      throw CsvError(path_ + ": frame " + std::to_string(n_) + " is " + std::to_string(grey.cols) + "x" +
                     std::to_string(grey.rows) + ", the first was " + std::to_string(size_.width) + "x" +
                     std::to_string(size_.height));
    ++n_;
    return true;
  }
  int frames_read() const noexcept override { return n_; }
  int frame_count_hint() const noexcept override { return -1; }
  const std::string& path() const noexcept override { return path_; }

 private:
  std::string path_;
  cv::VideoCapture cap_;
  cv::Mat raw_;
  cv::Size size_;
  int n_ = 0;
};

class SequenceSource final : public FrameSource {
 public:
  explicit SequenceSource(const std::string& dir) : dir_(dir) {
    for (const char* ext : {"png", "pgm"})
      if (fs::exists(fs::path(dir) / sequence_name(0, ext))) ext_ = ext;
    if (!ext_) throw CsvError(dir + ": image sequence has no 000000.png or 000000.pgm");
    std::error_code ec;
    for (const auto& e : fs::directory_iterator(dir, ec))
      if (e.path().extension() == std::string(".") + ext_) ++files_;
    if (ec) throw CsvError(dir + ": cannot list directory (" + ec.message() + ")");
    // The files must be exactly 000000 … N-1 with no gaps, so count == index range.
    for (int i = 0; i < files_; ++i)
      if (!fs::exists(fs::path(dir) / sequence_name(i, ext_)))
        throw CsvError((fs::path(dir) / sequence_name(i, ext_)).string() + ": missing from the image sequence (" +
                       std::to_string(files_) + " ." + ext_ + " files, numbered from 000000 without gaps)");
  }
  bool read(cv::Mat& grey) override {
    if (n_ >= files_) return false;
    current_ = (fs::path(dir_) / sequence_name(n_, ext_)).string();
    raw_ = cv::imread(current_, cv::IMREAD_UNCHANGED);
    if (raw_.empty()) throw CsvError(current_ + ": cannot decode image");
    to_grey(raw_, grey, current_, n_);
    if (n_ == 0) size_ = grey.size();
    if (grey.size() != size_)
      throw CsvError(current_ + ": image is " + std::to_string(grey.cols) + "x" + std::to_string(grey.rows) +
                     ", the first was " + std::to_string(size_.width) + "x" + std::to_string(size_.height));
    ++n_;
    return true;
  }
  int frames_read() const noexcept override { return n_; }
  int frame_count_hint() const noexcept override { return files_; }
  const std::string& path() const noexcept override { return dir_; }

 private:
  std::string dir_;
  std::string current_;
  const char* ext_ = nullptr;
  int files_ = 0;
  cv::Mat raw_;
  cv::Size size_;
  int n_ = 0;
};

class VideoSink final : public FrameSink {
 public:
  VideoSink(const std::string& path, int w, int h, double fps) : path_(path), size_(w, h) {
    const bool ok = writer_.open(path, cv::CAP_FFMPEG, cv::VideoWriter::fourcc('F', 'F', 'V', '1'), fps, size_,
                                 {cv::VIDEOWRITER_PROP_IS_COLOR, 0});
    if (!ok || !writer_.isOpened())
      throw CsvError(path + ": OpenCV cannot write FFV1 video here (use the PNG sequence instead)");
  }
  void write(const cv::Mat& grey) override {
    check(grey, size_, path_);
    writer_.write(grey);
    ++n_;
  }
  void close() override { writer_.release(); }
  const std::string& path() const noexcept override { return path_; }
  int frames_written() const noexcept override { return n_; }

  static void check(const cv::Mat& grey, cv::Size size, const std::string& path) {
    if (grey.type() != CV_8UC1 || grey.size() != size)
      throw CsvError(path + ": frame must be CV_8UC1 " + std::to_string(size.width) + "x" +
                     std::to_string(size.height));
  }

 private:
  std::string path_;
  cv::Size size_;
  cv::VideoWriter writer_;
  int n_ = 0;
};

class SequenceSink final : public FrameSink {
 public:
  SequenceSink(const std::string& dir, int w, int h) : dir_(dir), size_(w, h) {
    std::error_code ec;
    fs::create_directories(dir, ec);
    if (ec) throw CsvError(dir + ": cannot create directory (" + ec.message() + ")");
  }
  void write(const cv::Mat& grey) override {
    VideoSink::check(grey, size_, dir_);
    const std::string file = (fs::path(dir_) / sequence_name(n_, "png")).string();
    // Fast zlib level: the files are written once and read many times, size matters less.
    if (!cv::imwrite(file, grey, {cv::IMWRITE_PNG_COMPRESSION, 1})) throw CsvError(file + ": cannot write image");
    ++n_;
  }
  void close() override {}
  const std::string& path() const noexcept override { return dir_; }
  int frames_written() const noexcept override { return n_; }

 private:
  std::string dir_;
  cv::Size size_;
  int n_ = 0;
};

}  // namespace

std::unique_ptr<FrameSource> FrameSource::open(const std::string& path) {
  if (fs::is_directory(path)) return std::make_unique<SequenceSource>(path);
  return std::make_unique<VideoSource>(path);
}

std::unique_ptr<FrameSink> FrameSink::open(VideoFormat format, const std::string& path, int width_px, int height_px,
                                           double fps) {
  if (format == VideoFormat::ffv1_mkv) return std::make_unique<VideoSink>(path, width_px, height_px, fps);
  return std::make_unique<SequenceSink>(path, width_px, height_px);
}

bool ffv1_round_trip_works(const std::string& scratch_dir) {
  const std::string path = (fs::path(scratch_dir) / "tvp-ffv1-probe.mkv").string();
  constexpr int kW = 48, kH = 32, kFrames = 3;
  bool ok = true;
  try {
    std::vector<cv::Mat> frames;
    cv::RNG rng(12345);
    {
      VideoSink sink(path, kW, kH, 30.0);
      for (int i = 0; i < kFrames; ++i) {
        cv::Mat m(kH, kW, CV_8UC1);
        rng.fill(m, cv::RNG::UNIFORM, 0, 256);
        frames.push_back(m);
        sink.write(m);
      }
      sink.close();
    }
    VideoSource src(path);
    cv::Mat g;
    for (int i = 0; i < kFrames && ok; ++i) ok = src.read(g) && cv::norm(g, frames[i], cv::NORM_INF) == 0.0;
    ok = ok && !src.read(g);
  } catch (const std::exception&) {
    ok = false;
  }
  std::error_code ec;
  fs::remove(path, ec);
  return ok;
}

}  // namespace tvp::recording
