// The search-region file (regions.hpp): writer, reader and the lossless rectangle coder.

#include "tvp/recording/regions.hpp"

#include <zstd.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>

#include "frames_impl.hpp"
#include "tvp/recording/csv.hpp"

namespace tvp::recording {

namespace {

namespace fs = std::filesystem;

// zstd level 1: the fastest of the regular levels; on MED residuals of sensor noise the
// higher levels gain < 2 % (measured in src/recording/README.md) for several times the CPU.
constexpr int kZstdLevel = 1;
constexpr std::uint8_t kMedFirstPrediction = 128;  // pixel (0,0) of a rectangle: mid-grey
constexpr std::uint32_t kRecordMagic = 0x314E4752;  // "RGN1" little-endian
constexpr int kMaxSide = 65535;                     // u16 rectangle fields

void put_u16(std::uint8_t* p, std::uint32_t v) noexcept {
  p[0] = static_cast<std::uint8_t>(v);
  p[1] = static_cast<std::uint8_t>(v >> 8);
}
void put_u32(std::uint8_t* p, std::uint32_t v) noexcept {
  for (int i = 0; i < 4; ++i) p[i] = static_cast<std::uint8_t>(v >> (8 * i));
}
std::uint32_t get_u16(const std::uint8_t* p) noexcept { return p[0] | (static_cast<std::uint32_t>(p[1]) << 8); }
std::uint32_t get_u32(const std::uint8_t* p) noexcept {
  std::uint32_t v = 0;
  for (int i = 0; i < 4; ++i) v |= static_cast<std::uint32_t>(p[i]) << (8 * i);
  return v;
}

/// LOCO-I / JPEG-LS median edge detector: a = left, b = above, c = above-left.
inline int med(int a, int b, int c) noexcept {
  const int mx = std::max(a, b), mn = std::min(a, b);
  if (c >= mx) return mn;
  if (c <= mn) return mx;
  return a + b - c;
}

}  // namespace

cv::Rect grow_region(const cv::Rect& region, double margin, int width_px, int height_px) noexcept {
  const cv::Rect frame(0, 0, width_px, height_px);
  const cv::Rect r = region & frame;
  if (r.empty()) return {};
  const int m = static_cast<int>(std::ceil(margin * std::max(r.width, r.height)));
  return cv::Rect(r.x - m, r.y - m, r.width + 2 * m, r.height + 2 * m) & frame;
}

struct RegionCoder::Zstd {
  ZSTD_CCtx* c = nullptr;
  ZSTD_DCtx* d = nullptr;
  ~Zstd() {
    ZSTD_freeCCtx(c);
    ZSTD_freeDCtx(d);
  }
};

RegionCoder::RegionCoder(int width_px, int height_px) : z_(std::make_unique<Zstd>()) {
  const std::size_t n = static_cast<std::size_t>(width_px) * static_cast<std::size_t>(height_px);
  residuals_.resize(n);
  out_.resize(ZSTD_compressBound(n));
  z_->c = ZSTD_createCCtx();
  z_->d = ZSTD_createDCtx();
  if (z_->c == nullptr || z_->d == nullptr) throw CsvError("regions: out of memory for the zstd contexts");
  ZSTD_CCtx_setParameter(z_->c, ZSTD_c_compressionLevel, kZstdLevel);
  // The content checksum makes a damaged payload an error at replay, not a wrong frame.
  ZSTD_CCtx_setParameter(z_->c, ZSTD_c_checksumFlag, 1);
  // The contexts reach their working size on the first (largest: full-frame) rectangle.
  ZSTD_CCtx_setPledgedSrcSize(z_->c, n);
}

RegionCoder::~RegionCoder() = default;

std::span<const std::uint8_t> RegionCoder::encode(const cv::Mat& grey, const cv::Rect& rect) {
  const int w = rect.width, h = rect.height;
  std::uint8_t* out = residuals_.data();
  for (int y = 0; y < h; ++y) {
    const std::uint8_t* row = grey.ptr<std::uint8_t>(rect.y + y) + rect.x;
    if (y == 0) {
      out[0] = static_cast<std::uint8_t>(row[0] - kMedFirstPrediction);
      for (int x = 1; x < w; ++x) out[x] = static_cast<std::uint8_t>(row[x] - row[x - 1]);
    } else {
      const std::uint8_t* up = row - grey.step[0];
      out[0] = static_cast<std::uint8_t>(row[0] - up[0]);
      for (int x = 1; x < w; ++x) out[x] = static_cast<std::uint8_t>(row[x] - med(row[x - 1], up[x], up[x - 1]));
    }
    out += w;
  }
  const std::size_t n = static_cast<std::size_t>(w) * static_cast<std::size_t>(h);
  const std::size_t r = ZSTD_compress2(z_->c, out_.data(), out_.size(), residuals_.data(), n);
  if (ZSTD_isError(r)) throw CsvError(std::string("regions: zstd: ") + ZSTD_getErrorName(r));
  return {out_.data(), r};
}

bool RegionCoder::decode(std::span<const std::uint8_t> payload, cv::Mat& canvas, const cv::Rect& rect,
                         std::string& why) {
  const std::size_t n = static_cast<std::size_t>(rect.width) * static_cast<std::size_t>(rect.height);
  const std::size_t r = ZSTD_decompressDCtx(z_->d, residuals_.data(), residuals_.size(), payload.data(), payload.size());
  if (ZSTD_isError(r)) {
    why = std::string("payload does not decompress (") + ZSTD_getErrorName(r) + ")";
    return false;
  }
  if (r != n) {
    why = "payload holds " + std::to_string(r) + " pixels, the rectangle " + std::to_string(n);
    return false;
  }
  const std::uint8_t* in = residuals_.data();
  for (int y = 0; y < rect.height; ++y) {
    std::uint8_t* row = canvas.ptr<std::uint8_t>(rect.y + y) + rect.x;
    if (y == 0) {
      row[0] = static_cast<std::uint8_t>(in[0] + kMedFirstPrediction);
      for (int x = 1; x < rect.width; ++x) row[x] = static_cast<std::uint8_t>(in[x] + row[x - 1]);
    } else {
      const std::uint8_t* up = row - canvas.step[0];
      row[0] = static_cast<std::uint8_t>(in[0] + up[0]);
      for (int x = 1; x < rect.width; ++x)
        row[x] = static_cast<std::uint8_t>(in[x] + med(row[x - 1], up[x], up[x - 1]));
    }
    in += rect.width;
  }
  return true;
}

namespace {

class RegionSink final : public FrameSink {
 public:
  RegionSink(std::string path, int w, int h, double fps, const EncoderOptions& o)
      : path_(std::move(path)),
        size_(w, h),
        margin_(o.region_margin),
        keyframe_frames_(std::max(1, static_cast<int>(std::lround(o.keyframe_interval_s * fps)))),
        coder_(w, h),
        name_("regions/zstd") {
    if (w > kMaxSide || h > kMaxSide) throw CsvError(path_ + ": frames larger than 65535 px cannot be stored as regions");
    file_ = std::fopen(path_.c_str(), "wbx");
    if (file_ == nullptr) throw CsvError(path_ + ": cannot create (" + std::strerror(errno) + ")");
    std::uint8_t hdr[kRegionFileHeaderBytes] = {};
    std::memcpy(hdr, kRegionFileMagic, sizeof kRegionFileMagic);
    put_u32(hdr + 8, kRegionFileVersion);
    put_u32(hdr + 12, static_cast<std::uint32_t>(w));
    put_u32(hdr + 16, static_cast<std::uint32_t>(h));
    put_u32(hdr + 20, static_cast<std::uint32_t>(keyframe_frames_));
    put_u32(hdr + 24, static_cast<std::uint32_t>(kRegionFileHeaderBytes));
    put(hdr, sizeof hdr);
  }
  ~RegionSink() override {
    if (file_ != nullptr) std::fclose(file_);
  }

