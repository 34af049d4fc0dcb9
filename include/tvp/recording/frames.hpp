#pragma once
// Frame sources and sinks of a recording.
//
// Sources: a video file decoded by libavformat/libavcodec (the luma plane straight from
// the decoder: GRAY8, or the Y plane of YUV; no colour conversion), a region file
// (regions.tvpr, regions.hpp), or an image sequence frames/000000.png, … (PNG or PGM).
// OpenCV's reader is kept only as the fallback for a container or pixel format libav
// cannot give luma for. FrameSource::open() decodes on its own thread by default (a ring
// of decoded frames ahead of the consumer), with the codec's own frame/slice threads.
//
// Sinks (FrameSink::open, one per RecordingMode): FFV1 8-bit grey in .mkv (lossless),
// H.264 / H.265 in .mkv (lossy, software or a hardware encoder found at run time), the
// lossless search-region file, or a PNG sequence.

#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

namespace tvp::recording {

/// How FrameSource::open decodes.
struct FrameReadOptions {
  /// Frames decoded ahead of the consumer on a decode thread; 0 = decode in read() itself.
  int prefetch_frames = 4;
  /// The codec's own threads (FFV1 slices/frames, H.264/H.265 frames); 0 = one per core.
  int decoder_threads = 0;
};

/// Sequential reader of 8-bit grey frames.
class FrameSource {
 public:
  virtual ~FrameSource() = default;
  /// Reads the next frame into grey (CV_8UC1). Returns false at the end of the stream.
  /// Throws CsvError naming the file on a decoding error or a frame whose size differs
  /// from the first. No allocation in steady state: without prefetching grey's buffer is
  /// reused (written in place); with prefetching grey's buffer is exchanged with the decode
  /// thread's (no copy) — when another cv::Mat shares grey's buffer, grey lets it go first,
  /// so that Mat keeps its pixels.
  virtual bool read(cv::Mat& grey) = 0;
  /// Frames returned so far.
  virtual int frames_read() const noexcept = 0;
  /// Number of frames if known without decoding (image sequences; -1 for video).
  virtual int frame_count_hint() const noexcept = 0;
  virtual const std::string& path() const noexcept = 0;
  /// What decodes the frames, for summaries ("libav ffv1 gray, 2 threads", "regions", …).
  virtual std::string decoder_description() const { return {}; }

