#pragma once
// termios serial port (hardware edge; the protocol code in tvp::link never sees it).
// Raw 8N1, optional RTS/CTS, opened O_NONBLOCK|O_NOCTTY with an exclusive lock (TIOCEXCL,
// plus flock so that cooperating root processes are excluded too). No call blocks: writes
// and reads are non-blocking, and closing drops unsent output first (close() of a tty
// otherwise waits up to the driver's 30-s closing_wait for it to drain, forever with RTS/CTS
// and CTS held low).

#include <cstddef>
#include <cstdint>
#include <span>
#include <string>
#include <sys/types.h>

#include "tvp/core/params.hpp"

namespace tvp::serial {

/// Range of the baud key: the kernel's standard rates lie within it.
inline constexpr int kMinBaud = 50;
inline constexpr int kMaxBaud = 4'000'000;

/// `[outputs.<name>]` serial settings.
struct SerialConfig {
  std::string device;   ///< e.g. /dev/ttyS1, /dev/ttyUSB0, /dev/serial/by-id/…
  int baud = 115200;    ///< one of the kernel's standard rates, 1200 … 4000000
  bool rtscts = false;  ///< hardware flow control
};

/// True if the kernel has a termios constant for this rate.
bool baud_supported(int baud) noexcept;

/// The keys of a serial line in its `[outputs.<name>]` table (tvp/core/params.hpp). The
/// rate must also be one the kernel has (baud_supported), checked by the table's owner.
template <class V>
void visit_params(V& v, SerialConfig& c) {
  v.text("device", c.device);
  v.integer("baud", c.baud, IntRange{kMinBaud, kMaxBaud});
  v.boolean("rtscts", c.rtscts);
}
/// Throws std::invalid_argument naming the key (outputs.<section>.device/baud).
void validate(const SerialConfig& config, const std::string& section);

class SerialPort {
 public:
  /// Opens and configures the port; throws std::system_error whose message names the
  /// device and the step that failed (open, lock, tcsetattr …) with a hint.
  explicit SerialPort(const SerialConfig& config);
  ~SerialPort();
  SerialPort(SerialPort&& other) noexcept;
  SerialPort& operator=(SerialPort&& other) noexcept;
  SerialPort(const SerialPort&) = delete;
  SerialPort& operator=(const SerialPort&) = delete;

  /// Drops unsent output (TCOFLUSH), switches RTS/CTS off, sets the driver's closing_wait to
  /// none where permitted, then closes: never waits for the line. The destructor calls it.
  void close() noexcept;

  [[nodiscard]] int fd() const noexcept { return fd_; }
  [[nodiscard]] const std::string& device() const noexcept { return device_; }

  /// Writes as much as the kernel takes now. Returns bytes written (0 if it would block);
  /// −errno on error (EINTR is retried). Never blocks.
  ssize_t write_some(std::span<const std::uint8_t> data) noexcept;
  /// Reads what is available. Returns bytes read (0 if nothing is available, also right
  /// after poll() reported POLLIN: that is not a hang-up), −errno on error (−EIO when the
  /// other end is gone, e.g. a closed pty master; poll() then reports POLLHUP/POLLERR).
  ssize_t read_some(std::span<std::uint8_t> buffer) noexcept;

 private:
  int fd_ = -1;
  std::string device_;
};

}  // namespace tvp::serial