  void write(const cv::Mat& grey) override { write(grey, cv::Rect()); }
  void write(const cv::Mat& grey, const cv::Rect& search_region) override {
    detail::SinkTimer timer(stats_);
    detail::check_frame(grey, size_, path_);
    cv::Rect rect = grow_region(search_region, margin_, size_.width, size_.height);
    const cv::Rect whole(0, 0, size_.width, size_.height);
    // A full frame first and once per keyframe interval (the canvas replay starts from,
    // and a view of the whole scene for the engineer); a region that covers the frame is one.
    if (n_ == 0 || since_full_ + 1 >= keyframe_frames_) rect = whole;
    const bool full = rect == whole;
    since_full_ = full ? 0 : since_full_ + 1;
    std::span<const std::uint8_t> payload;
    if (!rect.empty()) payload = coder_.encode(grey, rect);
    std::uint8_t hdr[kRegionRecordHeaderBytes] = {};
    put_u32(hdr, kRecordMagic);
    put_u32(hdr + 4, static_cast<std::uint32_t>(n_));
    put_u16(hdr + 8, static_cast<std::uint32_t>(rect.x));
    put_u16(hdr + 10, static_cast<std::uint32_t>(rect.y));
    put_u16(hdr + 12, static_cast<std::uint32_t>(rect.width));
    put_u16(hdr + 14, static_cast<std::uint32_t>(rect.height));
    hdr[16] = full ? kRegionFlagFull : 0;
    hdr[17] = kRegionCoderMedZstd;
    put_u32(hdr + 20, static_cast<std::uint32_t>(payload.size()));
    put(hdr, sizeof hdr);
    if (!payload.empty()) put(payload.data(), payload.size());
    ++n_;
    stats_.frames = n_;
    stats_.region_pixels += static_cast<std::int64_t>(rect.area());
    stats_.keyframes += full ? 1 : 0;
  }
  void close() override {
    if (file_ == nullptr) return;
    const bool flushed = std::fflush(file_) == 0 && std::ferror(file_) == 0;
    const bool closed = std::fclose(file_) == 0;
    file_ = nullptr;
    if (!flushed || !closed) throw CsvError(path_ + ": write error (disk full?)");
  }
  const std::string& path() const noexcept override { return path_; }
  int frames_written() const noexcept override { return static_cast<int>(n_); }
  const SinkStats& stats() const noexcept override { return stats_; }
  const std::string& encoder_name() const noexcept override { return name_; }

