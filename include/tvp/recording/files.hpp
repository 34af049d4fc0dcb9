#pragma once
// The CSV files of a recording directory (docs/conventions.md), typed and strictly validated.
// Readers throw CsvError (a std::runtime_error) with a one-line message naming the file,
// the line and the column; writers produce byte-identical output for identical input.
//
// Decimals written: angles in degrees 9, latitude/longitude 10 (≈ 10 µm), metres 6,
// pixels 4, scores 4.

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "tvp/core/fix.hpp"
#include "tvp/core/telemetry.hpp"
#include "tvp/geometry/geodesy.hpp"
#include "tvp/recording/csv.hpp"

namespace tvp::recording {

// ------------------------------------------------------- frames.csv: index,t_ns[,utc_ns]
//                                    [,sequence,proc_ns,unrecorded_before] (daemon recordings)
struct FrameRow {
  std::int64_t index = 0;  ///< 0, 1, 2, … in video order
  std::int64_t t_ns = 0;   ///< exposure midpoint, CLOCK_MONOTONIC
  /// Optional column utc_ns: the same instant in UTC (Unix time, ns) as the recorder knew
  /// it (the time stamped on what was sent to the flight controller). An empty cell or no
  /// column: not known. tvp-replay stamps the outputs with it (link::UtcSource::recording).
  std::optional<std::int64_t> utc_ns;
  /// Columns a daemon recording adds (tvpd, src/daemon/README.md):
  /// sequence: the capture driver's frame counter (a file source: the frame's index in the
  /// recording it plays);
  std::optional<std::int64_t> sequence;
  /// proc_ns: CLOCK_MONOTONIC when the frame entered the pipeline; every telemetry sample
  /// whose rx_ns is at or before it had been fed to the pipeline, no other (the replay feeds
  /// the same and reproduces the daemon's fixes);
  std::optional<std::int64_t> proc_ns;
  /// unrecorded_before: frames the pipeline processed (their fixes are in fixes.csv) that
  /// the recorder had to drop since the previous row (a slow disk).
  std::optional<std::int64_t> unrecorded_before;
};
/// Indices must be 0, 1, 2, … (the video order) and t_ns strictly increasing; utc_ns, where
/// present, after 1970.
std::vector<FrameRow> read_frames_csv(const std::string& path);
std::vector<FrameRow> parse_frames_csv(const CsvTable& table);
/// Writes the utc_ns column only when some row has one.
void write_frames_csv(const std::string& path, const std::vector<FrameRow>& rows);

// ------------------------------------ telemetry.csv: t_ns,roll_deg,pitch_deg,yaw_deg,baro_alt_m
/// The two flight-controller streams, each in time order, angles converted to radians.
struct TelemetryLog {
  std::vector<AttitudeSample> attitude;
  std::vector<HeightSample> height;  ///< baro_alt_m: UAV height above the take-off platform
  /// Optional column rx_ns (daemon recordings): CLOCK_MONOTONIC when each sample reached the
  /// daemon's pipeline, one per sample of attitude / height; both empty without the column.
  std::vector<std::int64_t> attitude_rx_ns;
  std::vector<std::int64_t> height_rx_ns;
};
/// Rows must be in non-decreasing t_ns; within each stream t_ns strictly increases. An
/// empty cell means "no new value"; roll, pitch and yaw are all present or all empty.
TelemetryLog read_telemetry_csv(const std::string& path);
TelemetryLog parse_telemetry_csv(const CsvTable& table);
/// Merges the two streams in time order; samples of both streams at the same t_ns share a row.
void write_telemetry_csv(const std::string& path, const TelemetryLog& log);

class TelemetryCsvWriter;
/// Writes a whole log through a streaming writer (same rows as write_telemetry_csv).
void write_telemetry(TelemetryCsvWriter& writer, const TelemetryLog& log);

/// Streaming telemetry writer (the daemon records as samples arrive).
class TelemetryCsvWriter {
 public:
  /// rx_column: add the rx_ns column (daemon recordings).
  explicit TelemetryCsvWriter(const std::string& path, bool rx_column = false);
  void write_attitude(const AttitudeSample& s);
  void write_height(const HeightSample& s);
  /// One row with both (either may be absent); rx_ns goes into the rx_ns column (empty cell
  /// when nullopt; ignored without the column).
  void write(std::int64_t t_ns, const AttitudeSample* attitude, const HeightSample* height,
             std::optional<std::int64_t> rx_ns = std::nullopt);
  void flush() { csv_.flush(); }
  void close() { csv_.close(); }

 private:
  CsvWriter csv_;
  bool rx_column_ = false;
};

/// A sample exactly as it reads back from telemetry.csv (angles in degrees with 9 decimals,
/// heights with 6): the daemon feeds its pipeline these values, so that a replay of its
/// recording computes with bit-identical inputs.
AttitudeSample as_recorded(const AttitudeSample& sample);
HeightSample as_recorded(const HeightSample& sample);

// ------ truth.csv / reference tracks: t_ns,north_m,east_m,down_m[,yaw_deg][,lat_deg,lon_deg,alt_m]
/// One reference sample (RTK or the renderer's exact truth). A file has the NED columns,
/// the geodetic columns, or both; the renderer's extra columns are optional.
struct TruthRow {
  std::int64_t t_ns = 0;
  std::optional<Eigen::Vector3d> uav_ned_m;           ///< UAV relative to the target, NED
  std::optional<geometry::GeodeticPoint> geodetic;    ///< UAV, WGS84
  std::optional<double> yaw_rad;
  std::optional<double> roll_rad, pitch_rad;          ///< renderer truth
  /// Renderer truth: whether the target's centre is inside the image, and its exact
  /// projection (distorted pixels; empty cells when behind the camera).
  std::optional<bool> target_visible;
  std::optional<Eigen::Vector2d> target_px;
  std::optional<double> target_size_px;               ///< big target's apparent side, px
};
std::vector<TruthRow> read_truth_csv(const std::string& path);
std::vector<TruthRow> parse_truth_csv(const CsvTable& table);
/// Writes the columns the first row has (all rows must have the same fields).
void write_truth_csv(const std::string& path, const std::vector<TruthRow>& rows);

// ------ fixes.csv: t_ns,valid,north_m,east_m,down_m,lat_deg,lon_deg,alt_m,yaw_deg,sigma_h_m,target,mode
//        + status,sigma_v_m,sigma_yaw_deg,height_m,height_source,score
/// yaw_deg is empty when the fix has no valid yaw. Reading requires the first twelve
/// columns; the extra ones are read when present.
std::vector<Fix> read_fixes_csv(const std::string& path);
std::vector<Fix> parse_fixes_csv(const CsvTable& table);
void write_fixes_csv(const std::string& path, const std::vector<Fix>& fixes);

/// Streaming fixes writer; write() does not allocate in steady state.
class FixesCsvWriter {
 public:
  explicit FixesCsvWriter(const std::string& path);
  void write(const Fix& fix);
  void flush() { csv_.flush(); }
  void close() { csv_.close(); }

 private:
  CsvWriter csv_;
};

/// Parsers for the words written in fixes.csv (to_string in tvp/core/fix.hpp).
std::optional<TargetKind> target_kind_from_string(std::string_view s) noexcept;
std::optional<SearchMode> search_mode_from_string(std::string_view s) noexcept;
std::optional<FixStatus> fix_status_from_string(std::string_view s) noexcept;
std::optional<HeightSource> height_source_from_string(std::string_view s) noexcept;

}  // namespace tvp::recording
