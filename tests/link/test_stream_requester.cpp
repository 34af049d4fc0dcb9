#include "tvp/link/stream_requester.hpp"

#include <gtest/gtest.h>

namespace tvp::link {
namespace {

constexpr std::uint16_t kSetInterval = 511;

TEST(StreamRequester, OneAtATimeRetriesUntilAckedAndStopsOnReject) {
  StreamRequester r({{FcStream::attitude, 50}, {FcStream::system_time, 1}});
  auto first = r.due(0);
  ASSERT_TRUE(first);
  EXPECT_EQ(first->stream, FcStream::attitude);
  EXPECT_FALSE(r.due(500'000'000));  // waiting for the ack
  auto again = r.due(1'000'000'000);  // timed out: retried
  ASSERT_TRUE(again);
  EXPECT_EQ(again->stream, FcStream::attitude);
  r.on_ack(FcCommandAck{400, 0});  // another command's ack is ignored
  EXPECT_EQ(r.state(0), StreamRequester::State::sent);
  r.on_ack(FcCommandAck{kSetInterval, 0});
  EXPECT_EQ(r.state(0), StreamRequester::State::accepted);
  auto second = r.due(1'100'000'000);
  ASSERT_TRUE(second);
  EXPECT_EQ(second->stream, FcStream::system_time);
  r.on_ack(FcCommandAck{kSetInterval, 3});  // MAV_RESULT_UNSUPPORTED
  EXPECT_EQ(r.state(1), StreamRequester::State::rejected);
  EXPECT_TRUE(r.done());
  EXPECT_FALSE(r.due(5'000'000'000));
  r.restart();
  EXPECT_FALSE(r.done());
  EXPECT_TRUE(r.due(6'000'000'000));
}

TEST(StreamRequester, GivesUpOnASilentFc) {
  StreamRequester r({{FcStream::altitude, 10}});
  std::int64_t t = 0;
  int sent = 0;
  for (int i = 0; i < 20; ++i, t += StreamRequester::kAckTimeoutNs) sent += r.due(t).has_value();
  EXPECT_EQ(sent, StreamRequester::kMaxAttempts);
  EXPECT_EQ(r.state(0), StreamRequester::State::gave_up);
  EXPECT_TRUE(r.done());
}

TEST(StreamRequester, AStreamAcceptedButNotArrivingIsAskedForAgain) {
  StreamRequester r({{FcStream::attitude, 50}, {FcStream::system_time, 1}});
  ASSERT_EQ(r.due(0)->stream, FcStream::attitude);
  r.on_ack(FcCommandAck{kSetInterval, 0});
  ASSERT_EQ(r.due(1)->stream, FcStream::system_time);
  r.on_ack(FcCommandAck{kSetInterval, 3});  // rejected
  EXPECT_TRUE(r.done());
  EXPECT_TRUE(r.request_again(FcStream::attitude));
  EXPECT_FALSE(r.request_again(FcStream::system_time)) << "a rejected stream waits for restart()";
  EXPECT_FALSE(r.request_again(FcStream::altitude)) << "never requested";
  const auto again = r.due(2);
  ASSERT_TRUE(again);
  EXPECT_EQ(again->stream, FcStream::attitude);
  EXPECT_EQ(r.request(0).rate_hz, 50.0);
}

TEST(StreamRequester, DefaultsCoverWhatThePipelineNeeds) {
  const auto d = default_stream_requests();
  ASSERT_FALSE(d.empty());
  EXPECT_EQ(d[0].stream, FcStream::attitude);
  EXPECT_GE(d[0].rate_hz, 50.0);
  EXPECT_THROW(StreamRequester({{FcStream::vfr_hud, 0.0}}), std::invalid_argument);
}

}  // namespace
}  // namespace tvp::link