 private:
  void put(const void* p, std::size_t n) {
    if (std::fwrite(p, 1, n, file_) != n) throw CsvError(path_ + ": write error (" + std::strerror(errno) + ")");
    stats_.bytes += static_cast<std::int64_t>(n);
  }

  std::string path_;
  cv::Size size_;
  double margin_;
  int keyframe_frames_;
  RegionCoder coder_;
  std::string name_;
  std::FILE* file_ = nullptr;
  std::int64_t n_ = 0;
  int since_full_ = 0;
  SinkStats stats_;
};

/// Reads the file header and record headers; shared by the source and read_region_index.
class RegionFileReader {
 public:
  explicit RegionFileReader(std::string path) : path_(std::move(path)) {
    file_ = std::fopen(path_.c_str(), "rb");
    if (file_ == nullptr) throw CsvError(path_ + ": cannot open (" + std::strerror(errno) + ")");
    std::uint8_t hdr[kRegionFileHeaderBytes];
    if (std::fread(hdr, 1, sizeof hdr, file_) != sizeof hdr) fail("shorter than the 32-byte file header");
    if (std::memcmp(hdr, kRegionFileMagic, sizeof kRegionFileMagic) != 0) fail("not a tvp region file (bad magic)");
    const std::uint32_t version = get_u32(hdr + 8);
    if (version != kRegionFileVersion)
      fail("version " + std::to_string(version) + "; this tvp reads version " + std::to_string(kRegionFileVersion));
    width_ = static_cast<int>(get_u32(hdr + 12));
    height_ = static_cast<int>(get_u32(hdr + 16));
    if (width_ < 1 || height_ < 1 || width_ > kMaxSide || height_ > kMaxSide)
      fail("frame size " + std::to_string(width_) + "x" + std::to_string(height_) + " in the header is invalid");
    const std::uint32_t header_bytes = get_u32(hdr + 24);
    if (header_bytes < kRegionFileHeaderBytes || std::fseek(file_, header_bytes, SEEK_SET) != 0)
      fail("file header length " + std::to_string(header_bytes) + " is invalid");
    max_payload_ = ZSTD_compressBound(static_cast<std::size_t>(width_) * static_cast<std::size_t>(height_));
    std::error_code ec;
    file_bytes_ = static_cast<std::int64_t>(fs::file_size(path_, ec));
  }
  ~RegionFileReader() {
    if (file_ != nullptr) std::fclose(file_);
  }
  RegionFileReader(const RegionFileReader&) = delete;
  RegionFileReader& operator=(const RegionFileReader&) = delete;

