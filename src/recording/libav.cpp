// Video files through libavformat/libavcodec/libavutil (Debian's FFmpeg 5.1 libraries):
// decoding with the codec's own threads straight to the luma plane, encoding FFV1 (lossless)
// and H.264/H.265 (lossy; hardware encoder when one opens) into Matroska.

extern "C" {
#include <libavcodec/avcodec.h>
#include <libavformat/avformat.h>
#include <libavutil/error.h>
#include <libavutil/imgutils.h>
#include <libavutil/log.h>
#include <libavutil/opt.h>
#include <libavutil/pixdesc.h>
}

#include <algorithm>
#include <array>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <thread>

#include "frames_impl.hpp"
#include "tvp/recording/csv.hpp"

namespace tvp::recording {

namespace {

namespace fs = std::filesystem;

std::string av_error(int code) {
  std::array<char, AV_ERROR_MAX_STRING_SIZE> buf{};
  av_strerror(code, buf.data(), buf.size());
  return buf.data();
}

/// 8-bit formats whose first plane is the luma (Y) plane at full resolution.
bool has_luma_plane(AVPixelFormat f) noexcept {
  switch (f) {
    case AV_PIX_FMT_GRAY8:
    case AV_PIX_FMT_YUV420P: case AV_PIX_FMT_YUVJ420P:
    case AV_PIX_FMT_YUV422P: case AV_PIX_FMT_YUVJ422P:
    case AV_PIX_FMT_YUV444P: case AV_PIX_FMT_YUVJ444P:
    case AV_PIX_FMT_YUV440P: case AV_PIX_FMT_YUVJ440P:
    case AV_PIX_FMT_YUV411P: case AV_PIX_FMT_YUV410P:
    case AV_PIX_FMT_YUVA420P:
    case AV_PIX_FMT_NV12: case AV_PIX_FMT_NV21: case AV_PIX_FMT_NV16:
      return true;
    default:
      return false;
  }
}

bool is_jpeg_range_format(AVPixelFormat f) noexcept {
  return f == AV_PIX_FMT_YUVJ420P || f == AV_PIX_FMT_YUVJ422P || f == AV_PIX_FMT_YUVJ444P || f == AV_PIX_FMT_YUVJ440P;
}

// Limited ("TV", 16–235) range luma is expanded to 0–255 as the BGR→grey path of OpenCV's
// reader did (to within rounding); full-range luma (our recordings: GRAY8 FFV1, H.264/H.265
// tagged full range) is taken as it is, so a lossless recording replays bit-exactly.
constexpr int kLimitedBlack = 16, kLimitedWhite = 235;

// ------------------------------------------------------------------------- decoding
class LibavSource final : public FrameSource {
 public:
  LibavSource(std::string path) : path_(std::move(path)) {}
  ~LibavSource() override {
    av_frame_free(&frame_);
    av_packet_free(&pkt_);
    avcodec_free_context(&dec_);
    avformat_close_input(&fmt_);
  }

