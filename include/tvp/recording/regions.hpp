#pragma once
// The search-region file (regions.tvpr): the lossless recording mode that stores, for every
// frame, only the pixels the detector used (its search region, grown by a margin), plus a
// full frame once per keyframe interval. Replay rebuilds each frame on a canvas: the last
// full frame with every later region pasted over it, so inside the stored region a frame
// is exactly the live one and the detector's result is the same. When the detector
// searches the whole frame (lost), the region is the whole frame.
//
// Format (version 1, little-endian; src/recording/README.md has the same table):
//   file header, 32 bytes:
//     0  char[8] magic "TVPREGN1"
//     8  u32 version (1)
//    12  u32 width_px     16 u32 height_px
//    20  u32 keyframe interval, frames (informational)
//    24  u32 header bytes (32)   28 u32 reserved (0)
//   then one record per frame, in frames.csv order:
//     0  u32 magic "RGN1"
//     4  u32 frame index (0, 1, 2, … — equals frames.csv's index)
//     8  u16 x, u16 y, u16 w, u16 h   stored rectangle, pixels (w = h = 0: nothing stored)
//    16  u8 flags (bit 0: full frame)   17 u8 coder (1 = MED + zstd)   18 u16 reserved
//    20  u32 payload bytes
//    24  payload: a zstd frame (with its content checksum) of the w×h residuals
//        (x − MED prediction) mod 256, row-major; MED = LOCO-I's median edge predictor
//        over the rectangle alone (row 0: left neighbour, column 0: the one above,
//        pixel (0,0): 128).
//   The first record is a full frame.

#include <cstdint>
#include <memory>
#include <span>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "tvp/recording/frames.hpp"

namespace tvp::recording {

inline constexpr char kRegionFileMagic[8] = {'T', 'V', 'P', 'R', 'E', 'G', 'N', '1'};
inline constexpr std::uint32_t kRegionFileVersion = 1;
inline constexpr std::size_t kRegionFileHeaderBytes = 32;
inline constexpr std::size_t kRegionRecordHeaderBytes = 24;
inline constexpr std::uint8_t kRegionCoderMedZstd = 1;
inline constexpr std::uint8_t kRegionFlagFull = 1;

/// The stored rectangle for a search region: grown by margin × its larger side on every
/// side, clipped to the frame. An empty region stays empty.
cv::Rect grow_region(const cv::Rect& region, double margin, int width_px, int height_px) noexcept;

/// Lossless coder of one rectangle (MED residuals, then zstd). Buffers are sized for the
/// whole frame at construction: encoding and decoding do not allocate.
class RegionCoder {
 public:
  RegionCoder(int width_px, int height_px);
  ~RegionCoder();
  RegionCoder(const RegionCoder&) = delete;
  RegionCoder& operator=(const RegionCoder&) = delete;

  /// Encodes grey(rect); the returned bytes stay valid until the next encode().
  std::span<const std::uint8_t> encode(const cv::Mat& grey, const cv::Rect& rect);
  /// Decodes payload into canvas(rect); false (with why) when the payload is corrupt.
  bool decode(std::span<const std::uint8_t> payload, cv::Mat& canvas, const cv::Rect& rect, std::string& why);
  std::size_t max_payload_bytes() const noexcept { return out_.size(); }

 private:
  struct Zstd;
  std::unique_ptr<Zstd> z_;
  std::vector<std::uint8_t> residuals_;
  std::vector<std::uint8_t> out_;
};

/// Per-record facts of a region file, for tests and evaluations.
struct RegionRecordInfo {
  cv::Rect rect;
  bool full = false;
  std::uint32_t payload_bytes = 0;
};

/// Reads a region file's record headers only (no decoding); throws CsvError naming the file.
std::vector<RegionRecordInfo> read_region_index(const std::string& path);

}  // namespace tvp::recording
