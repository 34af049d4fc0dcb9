// Serial edge against pseudo-terminals (the stand-in for a UART, as in gpsd's tests).
#include "tvp/serial/serial_port.hpp"
#include "tvp/serial/serial_writer.hpp"

#include <atomic>
#include <chrono>
#include <cstdlib>
#include <fcntl.h>
#include <filesystem>
#include <mutex>
#include <poll.h>
#include <pty.h>
#include <string>
#include <thread>
#include <unistd.h>
#include <vector>

#include <gtest/gtest.h>

namespace tvp::serial {
namespace {

using namespace std::chrono_literals;

struct Pty {
  int master = -1;
  std::string slave_path;
  Pty() {
    int slave = -1;
    char name[128];
    if (::openpty(&master, &slave, name, nullptr, nullptr) != 0) throw std::runtime_error("openpty failed");
    ::close(slave);  // the code under test opens it by path
    slave_path = name;
  }
  ~Pty() { close(); }
  void close() {
    if (master >= 0) ::close(master);
    master = -1;
  }
  // Reads what arrives within timeout.
  std::string read_for(std::chrono::milliseconds timeout, std::size_t want = SIZE_MAX) const {
    std::string out;
    const auto end = std::chrono::steady_clock::now() + timeout;
    while (out.size() < want && std::chrono::steady_clock::now() < end) {
      pollfd p{master, POLLIN, 0};
      if (::poll(&p, 1, 20) <= 0) continue;
      char buf[4096];
      const ssize_t n = ::read(master, buf, sizeof buf);
      if (n <= 0) break;
      out.append(buf, static_cast<std::size_t>(n));
    }
    return out;
  }
};

std::span<const std::uint8_t> bytes(const std::string& s) {
  return {reinterpret_cast<const std::uint8_t*>(s.data()), s.size()};
}

template <typename Pred>
bool wait_until(Pred pred, std::chrono::milliseconds timeout) {
  const auto end = std::chrono::steady_clock::now() + timeout;
  while (std::chrono::steady_clock::now() < end) {
    if (pred()) return true;
    std::this_thread::sleep_for(5ms);
  }
  return pred();
}

TEST(SerialPort, RawEightBitRoundTrip) {
  Pty pty;
  SerialPort port(SerialConfig{pty.slave_path, 115200, false});
  static constexpr char kRaw[] = "$GPGGA\r\n\x00\xff\x11\x13\x03 binary";
  const std::string payload(kRaw, sizeof kRaw - 1);  // CR, LF, NUL, XON/XOFF, ^C: all must pass
  ASSERT_EQ(port.write_some(bytes(payload)), static_cast<ssize_t>(payload.size()));
  EXPECT_EQ(pty.read_for(500ms, payload.size()), payload);  // no CR/LF mapping, no XON/XOFF
  ASSERT_EQ(::write(pty.master, payload.data(), payload.size()), static_cast<ssize_t>(payload.size()));
  std::vector<std::uint8_t> in(64);
  std::string got;
  ASSERT_TRUE(wait_until([&] {
    const ssize_t n = port.read_some(in);
    if (n > 0) got.append(reinterpret_cast<const char*>(in.data()), static_cast<std::size_t>(n));
    return got.size() >= payload.size();
  }, 1000ms));
  EXPECT_EQ(got, payload);
  EXPECT_EQ(port.read_some(in), 0);  // nothing more: would block, returns 0 at once
}

TEST(SerialPort, SecondOpenIsRefused) {
  Pty pty;
  SerialPort first(SerialConfig{pty.slave_path, 57600, true});
  EXPECT_THROW(SerialPort(SerialConfig{pty.slave_path, 57600, false}), std::system_error);
}

TEST(SerialPort, ErrorsNameTheDeviceAndKey) {
  try {
    SerialPort p(SerialConfig{"/dev/tvp-no-such-port", 115200, false});
    FAIL();
  } catch (const std::system_error& e) {
    EXPECT_NE(std::string(e.what()).find("/dev/tvp-no-such-port"), std::string::npos) << e.what();
  }
  EXPECT_THROW(validate(SerialConfig{"/dev/ttyS0", 12345, false}, "nmea"), std::invalid_argument);
  try {
    validate(SerialConfig{"", 115200, false}, "nmea");
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("outputs.nmea.device"), std::string::npos);
  }
  EXPECT_TRUE(baud_supported(921600));
  EXPECT_TRUE(baud_supported(9600));
  EXPECT_FALSE(baud_supported(100000));
}

TEST(SerialWriter, DeliversMessagesAndReadsReplies) {
  Pty pty;
  std::mutex m;
  std::string received;
  SerialWriterConfig cfg;
  cfg.port = SerialConfig{pty.slave_path, 115200, false};
  SerialWriter w(cfg, [&](std::span<const std::uint8_t> b, std::int64_t t_ns) {
    EXPECT_GT(t_ns, 0);
    std::lock_guard lock(m);
    received.append(reinterpret_cast<const char*>(b.data()), b.size());
  });
  ASSERT_TRUE(wait_until([&] { return w.stats().connected; }, 2000ms));
  ASSERT_TRUE(w.push(bytes("one\n")));
  ASSERT_TRUE(w.push(bytes("two\n")));
  EXPECT_EQ(pty.read_for(1000ms, 8), "one\ntwo\n");
  ASSERT_EQ(::write(pty.master, "reply", 5), 5);
  EXPECT_TRUE(wait_until([&] { std::lock_guard lock(m); return received == "reply"; }, 1000ms));
  EXPECT_EQ(w.stats().messages_sent, 2U);
  EXPECT_FALSE(w.push(std::vector<std::uint8_t>(cfg.max_message_bytes + 1)));
  EXPECT_EQ(w.stats().messages_too_big, 1U);
}

TEST(SerialWriter, SlowLineDropsTheOldestNeverBlocks) {
  Pty pty;  // nobody reads the master: the line is "too slow"
  SerialWriterConfig cfg;
  cfg.port = SerialConfig{pty.slave_path, 9600, false};
  cfg.queue_messages = 4;
  cfg.max_message_bytes = 1000;
  SerialWriter w(cfg);
  ASSERT_TRUE(wait_until([&] { return w.stats().connected; }, 2000ms));
  constexpr int kMessages = 400;  // 400 kB: far more than the pty buffer
  const auto t0 = std::chrono::steady_clock::now();
  for (int i = 0; i < kMessages; ++i) {
    std::string msg(999, static_cast<char>('a' + i % 26));
    msg += '\n';
    ASSERT_TRUE(w.push(bytes(msg)));
  }
  const auto push_time = std::chrono::steady_clock::now() - t0;
  EXPECT_LT(push_time, 500ms);  // push never waits for the line
  // now drain: the last message must arrive, many in between must have been dropped
  std::string all;
  for (int i = 0; i < 100 && !(w.flush(0ms) && all.size() % 1000 == 0 && !all.empty()); ++i) all += pty.read_for(50ms);
  all += pty.read_for(50ms);
  const SerialWriterStats st = w.stats();
  EXPECT_GT(st.messages_dropped, 0U);
  EXPECT_EQ(st.messages_sent + st.messages_dropped, static_cast<std::uint64_t>(kMessages));
  ASSERT_GE(all.size(), 1000U);
  EXPECT_EQ(all.size() % 1000, 0U);  // whole messages only
  for (std::size_t m = 0; m + 1000 <= all.size(); m += 1000) {  // partial writes resumed in place
    const std::string_view msg(all.data() + m, 1000);
    ASSERT_EQ(msg.find_first_not_of(msg[0]), 999U) << "message " << m / 1000 << " interleaved";
    ASSERT_EQ(msg[999], '\n');
  }
  EXPECT_EQ(all.back(), '\n');
  EXPECT_EQ(all[all.size() - 2], static_cast<char>('a' + (kMessages - 1) % 26));  // the newest
}

TEST(SerialWriter, ReconnectsAfterThePortDisappears) {
  const auto dir = std::filesystem::temp_directory_path() / ("tvp-serial-" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  const auto link = dir / "fc";
  auto pty = std::make_unique<Pty>();
  std::filesystem::create_symlink(pty->slave_path, link);

  std::mutex m;
  std::vector<std::string> log;
  SerialWriterConfig cfg;
  cfg.port = SerialConfig{link.string(), 115200, false};
  cfg.reopen_initial = 10ms;
  cfg.reopen_max = 80ms;
  SerialWriter w(cfg, {}, [&](std::string_view line) {
    std::lock_guard lock(m);
    log.emplace_back(line);
  });
  ASSERT_TRUE(wait_until([&] { return w.stats().connected; }, 2000ms));
  ASSERT_TRUE(w.push(bytes("before\n")));
  EXPECT_EQ(pty->read_for(1000ms, 7), "before\n");

  // Unplug: the far end closes and the device node goes away for a while.
  pty->close();
  std::filesystem::remove(link);
  ASSERT_TRUE(wait_until([&] { return !w.stats().connected; }, 2000ms));
  for (int i = 0; i < 20; ++i) {  // the pipeline keeps pushing while the port is gone
    w.push(bytes("lost\n"));
    std::this_thread::sleep_for(10ms);  // several reopen attempts fail meanwhile
  }
  // Plug back in (a new pty behind the same name, as udev's by-id links do).
  auto pty2 = std::make_unique<Pty>();
  std::filesystem::create_symlink(pty2->slave_path, link);
  ASSERT_TRUE(wait_until([&] { return w.stats().connected; }, 3000ms));
  ASSERT_TRUE(w.push(bytes("after\n")));
  EXPECT_EQ(pty2->read_for(1000ms, 6), "after\n");

  const SerialWriterStats st = w.stats();
  EXPECT_EQ(st.opens, 2U);
  EXPECT_EQ(st.failures, 1U);
  EXPECT_GE(st.messages_discarded, 20U);
  {
    std::lock_guard lock(m);
    // loss logged once, the failed reopen attempts once, recovery once
    ASSERT_EQ(log.size(), 3U) << (log.empty() ? "" : log[0]);
    EXPECT_NE(log[0].find("lost"), std::string::npos) << log[0];
    EXPECT_NE(log[1].find("retrying"), std::string::npos) << log[1];
    EXPECT_NE(log[2].find("open after"), std::string::npos) << log[2];
  }
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace tvp::serial