  /// false (with why) when libav cannot open or decode the first frame to luma.
  bool open(int threads, std::string& why) {
    int r = avformat_open_input(&fmt_, path_.c_str(), nullptr, nullptr);
    if (r < 0) return fail(why, "libav cannot open it (" + av_error(r) + ")");
    r = avformat_find_stream_info(fmt_, nullptr);
    if (r < 0) return fail(why, "libav finds no stream information (" + av_error(r) + ")");
    const AVCodec* codec = nullptr;
    stream_ = av_find_best_stream(fmt_, AVMEDIA_TYPE_VIDEO, -1, -1, &codec, 0);
    if (stream_ < 0 || codec == nullptr) return fail(why, "no video stream libav can decode");
    dec_ = avcodec_alloc_context3(codec);
    if (dec_ == nullptr) return fail(why, "out of memory");
    r = avcodec_parameters_to_context(dec_, fmt_->streams[stream_]->codecpar);
    if (r < 0) return fail(why, av_error(r));
    // The codec's own threads: frame threads (FFV1, H.264, H.265) and slice threads (FFV1
    // v3 slices). 0 = one per core.
    dec_->thread_count = threads > 0 ? threads : static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
    dec_->thread_type = FF_THREAD_FRAME | FF_THREAD_SLICE;
    // A damaged frame is an error, not a concealed picture: replaying it would give fixes
    // from pixels nobody recorded (FFV1 v3 carries a CRC per slice).
    dec_->err_recognition = AV_EF_CRCCHECK | AV_EF_BITSTREAM | AV_EF_EXPLODE;
    r = avcodec_open2(dec_, codec, nullptr);
    if (r < 0) return fail(why, "libav cannot open the " + std::string(codec->name) + " decoder (" + av_error(r) + ")");
    pkt_ = av_packet_alloc();
    frame_ = av_frame_alloc();
    if (pkt_ == nullptr || frame_ == nullptr) return fail(why, "out of memory");
    codec_name_ = codec->name;
    // Decode the first frame now: its pixel format decides whether libav can give luma.
    if (!receive()) return fail(why, "libav decodes no frame from it");
    const auto f = static_cast<AVPixelFormat>(frame_->format);
    if (!has_luma_plane(f)) {
      const char* name = av_get_pix_fmt_name(f);
      return fail(why, std::string("pixel format ") + (name ? name : "?") + " has no 8-bit luma plane");
    }
    pix_fmt_ = f;
    size_ = cv::Size(frame_->width, frame_->height);
    have_frame_ = true;
    return true;
  }

  bool read(cv::Mat& grey) override {
    if (!have_frame_ && !receive()) return false;
    have_frame_ = false;
    if (frame_->width != size_.width || frame_->height != size_.height)
      throw CsvError(path_ + ": frame " + std::to_string(n_) + " is " + std::to_string(frame_->width) + "x" +
                     std::to_string(frame_->height) + ", the first was " + std::to_string(size_.width) + "x" +
                     std::to_string(size_.height));
    if (frame_->format != pix_fmt_)
      throw CsvError(path_ + ": frame " + std::to_string(n_) + " changes pixel format");
    copy_luma(grey);
    av_frame_unref(frame_);
    ++n_;
    return true;
  }
  int frames_read() const noexcept override { return n_; }
  int frame_count_hint() const noexcept override { return -1; }
  const std::string& path() const noexcept override { return path_; }
  std::string decoder_description() const override {
    return "libav " + codec_name_ + " " + av_get_pix_fmt_name(pix_fmt_) + ", " + std::to_string(dec_->thread_count) +
           " codec threads";
  }

 private:
  static bool fail(std::string& why, std::string what) {
    why = std::move(what);
    return false;
  }

  [[noreturn]] void damaged(const std::string& what) const {
    throw CsvError(path_ + ": frame " + std::to_string(n_) + " cannot be decoded (" + what +
                   "): the file is damaged or truncated");
  }

  /// Next decoded frame into frame_; false at the end of the stream.
  bool receive() {
    for (;;) {
      int r = avcodec_receive_frame(dec_, frame_);
      if (r == 0) {
        if (frame_->decode_error_flags != 0 || (frame_->flags & AV_FRAME_FLAG_CORRUPT) != 0)
          damaged("the decoder reports a damaged picture");
        return true;
      }
      if (r == AVERROR_EOF) return false;
      if (r != AVERROR(EAGAIN)) damaged(av_error(r));
      if (eof_sent_) return false;
      r = av_read_frame(fmt_, pkt_);
      if (r == AVERROR_EOF) {
        avcodec_send_packet(dec_, nullptr);  // drain the frames still in the codec's threads
        eof_sent_ = true;
        continue;
      }
      if (r < 0) damaged("reading the container: " + av_error(r));
      if (pkt_->stream_index != stream_) {
        av_packet_unref(pkt_);
        continue;
      }
      const bool corrupt = (pkt_->flags & AV_PKT_FLAG_CORRUPT) != 0;
      r = avcodec_send_packet(dec_, pkt_);
      av_packet_unref(pkt_);
      if (corrupt) damaged("the container marks the packet corrupt");
      if (r < 0 && r != AVERROR(EAGAIN)) damaged(av_error(r));
    }
  }