  /// A video file, a region file (.tvpr), or a directory holding 000000.png (or .pgm), … .
  /// Throws CsvError naming the path when it cannot be opened.
  static std::unique_ptr<FrameSource> open(const std::string& path, const FrameReadOptions& options = {});
};

/// Formats of a recording's frames. The enumerator names of the first two are kept from
/// the first version of this library (RecordingWriterOptions{format, …}).
enum class RecordingMode {
  ffv1_mkv,      ///< lossless FFV1, 8-bit grey, every frame (video.mkv)
  png_sequence,  ///< lossless PNG per frame (frames/000000.png …): tests, small flights
  h264_mkv,      ///< lossy H.264 (video.mkv), bitrate and keyframe interval from the options
  h265_mkv,      ///< lossy H.265/HEVC (video.mkv)
  regions,       ///< lossless search region of every frame + a full frame per keyframe interval (regions.tvpr)
};
using VideoFormat = RecordingMode;  ///< the first version's name

/// "ffv1", "png", "h264", "h265", "region".
const char* to_string(RecordingMode mode) noexcept;
bool recording_mode_from_string(std::string_view s, RecordingMode& mode) noexcept;

/// FFV1's own settings (FFmpeg's ffv1 options). The defaults are what tvp writes; the others
/// exist for the evaluation that chose them (bench/recording, src/recording/README.md).
struct Ffv1Settings {
  /// 0 Golomb-Rice (default: measured 2× faster to encode and decode than the range coder for
  /// +2.4 % bytes on noisy 1080p; src/recording/README.md), 1 range coder with a custom state
  /// table, -2 range coder with the default table.
  int coder = 0;
  int context = 0;  ///< 0 small, 1 large context model
  int slices = 4;   ///< slices per frame (4, 6, 9, 12, 16, 24, …): slice threads, and damage stays in one slice
  int gop = 1;      ///< frames per keyframe; 1 = every frame resets the states: frame threads decode in parallel
};

/// Encoder settings of a sink (the recording-format part of RecordingWriterOptions).
struct EncoderOptions {
  int bitrate_kbps = 8000;           ///< H.264/H.265 target bitrate
  double keyframe_interval_s = 1.0;  ///< H.264/H.265 GOP; region mode: full frame interval
  /// "auto" (a hardware encoder when one opens, else software), "software", or an FFmpeg
  /// encoder name (e.g. "h264_v4l2m2m", "libx264"): that one or an error.
  std::string encoder = "auto";
  /// Region mode: the stored region is the search region grown by this fraction of its
  /// larger side on every side (the detector reads beyond its region around candidates
  /// near the region's edge, up to ~0.8 × their size; see src/recording/README.md).
  double region_margin = 1.0;
  Ffv1Settings ffv1;
  /// Encoder threads (FFV1 slices; libx264/libx265 frame threads): 0 = FFV1 one per core,
  /// software H.264/H.265 one (the recorder's own thread, a predictable load).
  int threads = 0;
};

/// Per-frame cost of a sink, measured by the sink itself.
struct SinkStats {
  std::int64_t frames = 0;
  std::int64_t bytes = 0;          ///< compressed bytes handed to the file so far
  double last_wall_ms = 0;         ///< write() of the last frame, wall clock
  double total_wall_ms = 0;
  double total_cpu_ms = 0;         ///< CPU of the calling thread in write() (encoder threads not included)
  double max_wall_ms = 0;
  std::int64_t region_pixels = 0;  ///< region mode: pixels stored (regions + keyframes)
  std::int64_t keyframes = 0;      ///< region mode: full frames stored
};

/// Sequential writer of 8-bit grey frames, all the same size.
class FrameSink {
 public:
  virtual ~FrameSink() = default;
  /// Throws CsvError naming the file on a write error or a frame of the wrong size/type.
  virtual void write(const cv::Mat& grey) = 0;
  /// Region mode: the frame's search region (full-resolution pixels; empty = the detector
  /// did not run). Other modes ignore the region.
  virtual void write(const cv::Mat& grey, const cv::Rect& search_region) {
    (void)search_region;
    write(grey);
  }
  /// Flushes the encoder and finishes the file; throws CsvError on a write error.
  virtual void close() = 0;
  virtual const std::string& path() const noexcept = 0;
  virtual int frames_written() const noexcept = 0;
  virtual const SinkStats& stats() const noexcept = 0;
  /// The encoder in use ("ffv1", "libx264", "h264_v4l2m2m", "regions/zstd", "png").
  virtual const std::string& encoder_name() const noexcept = 0;

  /// path: the .mkv / .tvpr file or the frames/ directory (created). fps is container
  /// metadata (and the lossy rate control's frame rate); the true times are in frames.csv.
  static std::unique_ptr<FrameSink> open(RecordingMode mode, const std::string& path, int width_px, int height_px,
                                         double fps, const EncoderOptions& options = {});
};

/// The file name of a mode's frames inside a recording directory (video.mkv, frames,
/// regions.tvpr).
const char* frames_file_name(RecordingMode mode) noexcept;

/// Whether FFV1 is written and read back bit-exactly here (checked by writing and reading
/// a few small frames in scratch_dir).
bool ffv1_round_trip_works(const std::string& scratch_dir);

// ------------------------------------------------------------------ encoder selection
/// One FFmpeg encoder that could record a lossy mode.
struct EncoderCandidate {
  std::string name;       ///< FFmpeg encoder name
  bool hardware = false;  ///< a V4L2 M2M or vendor encoder
};
/// The candidates for a lossy mode, in order of preference: hardware encoders first
/// (V4L2 M2M, then vendor names known on the board family), then the software encoder.
std::vector<EncoderCandidate> encoder_candidates(RecordingMode mode);
/// Picks the encoder for mode from the request ("auto", "software" or a name). can_open
/// says whether an encoder of that name opens here for the frame size (libav's probe by
/// default). Throws CsvError naming the request when nothing fits.
EncoderCandidate select_encoder(RecordingMode mode, const std::string& request, int width_px, int height_px,
                                const std::function<bool(const std::string& name)>& can_open = {});

/// libav prints its own warnings to stderr; tools call this once so that the one-line
/// errors of this library are all a user sees (libav's log level is process-wide).
void quiet_libav_logging() noexcept;

}  // namespace tvp::recording
