// The run loop shared by tvpd and tvp-replay: when a frame is released, which samples it
// sees, and that a session recorded with its receive and processing times replays to the
// same fixes, bit for bit.
#include "tvp/runloop/playback.hpp"
#include "tvp/runloop/run_loop.hpp"

#include <cstring>
#include <random>

#include <gtest/gtest.h>

#include "tvp/config/config.hpp"
#include "tvp/recording/recording.hpp"

namespace tvp::runloop {
namespace {

constexpr std::int64_t kMs = 1'000'000;

config::Config small_config() { return config::load_string("[camera]\nwidth_px = 64\nheight_px = 48\n", "t", ""); }

TEST(RunLoop, AFrameWaitsUntilCoveredStaleOrItsDeadline) {
  const config::Config cfg = small_config();
  pipeline::Pipeline pipe(cfg);
  LoopParams p;
  p.latency_ns = 0;
  p.max_gap_ns = 100 * kMs;
  p.wait_ns = 30 * kMs;
  RunLoop loop(pipe, p);
  const std::int64_t t = 1000 * kMs;
  EXPECT_EQ(loop.ready(t, t), Release::stale) << "no attitude at all: nothing to wait for";
  ASSERT_TRUE(loop.feed(AttitudeSample{t - 10 * kMs, 0, 0, 0}, t - 9 * kMs));
  EXPECT_EQ(loop.ready(t, t), Release::wait);
  EXPECT_EQ(loop.ready(t, t + 29 * kMs), Release::wait);
  EXPECT_EQ(loop.ready(t, t + 30 * kMs), Release::deadline);
  ASSERT_TRUE(loop.feed(AttitudeSample{t + 10 * kMs, 0, 0, 0}, t + 11 * kMs));
  EXPECT_EQ(loop.ready(t, t + 11 * kMs), Release::covered);
  // The newest sample more than max_gap before the exposure: a later one would leave a gap.
  const std::int64_t late = t + 10 * kMs + 101 * kMs;
  EXPECT_EQ(loop.ready(late, late), Release::stale);
  EXPECT_EQ(loop.deadline_ns(t), t + 30 * kMs);
}

TEST(RunLoop, ReceiveTimesAreNeverBeforeTheLastProcessedFrame) {
  const config::Config cfg = small_config();
  pipeline::Pipeline pipe(cfg);
  RunLoop loop(pipe, loop_params(cfg));
  const cv::Mat grey(48, 64, CV_8UC1, cv::Scalar(128));
  loop.process(grey, 100 * kMs, 150 * kMs);
  // Read by the I/O thread at 140 ms but only drained after frame 1 was processed: recorded
  // as received just after it, which is when the pipeline could first use it.
  const auto fed = loop.feed(AttitudeSample{130 * kMs, 0.1, 0, 0}, 140 * kMs);
  ASSERT_TRUE(fed);
  EXPECT_EQ(fed->rx_ns, 150 * kMs + 1);
  EXPECT_EQ(loop.feed(AttitudeSample{131 * kMs, 0.1, 0, 0}, 160 * kMs)->rx_ns, 160 * kMs);
  loop.process(grey, 133 * kMs, 149 * kMs);  // processing times strictly increase
  EXPECT_EQ(loop.last_proc_ns(), 150 * kMs + 1);
  EXPECT_FALSE(loop.feed(AttitudeSample{170 * kMs, 9.0, 0, 0}, 171 * kMs)) << "implausible roll is not fed";
  const auto h = loop.feed(HeightSample{172 * kMs, 12.3456789}, 173 * kMs);
  ASSERT_TRUE(h);
  EXPECT_EQ(h->hgt.height_m, 12.345679) << "fed as telemetry.csv reads it back";
}

// The model for recordings without receive times: a sample arrives at its time − latency,
// a frame at its exposure time; it is processed when the sample after it arrives.
TEST(Playback, TheModelReleasesAFrameWhenItsTelemetryArrives) {
  const config::Config cfg = small_config();
  pipeline::Pipeline pipe(cfg);
  LoopParams p = loop_params(cfg);
  p.latency_ns = 5 * kMs;
  RunLoop loop(pipe, p);
  recording::TelemetryLog log;
  for (int i = 0; i < 50; ++i) log.attitude.push_back({i * 20 * kMs, 0.01 * i, 0, 0});  // 50 Hz
  for (int i = 0; i < 10; ++i) log.height.push_back({i * 100 * kMs + 3 * kMs, 50.0});
  TelemetryPlayback play(log, p);
  EXPECT_FALSE(play.recorded());
  EXPECT_TRUE(TelemetryPlayback(recording::TelemetryLog{}, p).recorded()) << "no samples: nothing to model";
  // Frame at 110 ms: attitude for 115 ms, bracketed by the sample at 120 ms, which arrives
  // at 120 − 5 = 115 ms.
  EXPECT_EQ(modelled_processing_time(loop, play, 110 * kMs, 110 * kMs), 115 * kMs);
  EXPECT_EQ(pipe.telemetry().attitude_count(), 7U);  // 0 … 120 ms
  EXPECT_EQ(pipe.telemetry().height_count(), 2U);    // 3 and 103 ms: nothing later was fed
  // Telemetry ends at 980 ms: a frame after it is stale at once (no wait).
  EXPECT_EQ(modelled_processing_time(loop, play, 1200 * kMs, 1200 * kMs), 1200 * kMs);
}

// A live session recorded with its times replays to the same fixes, bit for bit: frames of
// the committed landing recording, telemetry delivered with random transport delays and
// frames delivered late by random amounts, processed at random extra delays after release
// (as a loaded processor would); then the recorded times fed through the playback.
TEST(Playback, ARecordedSessionReplaysToTheSameFixes) {
  const std::string dir = TVP_SOURCE_DIR "/tests/golden/landing";
  recording::RecordingReader reader(dir);
  const config::Config cfg = config::load_file(reader.config_path());
  const LoopParams p = loop_params(cfg);
  const recording::TelemetryLog& source = reader.telemetry();

  // --- live: samples in arrival order, frames released by the loop ---------------------
  std::mt19937 rng(5);
  std::uniform_int_distribution<int> transport_us(200, 9000), frame_late_us(0, 40000), busy_us(0, 3000);
  struct Arrival {
    std::int64_t rx;
    bool att;
    std::size_t i;
  };
  std::vector<Arrival> arrivals;
  for (std::size_t i = 0; i < source.attitude.size(); ++i)
    arrivals.push_back({source.attitude[i].t_ns + transport_us(rng) * 1000LL, true, i});
  for (std::size_t i = 0; i < source.height.size(); ++i)
    arrivals.push_back({source.height[i].t_ns + transport_us(rng) * 1000LL, false, i});
  std::sort(arrivals.begin(), arrivals.end(), [](const Arrival& a, const Arrival& b) { return a.rx < b.rx; });

  pipeline::Pipeline live_pipe(cfg);
  RunLoop live(live_pipe, p);
  recording::TelemetryLog rec;  // what the recorder writes (receive order is fine for the playback)
  std::vector<std::int64_t> proc;
  std::vector<Fix> live_fixes;
  std::vector<cv::Mat> frames;
  std::vector<std::int64_t> times;
  std::size_t next = 0;
  auto record = [&](const std::optional<FedSample>& s) {
    if (!s) return;
    if (s->attitude) {
      rec.attitude.push_back(s->att);
      rec.attitude_rx_ns.push_back(s->rx_ns);
    } else {
      rec.height.push_back(s->hgt);
      rec.height_rx_ns.push_back(s->rx_ns);
    }
  };
  cv::Mat grey;
  recording::FrameRow row;
  while (reader.next(grey, row)) {
    frames.push_back(grey.clone());
    times.push_back(row.t_ns);
    std::int64_t now = std::max<std::int64_t>(row.t_ns + frame_late_us(rng) * 1000LL, live.last_proc_ns() + 1);
    for (;;) {
      while (next < arrivals.size() && arrivals[next].rx <= now) {  // the I/O thread's queue, drained
        const Arrival& a = arrivals[next++];
        record(a.att ? live.feed(source.attitude[a.i], a.rx) : live.feed(source.height[a.i], a.rx));
      }
      if (live.ready(row.t_ns, now) != Release::wait) break;
      const std::int64_t wake = next < arrivals.size() ? std::min(arrivals[next].rx, live.deadline_ns(row.t_ns))
                                                       : live.deadline_ns(row.t_ns);
      now = std::max<std::int64_t>(now + 1, wake);
    }
    // The processor is busy a little longer; samples read meanwhile are drained later.
    now += busy_us(rng) * 1000LL;
    proc.push_back(now);
    live_fixes.push_back(live.process(grey, row.t_ns, now).fix);
  }
  ASSERT_EQ(live_fixes.size(), 30U);

  // --- replay: the recorded times ------------------------------------------------------
  pipeline::Pipeline replay_pipe(cfg);
  RunLoop replay(replay_pipe, p);
  TelemetryPlayback play(rec, p);
  ASSERT_TRUE(play.recorded());
  int valid = 0;
  for (std::size_t k = 0; k < frames.size(); ++k) {
    play.feed_until(replay, proc[k]);
    EXPECT_NE(replay.ready(times[k], proc[k]), Release::wait) << k;
    const Fix f = replay.process(frames[k], times[k], proc[k]).fix;
    const Fix& g = live_fixes[k];
    valid += g.valid;
    EXPECT_EQ(f.valid, g.valid) << k;
    EXPECT_EQ(std::memcmp(f.uav_ned_m.data(), g.uav_ned_m.data(), sizeof(double) * 3), 0) << k;
    EXPECT_EQ(f.lat_deg, g.lat_deg) << k;
    EXPECT_EQ(f.sigma_h_m, g.sigma_h_m) << k;
    EXPECT_EQ(f.yaw_rad, g.yaw_rad) << k;
  }
  EXPECT_GT(valid, 25) << "the comparison must cover valid fixes";
}

TEST(RunLoop, AReplacementPipelineGetsTheTelemetryTheOldOneHad) {
  const config::Config cfg = small_config();
  pipeline::Pipeline a(cfg), b(cfg);
  RunLoop loop(a, loop_params(cfg));
  for (int i = 0; i < 20; ++i) loop.feed(AttitudeSample{i * 20 * kMs, 0.001 * i, 0.002 * i, 0.5}, i * 20 * kMs + kMs);
  loop.feed(HeightSample{100 * kMs, 30.0}, 101 * kMs);
  const auto kept = loop.replace_pipeline(b, loop_params(cfg));
  EXPECT_EQ(kept.size(), 21U);
  EXPECT_EQ(b.telemetry().attitude_count(), 20U);
  EXPECT_EQ(b.telemetry().height_count(), 1U);
  EXPECT_EQ(a.telemetry().attitude_at(150 * kMs).attitude.roll_rad, b.telemetry().attitude_at(150 * kMs).attitude.roll_rad);
  EXPECT_EQ(loop.ready(150 * kMs, 150 * kMs), Release::covered);
}

}  // namespace
}  // namespace tvp::runloop
