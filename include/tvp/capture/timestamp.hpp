#pragma once
// The timestamp model: from what a backend reports to the frame's exposure midpoint t_ns on
// CLOCK_MONOTONIC (conventions.md: frames and telemetry share that one clock, in ns).
//
// A sensor with a rolling shutter exposes its rows one after another. Row 0 starts at
// t_soe; row r starts r/(H−1) · R later, where R is the readout time from the first row to
// the last (R = 0 for a global shutter); every row is exposed for E. The frame's reference
// instant is the exposure midpoint of the CENTRE row, where the target is most of the time
// and where its pixel position is measured:
//
//     t_mid = t_soe + R/2 + E/2
//
// What each backend stamps, and how it is turned into t_mid:
//   - V4L2 buffer with V4L2_BUF_FLAG_TIMESTAMP_MONOTONIC and V4L2_BUF_FLAG_TSTAMP_SRC_SOE:
//     the start of exposure of the first row        → t_mid = t + R/2 + E/2
//   - V4L2 buffer with TIMESTAMP_MONOTONIC and TSTAMP_SRC_EOF (the uAPI's default source):
//     the last row read out, t_soe + R + E          → t_mid = t − R/2 − E/2
//     (EOF − R − E/2 would be the midpoint of the TOP row; the centre row is exposed R/2
//     later, up to ~15 ms for a 30 fps rolling shutter; with R = 0 the two agree)
//   - V4L2 buffer whose timestamp is not CLOCK_MONOTONIC (TIMESTAMP_UNKNOWN, or COPY from a
//     memory-to-memory device): the CLOCK_MONOTONIC time of VIDIOC_DQBUF, treated as the
//     end of frame; the driver-to-user latency is not modelled (its constant part belongs
//     to [telemetry] latency_ms). The backend logs this once.
//   - libcamera: controls::SensorTimestamp, documented as the start of exposure of the
//     first row → t_mid = t + R/2 + E/2, with E from the per-frame controls::ExposureTime
//     metadata. libcamera documents SensorTimestamp on CLOCK_BOOTTIME but fills it from
//     the V4L2 buffer timestamp (CLOCK_MONOTONIC); the two differ only by time spent in
//     suspend, which an airborne board never does.
//   - file: the recording's frames.csv t_ns, already an exposure midpoint (on the clock of
//     the machine that recorded it).
//
// E, the exposure time: read back from the device where it has a control for it (V4L2
// V4L2_CID_EXPOSURE_ABSOLUTE in 100 µs units, read after setting and, with automatic
// exposure, again once a second; libcamera ExposureTime per frame), else the configured
// fixed exposure_us, else unknown (automatic exposure the device does not report): E = 0,
// an error of at most half the exposure, logged once by the backend.
// R, the readout time: [capture] readout_us from the sensor's datasheet (line time × rows),
// 0 when unknown or for a global shutter.

#include <cstdint>
#include <optional>

namespace tvp::capture {

/// What instant of the exposure a backend's raw stamp marks.
enum class StampEvent : std::uint8_t {
  start_of_exposure,  ///< first row starts exposing (V4L2 TSTAMP_SRC_SOE, libcamera SensorTimestamp)
  end_of_frame,       ///< last row read out (V4L2 TSTAMP_SRC_EOF)
  dequeue,            ///< no device stamp: CLOCK_MONOTONIC at dequeue, treated as end_of_frame
};

const char* to_string(StampEvent e) noexcept;

/// The exposure midpoint of the centre row, ns (see the model above). exposure_ns = E,
/// readout_ns = R; both >= 0.
constexpr std::int64_t exposure_midpoint_ns(StampEvent event, std::int64_t stamp_ns, std::int64_t exposure_ns,
                                            std::int64_t readout_ns) noexcept {
  const std::int64_t half = (exposure_ns + readout_ns) / 2;
  return event == StampEvent::start_of_exposure ? stamp_ns + half : stamp_ns - half;
}

/// E for the model, µs: the device's read-back value when it has one, else the configured
/// fixed exposure (0 in the configuration = automatic), else 0 = unknown.
constexpr std::int64_t model_exposure_us(std::optional<std::int64_t> device_us, std::int64_t configured_us) noexcept {
  if (device_us && *device_us > 0) return *device_us;
  return configured_us > 0 ? configured_us : 0;
}

/// A struct timeval / timespec pair as ns.
constexpr std::int64_t timeval_ns(std::int64_t sec, std::int64_t usec) noexcept {
  return sec * 1'000'000'000 + usec * 1'000;
}

/// CLOCK_MONOTONIC now, ns.
std::int64_t monotonic_now_ns() noexcept;

}  // namespace tvp::capture
