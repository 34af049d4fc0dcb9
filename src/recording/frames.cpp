#include "tvp/recording/frames.hpp"

#include <condition_variable>
#include <cstdio>
#include <filesystem>
#include <mutex>
#include <system_error>
#include <thread>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/videoio.hpp>

#include "frames_impl.hpp"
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

// OpenCV's reader: only for a container or pixel format libav gives no luma plane for (a
// colour format such as RGB, or a container libav cannot open); it converts to grey.
class OpenCvVideoSource final : public FrameSource {
 public:
  OpenCvVideoSource(const std::string& path, const std::string& libav_why) : path_(path) {
    if (!cap_.open(path, cv::CAP_FFMPEG) || !cap_.isOpened())
      throw CsvError(path + ": cannot read this video (" + libav_why + "; OpenCV cannot open it either)");
  }
  std::string decoder_description() const override { return "OpenCV VideoCapture (colour converted to grey)"; }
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

class SequenceSink final : public FrameSink {
 public:
  SequenceSink(const std::string& dir, int w, int h) : dir_(dir), size_(w, h) {
    std::error_code ec;
    fs::create_directories(dir, ec);
    if (ec) throw CsvError(dir + ": cannot create directory (" + ec.message() + ")");
  }
  void write(const cv::Mat& grey) override {
    detail::SinkTimer timer(stats_);
    detail::check_frame(grey, size_, dir_);
    const std::string file = (fs::path(dir_) / sequence_name(n_, "png")).string();
    // Fast zlib level: the files are written once and read many times, size matters less.
    if (!cv::imencode(".png", grey, buf_, {cv::IMWRITE_PNG_COMPRESSION, 1})) throw CsvError(file + ": cannot encode image");
    // imwrite would report success on a truncated file: write and check every byte.
    std::FILE* f = std::fopen(file.c_str(), "wb");
    const bool ok = f != nullptr && std::fwrite(buf_.data(), 1, buf_.size(), f) == buf_.size();
    const bool closed = f != nullptr && std::fclose(f) == 0;
    if (!ok || !closed) throw CsvError(file + ": write error (disk full?)");
    stats_.bytes += static_cast<std::int64_t>(buf_.size());
    ++n_;
    stats_.frames = n_;
  }
  void close() override {}
  const std::string& path() const noexcept override { return dir_; }
  int frames_written() const noexcept override { return n_; }
  const SinkStats& stats() const noexcept override { return stats_; }
  const std::string& encoder_name() const noexcept override { return name_; }

 private:
  std::string dir_;
  cv::Size size_;
  std::vector<std::uint8_t> buf_;
  std::string name_ = "png";
  SinkStats stats_;
  int n_ = 0;
};

// A decode thread `depth` frames ahead of the consumer: a ring of decoded frames, in order.
// The inner source's read() runs only on that thread; its errors are delivered in order,
// after the frames before them.
class PrefetchSource final : public FrameSource {
 public:
  PrefetchSource(std::unique_ptr<FrameSource> inner, int depth)
      : inner_(std::move(inner)), path_(inner_->path()), description_(inner_->decoder_description()),
        hint_(inner_->frame_count_hint()), ring_(static_cast<std::size_t>(depth)) {
    thread_ = std::thread([this] { run(); });
  }
  ~PrefetchSource() override {
    {
      std::lock_guard lock(m_);
      stop_ = true;
    }
    cv_.notify_all();
    thread_.join();
  }

  bool read(cv::Mat& grey) override {
    Slot* slot = nullptr;
    {
      std::unique_lock lock(m_);
      cv_.wait(lock, [&] { return filled_ > 0 || ended_; });
      if (filled_ == 0) {
        if (!error_.empty()) throw CsvError(error_);
        return false;
      }
      slot = &ring_[head_];
    }
    // The slot is ours until it is released below: no lock while the pixels move. The
    // frame is handed over by exchanging buffers (no copy); grey's old buffer goes to the
    // decode thread, which writes into it later, so it must be grey's alone: a buffer that
    // another cv::Mat still shares is let go instead (that Mat keeps its pixels) and the
    // ring allocates a new one, once.
    const bool exclusive = grey.u != nullptr && grey.u->refcount == 1;
    if (!exclusive) grey.release();
    cv::swap(grey, slot->frame);
    {
      std::lock_guard lock(m_);
      head_ = (head_ + 1) % ring_.size();
      --filled_;
    }
    cv_.notify_all();
    ++n_;
    return true;
  }
  int frames_read() const noexcept override { return n_; }
  int frame_count_hint() const noexcept override { return hint_; }
  const std::string& path() const noexcept override { return path_; }
  std::string decoder_description() const override {
    return description_ + ", decode thread " + std::to_string(ring_.size()) + " frames ahead";
  }

 private:
  struct Slot {
    cv::Mat frame;
  };

