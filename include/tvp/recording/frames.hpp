#pragma once
// Frame sources and sinks of a recording: a video file (any format OpenCV's FFmpeg
// backend reads; lossless FFV1 8-bit grey in .mkv is what tvp writes) or an image
// sequence frames/000000.png, 000001.png, … (PNG or PGM).

#include <memory>
#include <string>

#include <opencv2/core.hpp>

namespace tvp::recording {

/// Sequential reader of 8-bit grey frames.
class FrameSource {
 public:
  virtual ~FrameSource() = default;
  /// Reads the next frame into grey (CV_8UC1; colour video is converted). Returns false
  /// at the end of the stream. Throws CsvError naming the file on a decoding error or a
  /// frame whose size differs from the first.
  virtual bool read(cv::Mat& grey) = 0;
  /// Frames returned so far.
  virtual int frames_read() const noexcept = 0;
  /// Number of frames if known without decoding (image sequences; -1 for video).
  virtual int frame_count_hint() const noexcept = 0;
  virtual const std::string& path() const noexcept = 0;

  /// A video file, or a directory holding 000000.png (or .pgm), 000001.png, … .
  /// Throws CsvError naming the path when it cannot be opened.
  static std::unique_ptr<FrameSource> open(const std::string& path);
};

enum class VideoFormat {
  ffv1_mkv,      ///< one lossless FFV1 file, 8-bit grey (video.mkv)
  png_sequence,  ///< frames/000000.png …
};

/// Sequential writer of 8-bit grey frames, all the same size.
class FrameSink {
 public:
  virtual ~FrameSink() = default;
  /// Throws CsvError naming the file on a write error or a frame of the wrong size/type.
  virtual void write(const cv::Mat& grey) = 0;
  virtual void close() = 0;
  virtual const std::string& path() const noexcept = 0;
  virtual int frames_written() const noexcept = 0;

  /// path: the .mkv file or the frames/ directory (created). fps is only metadata.
  static std::unique_ptr<FrameSink> open(VideoFormat format, const std::string& path, int width_px, int height_px,
                                         double fps);
};

/// Whether this OpenCV build writes FFV1 and reads it back bit-exactly (checked by
/// writing and reading a few small frames in dir).
bool ffv1_round_trip_works(const std::string& scratch_dir);

}  // namespace tvp::recording
