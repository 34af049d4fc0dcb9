// The generic half of every source (device.hpp, handoff.hpp): newest frame wins under a slow
// consumer, drops are counted, no frame is torn, losses and stalls are reported once and
// the device is reopened with backoff, held frames delay the reopen, and the steady state
// does not allocate.
#include <algorithm>
#include <atomic>
#include <mutex>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "alloc_counter.hpp"
#include "fake_device.hpp"
#include "tvp/capture/device.hpp"
#include "tvp/capture/handoff.hpp"

namespace tvp::capture {
namespace {

using namespace std::chrono_literals;
using testing::FakeDevice;
using testing::FakeScript;

/// Collects log lines; thread-safe (the capture thread logs).
struct LogRecorder {
  std::mutex m;
  std::vector<std::string> lines;
  Logger logger() {
    return Logger([this](LogLevel, std::string_view, std::string_view msg) {
      const std::lock_guard lock(m);
      lines.emplace_back(msg);
    });
  }
  int count(const std::string& needle) {
    const std::lock_guard lock(m);
    return static_cast<int>(std::count_if(lines.begin(), lines.end(),
                                          [&](const std::string& l) { return l.find(needle) != std::string::npos; }));
  }
};

/// Consumes until n frames arrived after a loss; counts the device_lost statuses.
int losses_until_frames_after(FrameSource& source, int n) {
  Frame f;
  int lost = 0, after = 0;
  while (after < n) {
    const Status s = source.next(f, std::chrono::seconds(3));
    EXPECT_TRUE(s == Status::ok || s == Status::device_lost || s == Status::timeout) << to_string(s);
    if (s != Status::ok && s != Status::device_lost && s != Status::timeout) break;
    if (s == Status::device_lost) ++lost;
    if (s == Status::ok && lost > 0) ++after;
  }
  return lost;
}

SourceOptions fast_reopen(std::chrono::milliseconds stall = 1000ms) {
  SourceOptions o;
  o.stall_timeout = stall;
  o.reopen.initial = 1ms;
  o.reopen.max = 8ms;
  return o;
}

bool all_bytes(const Frame& f, std::uint8_t value) {
  const LumaView& v = f.luma();
  for (int r = 0; r < v.height_px; ++r)
    for (int c = 0; c < v.width_px; ++c)
      if (v.row(r)[c] != value) return false;
  return true;
}

TEST(HandoffMailbox, NewestWinsAndDropsAreCounted) {
  HandoffMailbox box;
  FrameData a, b, c;
  a.slot = 0, a.sequence = 10;
  b.slot = 1, b.sequence = 11;
  c.slot = 2, c.sequence = 14;
  EXPECT_FALSE(box.publish(a).has_value());
  const auto displaced = box.publish(b);
  ASSERT_TRUE(displaced.has_value());
  EXPECT_EQ(displaced->slot, 0u);  // the older frame goes back to the producer
  FrameData got;
  std::uint32_t dropped = 0;
  ASSERT_EQ(box.take(got, dropped, 0ns), Status::ok);
  EXPECT_EQ(got.sequence, 11u);
  EXPECT_EQ(dropped, 1u);
  EXPECT_EQ(box.held(), 1);
  EXPECT_EQ(box.take(got, dropped, 1ms), Status::timeout);
  EXPECT_FALSE(box.publish(c, 2).has_value());  // two lost in the driver
  ASSERT_EQ(box.take(got, dropped, 0ns), Status::ok);
  EXPECT_EQ(dropped, 2u);
  box.taken_released();
  box.taken_released();
  EXPECT_TRUE(box.wait_all_released(0ns));
  // A loss discards the waiting frame and is reported once.
  EXPECT_FALSE(box.publish(a).has_value());
  const auto stale = box.post_loss();
  ASSERT_TRUE(stale.has_value());
  EXPECT_EQ(box.take(got, dropped, 0ns), Status::device_lost);
  EXPECT_EQ(box.take(got, dropped, 0ns), Status::timeout);
  box.post_final(Status::end_of_stream);
  EXPECT_EQ(box.take(got, dropped, 0ns), Status::end_of_stream);
  EXPECT_EQ(box.take(got, dropped, 0ns), Status::end_of_stream);
  EXPECT_EQ(box.dropped_handoff(), 1u);
  EXPECT_EQ(box.delivered(), 2u);
}

TEST(ThreadedSource, SlowConsumerGetsTheNewestFrameWithDropsCountedAndNoTornFrame) {
  FakeScript script;
  script.interval = 1ms;  // camera at ~1 kHz, consumer at ~100 Hz
  auto dev = std::make_unique<FakeDevice>(script);
  FakeDevice* fake = dev.get();
  const auto violations = fake->violations();
  LogRecorder rec;
  auto source = make_threaded_source(std::move(dev), rec.logger(), fast_reopen());
  Frame f;
  std::int64_t last_seq = -1;
  std::uint64_t dropped_total = 0;
  int delivered = 0;
  for (int i = 0; i < 40; ++i) {
    const int produced_before = fake->produced();
    ASSERT_EQ(source->next(f, 2s), Status::ok);
    // Newest wins: at most the one frame in flight in the capture thread is newer.
    EXPECT_GE(static_cast<int>(f.sequence()), produced_before - 2);
    EXPECT_GT(static_cast<std::int64_t>(f.sequence()), last_seq);
    if (last_seq >= 0) {
      EXPECT_EQ(f.dropped_before(), f.sequence() - last_seq - 1);
    }
    dropped_total += f.dropped_before();
    last_seq = f.sequence();
    ++delivered;
    const auto value = static_cast<std::uint8_t>(f.sequence() & 0xff);
    ASSERT_TRUE(all_bytes(f, value)) << "torn on delivery, frame " << f.sequence();
    std::this_thread::sleep_for(10ms);  // the slow consumer reads the frame meanwhile
    ASSERT_TRUE(all_bytes(f, value)) << "overwritten while held, frame " << f.sequence();
    EXPECT_EQ(f.t_ns(), 1'000'000'000 + static_cast<std::int64_t>(f.sequence()) * 1'000'000);
  }
  f.release();
  const SourceStats st = source->stats();
  EXPECT_GT(dropped_total, 0u) << "the consumer was 10x slower than the camera";
  EXPECT_EQ(st.dropped_driver, 0u);
  EXPECT_GE(st.dropped_handoff, dropped_total);  // plus any after the last take
  EXPECT_EQ(st.frames_delivered, static_cast<std::uint64_t>(delivered));
  // Every captured frame was delivered, dropped, or is still waiting (at most one).
  EXPECT_LE(st.frames_captured - st.frames_delivered - st.dropped_handoff, 1u);
  EXPECT_EQ(st.losses, 0u);
  source.reset();
  EXPECT_EQ(violations->load(), 0);
}

TEST(ThreadedSource, SteadyStateDoesNotAllocate) {
  FakeScript script;
  script.interval = 200us;
  auto source = make_threaded_source(std::make_unique<FakeDevice>(script), Logger([](auto, auto, auto) {}),
                                     fast_reopen());
  Frame f;
  for (int i = 0; i < 5; ++i) ASSERT_EQ(source->next(f, 2s), Status::ok);  // warm up
  const long before = tvp_test_allocation_count();
  for (int i = 0; i < 200; ++i) ASSERT_EQ(source->next(f, 2s), Status::ok);
  EXPECT_EQ(tvp_test_allocation_count() - before, 0) << "next(), release and the capture thread's loop";
}

TEST(ThreadedSource, DeviceLossIsReportedOnceLoggedOnceAndReopened) {
  FakeScript script;
  script.lose_at = 20;
  script.failed_reopens = 3;
  auto dev = std::make_unique<FakeDevice>(script);
  FakeDevice* fake = dev.get();
  const auto violations = fake->violations();
  LogRecorder rec;
  auto source = make_threaded_source(std::move(dev), rec.logger(), fast_reopen());
  EXPECT_EQ(losses_until_frames_after(*source, 10), 1);
  const SourceStats st = source->stats();
  EXPECT_EQ(st.losses, 1u);
  EXPECT_EQ(st.reopens, 1u);
  EXPECT_TRUE(st.streaming);
  // The last problem: the reopen failures after the loss.
  EXPECT_EQ(source->last_error(), "fake0: no such device node");
  EXPECT_EQ(rec.count("lost (device gone"), 1);
  EXPECT_EQ(rec.count("reopen failed"), 1) << "three failures with one reason are one line";
  EXPECT_EQ(rec.count("recovered after 4 reopen attempt"), 1);
  EXPECT_EQ(fake->opens(), 5);  // first open, three failures, the reopen
  source.reset();
  EXPECT_EQ(violations->load(), 0);
}

TEST(ThreadedSource, StallIsALoss) {
  FakeScript script;
  script.stall_from = 10;
  LogRecorder rec;
  auto source = make_threaded_source(std::make_unique<FakeDevice>(script), rec.logger(), fast_reopen(100ms));
  EXPECT_EQ(losses_until_frames_after(*source, 5), 1);
  EXPECT_EQ(rec.count("stalled: no frame for"), 1);
}

TEST(ThreadedSource, AStallThatOutlivesReopensIsOneEvent) {
  FakeScript script;
  script.stall_from = 10;
  script.stall_reopens = 4;  // reopened three times into the same stall, cured by the fourth
  auto dev = std::make_unique<FakeDevice>(script);
  FakeDevice* fake = dev.get();
  const auto violations = fake->violations();
  LogRecorder rec;
  auto source = make_threaded_source(std::move(dev), rec.logger(), fast_reopen(100ms));
  EXPECT_EQ(losses_until_frames_after(*source, 5), 1);
  EXPECT_EQ(fake->closes(), 4);
  EXPECT_EQ(rec.count("lost (stalled"), 1);
  EXPECT_EQ(rec.count("recovered after 4 reopen attempt"), 1);
  EXPECT_EQ(source->stats().losses, 1u);
  EXPECT_EQ(source->stats().reopens, 1u);
  source.reset();
  EXPECT_EQ(violations->load(), 0);
}

TEST(ThreadedSource, AHeldFrameDelaysTheCloseUntilReleased) {
  FakeScript script;
  script.lose_at = 3;
  auto dev = std::make_unique<FakeDevice>(script);
  FakeDevice* fake = dev.get();
  const auto violations = fake->violations();
  auto source = make_threaded_source(std::move(dev), Logger([](auto, auto, auto) {}), fast_reopen());
  Frame held;
  ASSERT_EQ(source->next(held, 2s), Status::ok);
  Frame f;
  Status s;
  do {
    s = source->next(f, 2s);
  } while (s == Status::ok);
  ASSERT_EQ(s, Status::device_lost);
  std::this_thread::sleep_for(100ms);
  EXPECT_EQ(fake->closes(), 0) << "the device must not close (unmap) while a frame is held";
  held.release();
  ASSERT_EQ(source->next(f, 2s), Status::ok);
  EXPECT_EQ(fake->closes(), 1);
  f.release();
  source.reset();
  EXPECT_EQ(violations->load(), 0);
}

TEST(ThreadedSource, EndOfStreamAndUnrecoverableFailureAreSticky) {
  {
    FakeScript script;
    script.end_after = 5;
    auto source = make_threaded_source(std::make_unique<FakeDevice>(script), Logger([](auto, auto, auto) {}),
                                       fast_reopen());
    Frame f;
    int frames = 0;
    Status s;
    while ((s = source->next(f, 2s)) == Status::ok) ++frames;
    EXPECT_EQ(s, Status::end_of_stream);
    EXPECT_EQ(source->next(f, 0ns), Status::end_of_stream);
    EXPECT_LE(frames, 5);
    EXPECT_GE(frames, 1);
  }
  {
    FakeScript script;
    script.unrecoverable_after = 2;
    auto source = make_threaded_source(std::make_unique<FakeDevice>(script), Logger([](auto, auto, auto) {}),
                                       fast_reopen());
    Frame f;
    Status s;
    while ((s = source->next(f, 2s)) == Status::ok) {
    }
    EXPECT_EQ(s, Status::failed);
    EXPECT_EQ(source->next(f, 0ns), Status::failed);
  }
}

TEST(ThreadedSource, TooManyHeldFramesIsAStatusNotAStarvedDevice) {
  FakeScript script;
  script.slots = 4;  // max_outstanding 3: two for the consumer, one for the mailbox
  auto source = make_threaded_source(std::make_unique<FakeDevice>(script), Logger([](auto, auto, auto) {}),
                                     fast_reopen());
  EXPECT_EQ(source->info().max_held, 2);
  Frame a, b, c;
  ASSERT_EQ(source->next(a, 2s), Status::ok);
  ASSERT_EQ(source->next(b, 2s), Status::ok);
  EXPECT_EQ(source->next(c, 2s), Status::too_many_held);
  a.release();
  EXPECT_EQ(source->next(c, 2s), Status::ok);
}

TEST(ThreadedSource, FirstOpenFailureThrowsTheDevicesReason) {
  FakeScript script;
  script.first_open_fails = true;
  try {
    make_threaded_source(std::make_unique<FakeDevice>(script), Logger([](auto, auto, auto) {}), fast_reopen());
    FAIL() << "expected CaptureError";
  } catch (const CaptureError& e) {
    EXPECT_STREQ(e.what(), "fake0: no such device node");
  }
}

TEST(DirectSource, DeliversEveryFrameInOrder) {
  FakeScript script;
  script.interval = 0us;
  script.end_after = 50;
  auto dev = std::make_unique<FakeDevice>(script);
  FakeDevice* fake = dev.get();
  const auto violations = fake->violations();
  auto source = make_direct_source(std::move(dev), Logger([](auto, auto, auto) {}));
  Frame f;
  std::uint32_t expect = 0;
  Status s;
  while ((s = source->next(f, 1s)) == Status::ok) {
    EXPECT_EQ(f.sequence(), expect++);
    EXPECT_EQ(f.dropped_before(), 0u);
    EXPECT_TRUE(all_bytes(f, static_cast<std::uint8_t>(f.sequence() & 0xff)));
  }
  EXPECT_EQ(s, Status::end_of_stream);
  EXPECT_EQ(expect, 50u);
  EXPECT_EQ(source->stats().frames_delivered, 50u);
  source.reset();
  EXPECT_EQ(violations->load(), 0);
}

}  // namespace
}  // namespace tvp::capture
