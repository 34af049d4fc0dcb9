#include "tvp/serial/serial_port.hpp"

#include <cerrno>
#include <fcntl.h>
#include <linux/serial.h>
#include <stdexcept>
#include <sys/file.h>
#include <sys/ioctl.h>
#include <system_error>
#include <termios.h>
#include <unistd.h>
#include <utility>

namespace tvp::serial {

namespace {

struct BaudEntry {
  int baud;
  speed_t constant;
};
constexpr BaudEntry kBauds[] = {
    {1200, B1200},       {2400, B2400},       {4800, B4800},       {9600, B9600},       {19200, B19200},
    {38400, B38400},     {57600, B57600},     {115200, B115200},   {230400, B230400},   {460800, B460800},
    {500000, B500000},   {576000, B576000},   {921600, B921600},   {1000000, B1000000}, {1152000, B1152000},
    {1500000, B1500000}, {2000000, B2000000}, {2500000, B2500000}, {3000000, B3000000}, {3500000, B3500000},
    {4000000, B4000000},
};

bool find_baud(int baud, speed_t& out) noexcept {
  for (const auto& e : kBauds) {
    if (e.baud == baud) {
      out = e.constant;
      return true;
    }
  }
  return false;
}

// Callers read errno into a local first: the order in which a call's arguments are
// evaluated is unspecified, and building the strings may call functions that set errno.
[[noreturn]] void fail(int err, const std::string& device, const std::string& step, const std::string& hint) {
  throw std::system_error(err, std::generic_category(),
                          "serial port " + device + ": " + step + " failed" + (hint.empty() ? "" : " (" + hint + ")"));
}

// Closes a tty without waiting for unsent output. close() of a serial tty waits up to the
// driver's closing_wait (30 s by default) for its output buffer to drain; with RTS/CTS and
// CTS held low nothing ever drains, so a plain close() would stall its thread for 30 s.
// Unsent bytes are stale fixes anyway: drop them (TCOFLUSH), switch flow control off so the
// UART's FIFO can empty, and ask the driver not to wait at all (closing_wait NONE; changing
// it needs CAP_SYS_ADMIN on UART drivers and does not exist on ptys or USB adapters, so it is
// best effort — the flush alone leaves nothing to wait for). Errors are ignored: the
// descriptor is closed in any case.
void close_without_drain(int fd) noexcept {
  ::tcflush(fd, TCOFLUSH);
  termios tio{};
  if (::tcgetattr(fd, &tio) == 0 && (tio.c_cflag & CRTSCTS) != 0) {
    tio.c_cflag &= ~static_cast<tcflag_t>(CRTSCTS);
    ::tcsetattr(fd, TCSANOW, &tio);
  }
  serial_struct ss{};
  if (::ioctl(fd, TIOCGSERIAL, &ss) == 0 && ss.closing_wait != ASYNC_CLOSING_WAIT_NONE) {
    ss.closing_wait = ASYNC_CLOSING_WAIT_NONE;
    ::ioctl(fd, TIOCSSERIAL, &ss);
  }
  ::tcflush(fd, TCOFLUSH);  // anything queued meanwhile
  ::close(fd);
}

}  // namespace

bool baud_supported(int baud) noexcept {
  speed_t s{};
  return find_baud(baud, s);
}

void validate(const SerialConfig& config, const std::string& section) {
  if (config.device.empty()) throw std::invalid_argument("outputs." + section + ".device: must name a serial device");
  if (!baud_supported(config.baud))
    throw std::invalid_argument("outputs." + section + ".baud: " + std::to_string(config.baud) +
                                " is not a standard rate (9600, 57600, 115200, 230400, 460800, 921600, … 4000000)");
}

SerialPort::SerialPort(const SerialConfig& config) : device_(config.device) {
  speed_t speed{};
  if (!find_baud(config.baud, speed)) fail(EINVAL, device_, "baud " + std::to_string(config.baud), "not a standard rate");
  fd_ = ::open(device_.c_str(), O_RDWR | O_NOCTTY | O_NONBLOCK | O_CLOEXEC);
  if (fd_ < 0) {
    const int err = errno;
    fail(err, device_, "open",
         err == EACCES ? "add the user to group dialout" : err == ENOENT ? "device not present: check cable/adapter" : "");
  }
  try {
    if (::ioctl(fd_, TIOCEXCL) != 0) {
      const int err = errno;
      fail(err, device_, "TIOCEXCL", "");
    }
    if (::flock(fd_, LOCK_EX | LOCK_NB) != 0) {
      const int err = errno;
      fail(err, device_, "lock", err == EWOULDBLOCK ? "another process holds the port (gpsd, ModemManager?)" : "");
    }
    termios tio{};
    if (::tcgetattr(fd_, &tio) != 0) {
      const int err = errno;
      fail(err, device_, "tcgetattr", "not a tty?");
    }
    ::cfmakeraw(&tio);
    tio.c_cflag &= ~static_cast<tcflag_t>(CSIZE | PARENB | CSTOPB | CRTSCTS);
    tio.c_cflag |= CS8 | CLOCAL | CREAD;
    if (config.rtscts) tio.c_cflag |= CRTSCTS;
    tio.c_iflag &= ~static_cast<tcflag_t>(IXON | IXOFF | IXANY);
    tio.c_cc[VMIN] = 0;
    tio.c_cc[VTIME] = 0;
    if (::cfsetispeed(&tio, speed) != 0 || ::cfsetospeed(&tio, speed) != 0) {
      const int err = errno;
      fail(err, device_, "cfsetspeed", "");
    }
    if (::tcsetattr(fd_, TCSANOW, &tio) != 0) {
      const int err = errno;
      fail(err, device_, "tcsetattr", "");
    }
    ::tcflush(fd_, TCIOFLUSH);
  } catch (...) {
    ::close(fd_);
    fd_ = -1;
    throw;
  }
}

SerialPort::~SerialPort() { close(); }

void SerialPort::close() noexcept {
  if (fd_ >= 0) close_without_drain(std::exchange(fd_, -1));
}

SerialPort::SerialPort(SerialPort&& other) noexcept
    : fd_(std::exchange(other.fd_, -1)), device_(std::move(other.device_)) {}

SerialPort& SerialPort::operator=(SerialPort&& other) noexcept {
  if (this != &other) {
    close();
    fd_ = std::exchange(other.fd_, -1);
    device_ = std::move(other.device_);
  }
  return *this;
}

ssize_t SerialPort::write_some(std::span<const std::uint8_t> data) noexcept {
  for (;;) {
    const ssize_t n = ::write(fd_, data.data(), data.size());
    if (n >= 0) return n;
    if (errno == EINTR) continue;
    if (errno == EAGAIN || errno == EWOULDBLOCK) return 0;
    return -errno;
  }
}

ssize_t SerialPort::read_some(std::span<std::uint8_t> buffer) noexcept {
  for (;;) {
    const ssize_t n = ::read(fd_, buffer.data(), buffer.size());
    if (n >= 0) return n;  // raw mode with VMIN = VTIME = 0: 0 means "nothing there", not a hang-up
    if (errno == EINTR) continue;
    if (errno == EAGAIN || errno == EWOULDBLOCK) return 0;
    return -errno;
  }
}

}  // namespace tvp::serial
