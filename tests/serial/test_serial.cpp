// Serial edge against pseudo-terminals (the stand-in for a UART, as in gpsd's tests).
#include "tvp/serial/serial_link.hpp"
#include "tvp/serial/serial_port.hpp"
#include "tvp/serial/serial_writer.hpp"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdlib>
#include <ctime>
#include <fcntl.h>
#include <filesystem>
#include <fstream>
#include <mutex>
#include <poll.h>
#include <pthread.h>
#include <pty.h>
#include <string>
#include <sys/resource.h>
#include <sys/wait.h>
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
  std::string received;
  SerialWriterConfig cfg;
  cfg.port = SerialConfig{pty.slave_path, 115200, false};
  SerialWriter w(cfg);
  ASSERT_TRUE(wait_until([&] { return w.stats().connected; }, 2000ms));
  ASSERT_TRUE(w.push(bytes("one\n")));
  ASSERT_TRUE(w.push(bytes("two\n")));
  EXPECT_EQ(pty.read_for(1000ms, 8), "one\ntwo\n");
  ASSERT_EQ(::write(pty.master, "reply", 5), 5);
  EXPECT_TRUE(wait_until([&] {
    std::uint8_t b[64];
    std::int64_t t_ns = 0;
    const std::size_t n = w.read(b, t_ns);
    if (n > 0) {
      EXPECT_GT(t_ns, 0);
      received.append(reinterpret_cast<const char*>(b), n);
    }
    return received == "reply";
  }, 1000ms));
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

  SerialWriterConfig cfg;
  cfg.port = SerialConfig{link.string(), 115200, false};
  cfg.reopen_initial = 10ms;
  cfg.reopen_max = 80ms;
  SerialWriter w(cfg);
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
    const std::vector<std::string> log = w.take_log();
    // loss logged once, the failed reopen attempts once, recovery once
    ASSERT_EQ(log.size(), 3U) << (log.empty() ? "" : log[0]);
    EXPECT_NE(log[0].find("lost"), std::string::npos) << log[0];
    EXPECT_NE(log[1].find("retrying"), std::string::npos) << log[1];
    EXPECT_NE(log[2].find("open after"), std::string::npos) << log[2];
  }
  std::filesystem::remove_all(dir);
}


// Runs body in a forked child (process-wide limits must not touch the test runner) and
// returns its exit code; the child reports what went wrong on stderr.
template <typename Body>
int in_child(Body body) {
  const pid_t pid = ::fork();
  if (pid == 0) ::_exit(body());
  int status = 0;
  ::waitpid(pid, &status, 0);
  return WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
}

int open_fd_count() {
  int n = 0;
  for ([[maybe_unused]] const auto& e : std::filesystem::directory_iterator("/proc/self/fd")) ++n;
  return n;
}

// A poll() that fails with something other than EINTR must not be retried at once: the old
// loop spun a core and logged one line per failure. EINVAL is provoked by lowering
// RLIMIT_NOFILE below the loop's nfds (2: the wake-up eventfd and the port).
TEST(SerialWriter, FailingPollBacksOffLogsOnceAndRecovers) {
  const int rc = in_child([]() -> int {
    Pty pty;
    SerialWriterConfig cfg;
    cfg.port = SerialConfig{pty.slave_path, 115200, false};
    SerialWriter w(cfg);
    if (!wait_until([&] { return w.stats().connected; }, 2000ms)) return 10;
    rlimit old{};
    ::getrlimit(RLIMIT_NOFILE, &old);
    rlimit low = old;
    low.rlim_cur = 1;
    if (::setrlimit(RLIMIT_NOFILE, &low) != 0) return 11;
    std::this_thread::sleep_for(1000ms);
    const std::uint64_t failures = w.stats().poll_failures;
    ::setrlimit(RLIMIT_NOFILE, &old);
    // A spinning loop fails millions of times a second; the backoff (1 ms doubling to
    // 100 ms) about 16 times.
    if (failures < 3 || failures > 50) {
      std::fprintf(stderr, "poll failures in 1 s: %llu (want 3..50)\n", static_cast<unsigned long long>(failures));
      return 12;
    }
    if (!w.push(bytes("after\n"))) return 13;
    if (pty.read_for(2000ms, 6) != "after\n") return 14;
    std::vector<std::string> log;
    int failed_lines = 0, recovered_lines = 0;
    wait_until([&] {
      for (auto& l : w.take_log()) {
        failed_lines += l.find("poll failed (Invalid argument)") != std::string::npos;
        recovered_lines += l.find("poll works again after") != std::string::npos;
        log.push_back(std::move(l));
      }
      return recovered_lines > 0;
    }, 2000ms);
    if (failed_lines != 1 || recovered_lines != 1) {
      for (const auto& l : log) std::fprintf(stderr, "log: %s\n", l.c_str());
      return 15;
    }
    return 0;
  });
  EXPECT_EQ(rc, 0) << "see the child's stderr above";
}

