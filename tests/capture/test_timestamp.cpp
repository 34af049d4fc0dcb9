// The timestamp model (timestamp.hpp): every backend's stamp, for a simulated rolling-shutter
// sensor whose exposure times are known exactly, must land on the centre row's midpoint.
#include "tvp/capture/timestamp.hpp"

#include <linux/videodev2.h>

#include <gtest/gtest.h>

#include "tvp/capture/v4l2.hpp"

namespace tvp::capture {
namespace {

/// A sensor with H rows, row r starting r/(H−1)·R after row 0, each exposed for E.
struct RollingShutter {
  std::int64_t t_soe_ns;     // row 0 starts exposing
  std::int64_t exposure_ns;  // E
  std::int64_t readout_ns;   // R, first row to last
  int rows;

  std::int64_t row_start(int r) const { return t_soe_ns + readout_ns * r / (rows - 1); }
  std::int64_t row_mid(int r) const { return row_start(r) + exposure_ns / 2; }
  std::int64_t start_of_exposure() const { return t_soe_ns; }
  std::int64_t end_of_frame() const { return row_start(rows - 1) + exposure_ns; }  // last row read out
};

TEST(TimestampModel, SoeAndEofStampsGiveTheCentreRowsExposureMidpoint) {
  for (const RollingShutter s : {RollingShutter{5'000'000'000, 8'000'000, 25'000'000, 1081},  // 8 ms, 25 ms readout
                                 RollingShutter{7'000'000'000, 100'000, 0, 1080},            // global shutter
                                 RollingShutter{9'000'000'000, 33'000'000, 30'000'000, 721}}) {
    const std::int64_t centre = s.row_mid((s.rows - 1) / 2);
    EXPECT_EQ(exposure_midpoint_ns(StampEvent::start_of_exposure, s.start_of_exposure(), s.exposure_ns, s.readout_ns),
              centre);
    EXPECT_EQ(exposure_midpoint_ns(StampEvent::end_of_frame, s.end_of_frame(), s.exposure_ns, s.readout_ns), centre);
    // The dequeue time is treated as an end-of-frame stamp.
    EXPECT_EQ(exposure_midpoint_ns(StampEvent::dequeue, s.end_of_frame(), s.exposure_ns, s.readout_ns), centre);
  }
}

TEST(TimestampModel, ExplicitNumbers) {
  // SOE 1.000 s, E = 10 ms, R = 20 ms: centre row mid = 1.000 + 0.010 + 0.005 = 1.015 s.
  EXPECT_EQ(exposure_midpoint_ns(StampEvent::start_of_exposure, 1'000'000'000, 10'000'000, 20'000'000), 1'015'000'000);
  // EOF 1.030 s for the same frame (SOE + R + E): the same instant.
  EXPECT_EQ(exposure_midpoint_ns(StampEvent::end_of_frame, 1'030'000'000, 10'000'000, 20'000'000), 1'015'000'000);
  // Exposure unknown, global shutter: the stamp itself.
  EXPECT_EQ(exposure_midpoint_ns(StampEvent::end_of_frame, 42, 0, 0), 42);
  EXPECT_EQ(timeval_ns(3, 250'000), 3'250'000'000);
}

TEST(TimestampModel, ExposureComesFromTheDeviceThenTheConfigurationElseUnknown) {
  EXPECT_EQ(model_exposure_us(std::int64_t{1200}, 2000), 1200);  // read back wins
  EXPECT_EQ(model_exposure_us(std::nullopt, 2000), 2000);        // no control: configured
  EXPECT_EQ(model_exposure_us(std::int64_t{0}, 2000), 2000);     // control reads 0: configured
  EXPECT_EQ(model_exposure_us(std::nullopt, 0), 0);              // automatic, unreported: unknown
}

TEST(TimestampModel, V4l2BufferFlags) {
  EXPECT_EQ(v4l2::stamp_event(V4L2_BUF_FLAG_TIMESTAMP_MONOTONIC | V4L2_BUF_FLAG_TSTAMP_SRC_SOE),
            StampEvent::start_of_exposure);
  EXPECT_EQ(v4l2::stamp_event(V4L2_BUF_FLAG_TIMESTAMP_MONOTONIC | V4L2_BUF_FLAG_TSTAMP_SRC_EOF),
            StampEvent::end_of_frame);
  // EOF is the uAPI's zero value: a driver that sets no source flag means end of frame.
  EXPECT_EQ(v4l2::stamp_event(V4L2_BUF_FLAG_TIMESTAMP_MONOTONIC | V4L2_BUF_FLAG_MAPPED | V4L2_BUF_FLAG_DONE),
            StampEvent::end_of_frame);
  EXPECT_EQ(v4l2::stamp_event(V4L2_BUF_FLAG_TIMESTAMP_UNKNOWN), StampEvent::dequeue);
  EXPECT_EQ(v4l2::stamp_event(V4L2_BUF_FLAG_TIMESTAMP_COPY | V4L2_BUF_FLAG_TSTAMP_SRC_SOE), StampEvent::dequeue);
}

TEST(TimestampModel, MonotonicClockAdvances) {
  const std::int64_t a = monotonic_now_ns();
  const std::int64_t b = monotonic_now_ns();
  EXPECT_GT(a, 0);
  EXPECT_GE(b, a);
}

}  // namespace
}  // namespace tvp::capture