  /// Next record header; false at a clean end of file (between records).
  bool next(RegionRecordInfo& rec) {
    std::uint8_t hdr[kRegionRecordHeaderBytes];
    const std::size_t got = std::fread(hdr, 1, sizeof hdr, file_);
    if (got == 0 && std::feof(file_)) return false;
    if (got != sizeof hdr) fail_frame("truncated in the record header");
    if (get_u32(hdr) != kRecordMagic) fail_frame("record marker missing (damaged file)");
    const std::uint32_t index = get_u32(hdr + 4);
    if (index != static_cast<std::uint32_t>(n_))
      fail_frame("record holds frame " + std::to_string(index) + " (damaged file)");
    rec.rect = cv::Rect(static_cast<int>(get_u16(hdr + 8)), static_cast<int>(get_u16(hdr + 10)),
                        static_cast<int>(get_u16(hdr + 12)), static_cast<int>(get_u16(hdr + 14)));
    rec.full = (hdr[16] & kRegionFlagFull) != 0;
    rec.payload_bytes = get_u32(hdr + 20);
    if ((rec.rect & cv::Rect(0, 0, width_, height_)) != rec.rect)
      fail_frame("rectangle " + std::to_string(rec.rect.x) + "," + std::to_string(rec.rect.y) + " " +
                 std::to_string(rec.rect.width) + "x" + std::to_string(rec.rect.height) + " is outside the frame");
    if (rec.full != (rec.rect == cv::Rect(0, 0, width_, height_))) fail_frame("full-frame flag and rectangle disagree");
    if (n_ == 0 && !rec.full) fail_frame("the first record is not a full frame");
    if (hdr[17] != kRegionCoderMedZstd && !rec.rect.empty())
      fail_frame("unknown coder " + std::to_string(hdr[17]));
    if (rec.payload_bytes > max_payload_ || (rec.rect.empty() != (rec.payload_bytes == 0)))
      fail_frame("payload length " + std::to_string(rec.payload_bytes) + " is invalid");
    ++n_;
    return true;
  }
  void read_payload(std::uint8_t* dst, std::size_t n) {
    if (std::fread(dst, 1, n, file_) != n) fail_frame_at(n_ - 1, "truncated in the pixel data");
  }
  void skip_payload(std::size_t n) {
    const long at = std::ftell(file_);
    if (at < 0 || at + static_cast<std::int64_t>(n) > file_bytes_ || std::fseek(file_, static_cast<long>(n), SEEK_CUR) != 0)
      fail_frame_at(n_ - 1, "truncated in the pixel data");
  }

  int width() const noexcept { return width_; }
  int height() const noexcept { return height_; }
  std::size_t max_payload() const noexcept { return max_payload_; }
  const std::string& path() const noexcept { return path_; }
  [[noreturn]] void fail(const std::string& what) const { throw CsvError(path_ + ": " + what); }
  [[noreturn]] void fail_frame_at(std::int64_t i, const std::string& what) const {
    throw CsvError(path_ + ": frame " + std::to_string(i) + ": " + what);
  }

 private:
  [[noreturn]] void fail_frame(const std::string& what) const { fail_frame_at(n_, what); }

  std::string path_;
  std::FILE* file_ = nullptr;
  int width_ = 0, height_ = 0;
  std::size_t max_payload_ = 0;
  std::int64_t file_bytes_ = 0;
  std::int64_t n_ = 0;
};

class RegionSource final : public FrameSource {
 public:
  explicit RegionSource(const std::string& path)
      : file_(path), canvas_(file_.height(), file_.width(), CV_8UC1), coder_(file_.width(), file_.height()) {
    payload_.resize(file_.max_payload());
  }
  bool read(cv::Mat& grey) override {
    RegionRecordInfo rec;
    if (!file_.next(rec)) return false;
    if (!rec.rect.empty()) {
      file_.read_payload(payload_.data(), rec.payload_bytes);
      std::string why;
      if (!coder_.decode({payload_.data(), rec.payload_bytes}, canvas_, rec.rect, why)) file_.fail_frame_at(n_, why);
    }
    canvas_.copyTo(grey);
    ++n_;
    return true;
  }
  int frames_read() const noexcept override { return n_; }
  int frame_count_hint() const noexcept override { return -1; }
  const std::string& path() const noexcept override { return file_.path(); }
  std::string decoder_description() const override { return "tvp regions (MED + zstd)"; }

 private:
  RegionFileReader file_;
  cv::Mat canvas_;
  RegionCoder coder_;
  std::vector<std::uint8_t> payload_;
  int n_ = 0;
};

}  // namespace

std::vector<RegionRecordInfo> read_region_index(const std::string& path) {
  RegionFileReader f(path);
  std::vector<RegionRecordInfo> out;
  RegionRecordInfo rec;
  while (f.next(rec)) {
    f.skip_payload(rec.payload_bytes);
    out.push_back(rec);
  }
  return out;
}

namespace detail {

std::unique_ptr<FrameSource> open_region_source(const std::string& path) { return std::make_unique<RegionSource>(path); }

std::unique_ptr<FrameSink> open_region_sink(const std::string& path, int width_px, int height_px, double fps,
                                            const EncoderOptions& options) {
  return std::make_unique<RegionSink>(path, width_px, height_px, fps, options);
}

}  // namespace detail
}  // namespace tvp::recording