  void copy_luma(cv::Mat& grey) {
    grey.create(size_, CV_8UC1);
    const bool expand = frame_->color_range == AVCOL_RANGE_MPEG ||
                        (frame_->color_range == AVCOL_RANGE_UNSPECIFIED && pix_fmt_ != AV_PIX_FMT_GRAY8 &&
                         !is_jpeg_range_format(pix_fmt_));
    if (expand && !lut_ready_) {
      for (int v = 0; v < 256; ++v) {
        const double y = (v - kLimitedBlack) * 255.0 / (kLimitedWhite - kLimitedBlack);
        lut_[static_cast<std::size_t>(v)] = static_cast<std::uint8_t>(std::clamp(std::lround(y), 0L, 255L));
      }
      lut_ready_ = true;
    }
    const int w = size_.width;
    for (int y = 0; y < size_.height; ++y) {
      const std::uint8_t* src = frame_->data[0] + static_cast<std::ptrdiff_t>(y) * frame_->linesize[0];
      std::uint8_t* dst = grey.ptr<std::uint8_t>(y);
      if (expand) {
        for (int x = 0; x < w; ++x) dst[x] = lut_[src[x]];
      } else {
        std::memcpy(dst, src, static_cast<std::size_t>(w));
      }
    }
  }

  std::string path_;
  std::string codec_name_;
  AVFormatContext* fmt_ = nullptr;
  AVCodecContext* dec_ = nullptr;
  AVPacket* pkt_ = nullptr;
  AVFrame* frame_ = nullptr;
  int stream_ = -1;
  AVPixelFormat pix_fmt_ = AV_PIX_FMT_NONE;
  cv::Size size_;
  bool have_frame_ = false;
  bool eof_sent_ = false;
  bool lut_ready_ = false;
  std::array<std::uint8_t, 256> lut_{};
  int n_ = 0;
};

// ------------------------------------------------------------------------- encoding
// FFV1 as we write it: version 3 with a CRC per slice (a damaged file is detected, not
// replayed); coder, context model, slices and keyframe interval from Ffv1Settings (the
// figures that chose the defaults are in src/recording/README.md, "FFV1 settings").
constexpr int kFfv1Level = 3;

// libx264/libx265: the presets that fit a recording thread at 1080p30 (measured in the
// README); zerolatency = no B-frames and no look-ahead, so every frame leaves the encoder
// at once and memory stays constant.
constexpr const char* kX264Preset = "veryfast";
constexpr const char* kX265Preset = "ultrafast";
// The software encoder runs on the recorder's own thread: one thread, a predictable load.
constexpr int kSoftwareEncoderThreads = 1;

AVPixelFormat pick_input_format(const AVCodec* codec) {
  // Preference: grey itself (monochrome H.264 High / H.265 RExt 4:0:0, FFV1 gray), then a
  // 4:2:0 format with constant chroma (hardware encoders).
  constexpr std::array<AVPixelFormat, 4> wanted{AV_PIX_FMT_GRAY8, AV_PIX_FMT_YUV420P, AV_PIX_FMT_NV12,
                                                AV_PIX_FMT_YUVJ420P};
  if (codec->pix_fmts == nullptr) return AV_PIX_FMT_YUV420P;
  for (AVPixelFormat w : wanted)
    for (const AVPixelFormat* p = codec->pix_fmts; *p != AV_PIX_FMT_NONE; ++p)
      if (*p == w) return w;
  return AV_PIX_FMT_NONE;
}

AVRational rate_of(double fps) { return av_d2q(fps, 100000); }

/// Sets up ctx for mode; throws CsvError naming path.
void configure(AVCodecContext* ctx, const AVCodec* codec, RecordingMode mode, int w, int h, double fps,
               const EncoderOptions& o, const std::string& path) {
  ctx->width = w;
  ctx->height = h;
  ctx->pix_fmt = pick_input_format(codec);
  if (ctx->pix_fmt == AV_PIX_FMT_NONE)
    throw CsvError(path + ": encoder " + codec->name + " takes no grey or 4:2:0 input");
  ctx->framerate = rate_of(fps);
  ctx->time_base = av_inv_q(ctx->framerate);
  // Our samples are 0–255 grey: full range, so a decoder gives the values back unchanged.
  ctx->color_range = AVCOL_RANGE_JPEG;
  const int gop = std::max(1, static_cast<int>(std::lround(o.keyframe_interval_s * fps)));
  if (mode == RecordingMode::ffv1_mkv) {
    ctx->gop_size = o.ffv1.gop;
    ctx->level = kFfv1Level;
    ctx->thread_count = o.threads;
    ctx->thread_type = FF_THREAD_SLICE;
    ctx->slices = o.ffv1.slices;
    av_opt_set_int(ctx->priv_data, "slicecrc", 1, 0);
    av_opt_set_int(ctx->priv_data, "coder", o.ffv1.coder, 0);
    av_opt_set_int(ctx->priv_data, "context", o.ffv1.context, 0);
    return;
  }
  ctx->bit_rate = static_cast<std::int64_t>(o.bitrate_kbps) * 1000;
  ctx->gop_size = gop;
  ctx->keyint_min = gop;
  ctx->max_b_frames = 0;
  const std::string name = codec->name;
  if (name == "libx264") {
    ctx->thread_count = o.threads > 0 ? o.threads : kSoftwareEncoderThreads;
    av_opt_set(ctx->priv_data, "preset", kX264Preset, 0);
    av_opt_set(ctx->priv_data, "tune", "zerolatency", 0);
  } else if (name == "libx265") {
    ctx->thread_count = o.threads > 0 ? o.threads : kSoftwareEncoderThreads;
    av_opt_set(ctx->priv_data, "preset", kX265Preset, 0);
    av_opt_set(ctx->priv_data, "tune", "zerolatency", 0);
    av_opt_set(ctx->priv_data, "x265-params", "log-level=error:pools=none:frame-threads=1", 0);
  }
}

class LibavSink final : public FrameSink {
 public:
  LibavSink(RecordingMode mode, std::string path, int w, int h, double fps, const EncoderOptions& o)
      : path_(std::move(path)), size_(w, h) {
    const bool lossy = mode == RecordingMode::h264_mkv || mode == RecordingMode::h265_mkv;
    encoder_name_ = lossy ? select_encoder(mode, o.encoder, w, h).name : "ffv1";
    const AVCodec* codec = avcodec_find_encoder_by_name(encoder_name_.c_str());
    if (codec == nullptr) throw CsvError(path_ + ": this FFmpeg has no " + encoder_name_ + " encoder");
    int r = avformat_alloc_output_context2(&fmt_, nullptr, "matroska", path_.c_str());
    if (r < 0 || fmt_ == nullptr) throw CsvError(path_ + ": libav cannot write Matroska (" + av_error(r) + ")");
    enc_ = avcodec_alloc_context3(codec);
    if (enc_ == nullptr) throw CsvError(path_ + ": out of memory");
    configure(enc_, codec, mode, w, h, fps, o, path_);
    if ((fmt_->oformat->flags & AVFMT_GLOBALHEADER) != 0) enc_->flags |= AV_CODEC_FLAG_GLOBAL_HEADER;
    r = avcodec_open2(enc_, codec, nullptr);
    if (r < 0) throw CsvError(path_ + ": cannot open the " + encoder_name_ + " encoder (" + av_error(r) + ")");
    stream_ = avformat_new_stream(fmt_, nullptr);
    if (stream_ == nullptr) throw CsvError(path_ + ": out of memory");
    r = avcodec_parameters_from_context(stream_->codecpar, enc_);
    if (r < 0) throw CsvError(path_ + ": " + av_error(r));
    stream_->time_base = enc_->time_base;
    stream_->avg_frame_rate = enc_->framerate;
    r = avio_open(&fmt_->pb, path_.c_str(), AVIO_FLAG_WRITE);
    if (r < 0) throw CsvError(path_ + ": cannot create (" + av_error(r) + ")");
    r = avformat_write_header(fmt_, nullptr);
    if (r < 0) throw CsvError(path_ + ": cannot write the Matroska header (" + av_error(r) + ")");
    frame_ = av_frame_alloc();
    pkt_ = av_packet_alloc();
    if (frame_ == nullptr || pkt_ == nullptr) throw CsvError(path_ + ": out of memory");
    frame_->format = enc_->pix_fmt;
    frame_->width = w;
    frame_->height = h;
    frame_->color_range = AVCOL_RANGE_JPEG;
    r = av_frame_get_buffer(frame_, 0);
    if (r < 0) throw CsvError(path_ + ": out of memory (" + av_error(r) + ")");
    fill_chroma();
  }
  ~LibavSink() override {
    if (fmt_ != nullptr && fmt_->pb != nullptr && !closed_) avio_closep(&fmt_->pb);
    av_packet_free(&pkt_);
    av_frame_free(&frame_);
    avcodec_free_context(&enc_);
    avformat_free_context(fmt_);
  }