  void run() {
    std::size_t tail = 0;
    for (;;) {
      {
        std::unique_lock lock(m_);
        cv_.wait(lock, [&] { return stop_ || filled_ < ring_.size(); });
        if (stop_) return;
      }
      bool got = false;
      std::string error;
      try {
        got = inner_->read(ring_[tail].frame);
      } catch (const std::exception& e) {
        error = e.what();
      }
      {
        std::lock_guard lock(m_);
        if (got) {
          tail = (tail + 1) % ring_.size();
          ++filled_;
        } else {
          error_ = error;
          ended_ = true;
        }
      }
      cv_.notify_all();
      if (!got) return;
    }
  }

  std::unique_ptr<FrameSource> inner_;
  std::string path_;
  std::string description_;
  int hint_;
  std::vector<Slot> ring_;
  std::mutex m_;
  std::condition_variable cv_;
  std::size_t head_ = 0, filled_ = 0;
  bool ended_ = false, stop_ = false;
  std::string error_;
  int n_ = 0;
  std::thread thread_;
};

bool is_region_file(const std::string& path) { return fs::path(path).extension() == ".tvpr"; }

}  // namespace

namespace detail {

void check_frame(const cv::Mat& grey, cv::Size size, const std::string& path) {
  if (grey.type() != CV_8UC1 || grey.size() != size)
    throw CsvError(path + ": frame must be CV_8UC1 " + std::to_string(size.width) + "x" + std::to_string(size.height));
}

std::unique_ptr<FrameSource> make_prefetching(std::unique_ptr<FrameSource> source, int depth) {
  return std::make_unique<PrefetchSource>(std::move(source), depth);
}

}  // namespace detail

const char* to_string(RecordingMode mode) noexcept {
  switch (mode) {
    case RecordingMode::ffv1_mkv: return "ffv1";
    case RecordingMode::png_sequence: return "png";
    case RecordingMode::h264_mkv: return "h264";
    case RecordingMode::h265_mkv: return "h265";
    case RecordingMode::regions: return "region";
  }
  return "?";
}

bool recording_mode_from_string(std::string_view s, RecordingMode& mode) noexcept {
  for (RecordingMode m : {RecordingMode::ffv1_mkv, RecordingMode::png_sequence, RecordingMode::h264_mkv,
                          RecordingMode::h265_mkv, RecordingMode::regions}) {
    if (s == to_string(m)) {
      mode = m;
      return true;
    }
  }
  return false;
}

const char* frames_file_name(RecordingMode mode) noexcept {
  switch (mode) {
    case RecordingMode::png_sequence: return "frames";
    case RecordingMode::regions: return "regions.tvpr";
    default: return "video.mkv";
  }
}

std::unique_ptr<FrameSource> FrameSource::open(const std::string& path, const FrameReadOptions& options) {
  std::unique_ptr<FrameSource> s;
  if (fs::is_directory(path)) {
    s = std::make_unique<SequenceSource>(path);
  } else if (!fs::is_regular_file(path)) {
    throw CsvError(path + ": no such video file");
  } else if (is_region_file(path)) {
    s = detail::open_region_source(path);
  } else {
    std::string why;
    s = detail::open_libav_source(path, options.decoder_threads, why);
    if (!s) s = std::make_unique<OpenCvVideoSource>(path, why);
  }
  if (options.prefetch_frames > 0) s = detail::make_prefetching(std::move(s), options.prefetch_frames);
  return s;
}

std::unique_ptr<FrameSink> FrameSink::open(RecordingMode mode, const std::string& path, int width_px, int height_px,
                                           double fps, const EncoderOptions& options) {
  switch (mode) {
    case RecordingMode::png_sequence: return std::make_unique<SequenceSink>(path, width_px, height_px);
    case RecordingMode::regions: return detail::open_region_sink(path, width_px, height_px, fps, options);
    default: return detail::open_libav_sink(mode, path, width_px, height_px, fps, options);
  }
}

bool ffv1_round_trip_works(const std::string& scratch_dir) {
  const std::string path = (fs::path(scratch_dir) / "tvp-ffv1-probe.mkv").string();
  constexpr int kW = 48, kH = 32, kFrames = 3;
  bool ok = true;
  try {
    std::vector<cv::Mat> frames;
    cv::RNG rng(12345);
    {
      auto sink = FrameSink::open(RecordingMode::ffv1_mkv, path, kW, kH, 30.0);
      for (int i = 0; i < kFrames; ++i) {
        cv::Mat m(kH, kW, CV_8UC1);
        rng.fill(m, cv::RNG::UNIFORM, 0, 256);
        frames.push_back(m);
        sink->write(m);
      }
      sink->close();
    }
    auto src = FrameSource::open(path, {0, 1});
    cv::Mat g;
    for (int i = 0; i < kFrames && ok; ++i) ok = src->read(g) && cv::norm(g, frames[i], cv::NORM_INF) == 0.0;
    ok = ok && !src->read(g);
  } catch (const std::exception&) {
    ok = false;
  }
  std::error_code ec;
  fs::remove(path, ec);
  return ok;
}

}  // namespace tvp::recording