// The wake-up descriptor is owned (UniqueFd): when the I/O thread cannot start, the
// constructor throws and leaves no descriptor behind. The thread is made to fail by asking
// for a 1 GiB default stack under an address-space limit only slightly above what the
// process uses.
TEST(SerialWriter, NoDescriptorLeaksWhenTheThreadCannotStart) {
#ifdef TVP_UNDER_EMULATION
  GTEST_SKIP() << "under qemu-user RLIMIT_AS cannot make the thread's stack allocation fail";
#endif
  const int rc = in_child([]() -> int {
    Pty pty;
    SerialWriterConfig cfg;
    cfg.port = SerialConfig{pty.slave_path, 115200, false};
    pthread_attr_t attr;
    ::pthread_attr_init(&attr);
    ::pthread_attr_setstacksize(&attr, std::size_t{1} << 30);
    if (::pthread_setattr_default_np(&attr) != 0) return 20;
    long vm_kb = 0;
    std::ifstream status("/proc/self/status");
    for (std::string line; std::getline(status, line);)
      if (line.rfind("VmSize:", 0) == 0) vm_kb = std::strtol(line.c_str() + 7, nullptr, 10);
    const int before = open_fd_count();
    rlimit old{};
    ::getrlimit(RLIMIT_AS, &old);
    rlimit low = old;
    low.rlim_cur = static_cast<rlim_t>(vm_kb + 64 * 1024) * 1024;  // 64 MiB headroom
    if (::setrlimit(RLIMIT_AS, &low) != 0) return 21;
    bool threw = false;
    try {
      SerialWriter w(cfg);
    } catch (const std::system_error&) {
      threw = true;
    }
    ::setrlimit(RLIMIT_AS, &old);
    if (!threw) return 22;
    const int after = open_fd_count();
    if (after != before) {
      std::fprintf(stderr, "open descriptors before %d, after the failed constructor %d\n", before, after);
      return 23;
    }
    return 0;
  });
  EXPECT_EQ(rc, 0) << "see the child's stderr above";
}

// close() of a tty waits for unsent output (up to 30 s on a UART with RTS/CTS and CTS low).
// SerialPort drops it first. The pty stand-in for a blocked line: the master's input queue
// is filled (nobody reads it), so further bytes wait in the pty's transmit buffer, as they
// would wait in a UART's with CTS low. None of them may reach the far end after close.
TEST(SerialPort, ClosingDropsUnsentOutputAndDoesNotWait) {
  Pty pty;
  std::chrono::steady_clock::duration close_time{};
  ssize_t unsent = 0;
  {
    SerialPort port(SerialConfig{pty.slave_path, 9600, true});
    const std::string fill(4096, 'a');
    ssize_t filled = 0;
    for (int i = 0; i < 100 && filled < static_cast<ssize_t>(fill.size()); ++i) {
      const ssize_t n = port.write_some(bytes(fill.substr(static_cast<std::size_t>(filled))));
      ASSERT_GE(n, 0);
      filled += n;
      std::this_thread::sleep_for(5ms);
    }
    std::this_thread::sleep_for(50ms);  // the master's input queue is full now
    unsent = port.write_some(bytes(std::string(2000, 'x')));
    ASSERT_GT(unsent, 0) << "the pty took no bytes beyond its full input queue";
    const auto t0 = std::chrono::steady_clock::now();
    port.close();
    close_time = std::chrono::steady_clock::now() - t0;
  }
  EXPECT_LT(close_time, 200ms);
  ::fcntl(pty.master, F_SETFL, ::fcntl(pty.master, F_GETFL) | O_NONBLOCK);
  std::string got;
  for (int i = 0; i < 50; ++i) {
    char buf[4096];
    const ssize_t n = ::read(pty.master, buf, sizeof buf);
    if (n > 0) {
      got.append(buf, static_cast<std::size_t>(n));
      continue;
    }
    std::this_thread::sleep_for(5ms);
  }
  EXPECT_GT(got.size(), 0U) << "the bytes the far end had already received are its own";
  EXPECT_EQ(std::count(got.begin(), got.end(), 'x'), 0)
      << unsent << " bytes were unsent at close; some still reached the far end";
}