  void write(const cv::Mat& grey) override {
    detail::SinkTimer timer(stats_);
    detail::check_frame(grey, size_, path_);
    // The encoder may still hold the previous picture (hardware encoders reference their
    // input until it is encoded): then libav gives a fresh buffer, and its chroma is set again.
    std::uint8_t* const chroma_before = frame_->data[1];
    const int r = av_frame_make_writable(frame_);
    if (r < 0) throw CsvError(path_ + ": out of memory (" + av_error(r) + ")");
    if (frame_->data[1] != chroma_before) fill_chroma();
    for (int y = 0; y < size_.height; ++y)
      std::memcpy(frame_->data[0] + static_cast<std::ptrdiff_t>(y) * frame_->linesize[0], grey.ptr<std::uint8_t>(y),
                  static_cast<std::size_t>(size_.width));
    frame_->pts = n_;
    send(frame_);
    ++n_;
    stats_.frames = n_;
  }
  void close() override {
    if (closed_) return;
    send(nullptr);
    int r = av_write_trailer(fmt_);
    if (r < 0) throw CsvError(path_ + ": cannot finish the file (" + av_error(r) + ")");
    avio_flush(fmt_->pb);
    const int io_error = fmt_->pb->error;
    r = avio_closep(&fmt_->pb);
    closed_ = true;
    if (io_error < 0 || r < 0) throw CsvError(path_ + ": write error (" + av_error(io_error < 0 ? io_error : r) + ")");
  }
  const std::string& path() const noexcept override { return path_; }
  int frames_written() const noexcept override { return static_cast<int>(n_); }
  const SinkStats& stats() const noexcept override { return stats_; }
  const std::string& encoder_name() const noexcept override { return encoder_name_; }

 private:
  void fill_chroma() {
    // Grey as YUV: chroma at its zero (128). NV12 has one interleaved chroma plane.
    for (int p = 1; p < 3 && frame_->data[p] != nullptr; ++p) {
      const int rows = frame_->format == AV_PIX_FMT_NV12 || frame_->format == AV_PIX_FMT_YUV420P ||
                               frame_->format == AV_PIX_FMT_YUVJ420P
                           ? (frame_->height + 1) / 2
                           : frame_->height;
      std::memset(frame_->data[p], 128, static_cast<std::size_t>(frame_->linesize[p]) * static_cast<std::size_t>(rows));
    }
  }

  void send(AVFrame* f) {
    int r = avcodec_send_frame(enc_, f);
    if (r < 0) throw CsvError(path_ + ": encoder " + encoder_name_ + " rejects frame " + std::to_string(n_) + " (" +
                              av_error(r) + ")");
    for (;;) {
      r = avcodec_receive_packet(enc_, pkt_);
      if (r == AVERROR(EAGAIN) || r == AVERROR_EOF) return;
      if (r < 0) throw CsvError(path_ + ": encoder " + encoder_name_ + " failed (" + av_error(r) + ")");
      av_packet_rescale_ts(pkt_, enc_->time_base, stream_->time_base);
      pkt_->stream_index = stream_->index;
      stats_.bytes += pkt_->size;
      r = av_write_frame(fmt_, pkt_);
      av_packet_unref(pkt_);
      if (r < 0 || fmt_->pb->error < 0)
        throw CsvError(path_ + ": write error (" + av_error(r < 0 ? r : fmt_->pb->error) + ")");
    }
  }