// A 0-byte read after POLLIN is not a hang-up (the old writer closed the port on the first
// one); a hang-up is POLLHUP/POLLERR/EIO. Only a run of kMaxEmptyReads, which would spin the
// loop, counts as a dead line.
TEST(SerialLink, EmptyReadAfterPollInIsNotAHangUp) {
  Pty pty;
  SerialLinkConfig cfg;
  cfg.port = SerialConfig{pty.slave_path, 115200, false};
  SerialLink link(cfg);
  link.service(1);
  ASSERT_TRUE(link.stats().connected);
  link.on_poll(POLLIN, 2);  // readable, but nothing there
  EXPECT_TRUE(link.stats().connected);
  EXPECT_EQ(link.stats().empty_reads, 1U);
  EXPECT_EQ(link.stats().failures, 0U);
  ASSERT_EQ(::write(pty.master, "x", 1), 1);
  std::uint8_t b[8];
  std::int64_t rx_ns = 0;
  ASSERT_TRUE(wait_until([&] {
    pollfd p{link.fd(), POLLIN, 0};
    if (::poll(&p, 1, 10) > 0) link.on_poll(p.revents, 3);
    return link.read(b, rx_ns) == 1;
  }, 1000ms));
  EXPECT_EQ(b[0], 'x');
  EXPECT_EQ(rx_ns, 3);
  for (int i = 0; i < SerialLink::kMaxEmptyReads - 1; ++i) link.on_poll(POLLIN, 4);
  EXPECT_TRUE(link.stats().connected);  // a data byte reset the run
  link.on_poll(POLLIN, 5);
  EXPECT_FALSE(link.stats().connected) << "an endless run of empty reads must not spin the loop";
  EXPECT_EQ(link.stats().failures, 1U);
  LinkEvent e;
  ASSERT_TRUE(link.next_event(e));
  EXPECT_EQ(e.kind, LinkEvent::Kind::lost);
  link.service(6);
  EXPECT_TRUE(link.stats().connected);
}

// The consumer's side cannot stop the output: received bytes wait in a bounded buffer (the
// old writer called the consumer's handler on its I/O thread, so a blocking handler stopped
// every message). A consumer that never reads loses the oldest received bytes, counted.
TEST(SerialWriter, AConsumerThatNeverReadsCannotStopTheOutput) {
  Pty pty;
  SerialWriterConfig cfg;
  cfg.port = SerialConfig{pty.slave_path, 115200, false};
  cfg.rx_buffer_bytes = 1024;
  SerialWriter w(cfg);
  ASSERT_TRUE(wait_until([&] { return w.stats().connected; }, 2000ms));
  std::atomic<bool> done{false};
  std::thread fc([&] {  // the far end talks all the time
    const std::string chunk(512, 'm');
    while (!done) {
      [[maybe_unused]] const ssize_t n = ::write(pty.master, chunk.data(), chunk.size());
      std::this_thread::sleep_for(1ms);
    }
  });
  std::string got;
  for (int i = 0; i < 50; ++i) {
    ASSERT_TRUE(w.push(bytes("fix" + std::to_string(i % 10) + "\n")));
    got += pty.read_for(200ms, 5);
    std::this_thread::sleep_for(10ms);
  }
  done = true;
  fc.join();
  EXPECT_EQ(got.size(), 250U);
  EXPECT_EQ(w.stats().messages_sent, 50U);
  EXPECT_GT(w.stats().rx_overflow_bytes, 0U);
  EXPECT_GT(w.stats().bytes_read, 10'000U);
}

}  // namespace
}  // namespace tvp::serial