  std::string path_;
  cv::Size size_;
  std::string encoder_name_;
  AVFormatContext* fmt_ = nullptr;
  AVCodecContext* enc_ = nullptr;
  AVStream* stream_ = nullptr;
  AVFrame* frame_ = nullptr;
  AVPacket* pkt_ = nullptr;
  std::int64_t n_ = 0;
  bool closed_ = false;
  SinkStats stats_;
};

/// Whether encoder `name` opens here for a w×h stream (a hardware encoder without its
/// device fails here).
bool libav_can_open(const std::string& name, int w, int h) {
  const AVCodec* codec = avcodec_find_encoder_by_name(name.c_str());
  if (codec == nullptr) return false;
  AVCodecContext* ctx = avcodec_alloc_context3(codec);
  if (ctx == nullptr) return false;
  bool ok = false;
  try {
    EncoderOptions o;
    configure(ctx, codec, RecordingMode::h264_mkv, w, h, 30.0, o, name);
    ok = avcodec_open2(ctx, codec, nullptr) >= 0;
  } catch (const CsvError&) {
    ok = false;
  }
  avcodec_free_context(&ctx);
  return ok;
}

}  // namespace

std::vector<EncoderCandidate> encoder_candidates(RecordingMode mode) {
  // Hardware first: the V4L2 memory-to-memory encoders (mainline kernels' stateful codec
  // drivers), then names vendor FFmpeg builds of the board family use. The software encoder
  // is last. Only encoders that this FFmpeg has and that open are ever chosen.
  if (mode == RecordingMode::h264_mkv)
    return {{"h264_v4l2m2m", true}, {"h264_rkmpp", true}, {"h264_omx", true}, {"libx264", false}};
  if (mode == RecordingMode::h265_mkv) return {{"hevc_v4l2m2m", true}, {"hevc_rkmpp", true}, {"libx265", false}};
  return {};
}

EncoderCandidate select_encoder(RecordingMode mode, const std::string& request, int width_px, int height_px,
                                const std::function<bool(const std::string&)>& can_open) {
  const auto candidates = encoder_candidates(mode);
  if (candidates.empty()) throw CsvError(std::string("encoder: recording mode ") + to_string(mode) + " has no encoder choice");
  const auto opens = [&](const std::string& name) {
    return can_open ? can_open(name) : libav_can_open(name, width_px, height_px);
  };
  if (request == "auto" || request == "software") {
    std::string tried;
    for (const auto& c : candidates) {
      if (request == "software" && c.hardware) continue;
      if (opens(c.name)) return c;
      tried += (tried.empty() ? "" : ", ") + c.name;
    }
    throw CsvError("encoder " + request + ": no " + to_string(mode) + " encoder opens here (tried " + tried + ")");
  }
  for (const auto& c : candidates) {
    if (c.name != request) continue;
    if (!opens(c.name)) throw CsvError("encoder " + request + ": this FFmpeg has it, but it does not open here");
    return c;
  }
  // A name outside our list: accepted when this FFmpeg has an encoder of the mode's codec by
  // that name (a vendor build's own encoder).
  const AVCodec* codec = avcodec_find_encoder_by_name(request.c_str());
  const AVCodecID want = mode == RecordingMode::h264_mkv ? AV_CODEC_ID_H264 : AV_CODEC_ID_HEVC;
  if (codec == nullptr) throw CsvError("encoder " + request + ": this FFmpeg has no encoder of that name");
  if (codec->id != want)
    throw CsvError("encoder " + request + ": encodes " + avcodec_get_name(codec->id) + ", not " + to_string(mode));
  if (!opens(request)) throw CsvError("encoder " + request + ": this FFmpeg has it, but it does not open here");
  return {request, (codec->capabilities & AV_CODEC_CAP_HARDWARE) != 0};
}

void quiet_libav_logging() noexcept { av_log_set_level(AV_LOG_QUIET); }

namespace detail {

std::unique_ptr<FrameSource> open_libav_source(const std::string& path, int decoder_threads, std::string& why) {
  auto s = std::make_unique<LibavSource>(path);
  if (!s->open(decoder_threads, why)) return nullptr;
  return s;
}

std::unique_ptr<FrameSink> open_libav_sink(RecordingMode mode, const std::string& path, int width_px, int height_px,
                                           double fps, const EncoderOptions& options) {
  return std::make_unique<LibavSink>(mode, path, width_px, height_px, fps, options);
}

}  // namespace detail
}  // namespace tvp::recording
