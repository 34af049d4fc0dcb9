#include "tvp/daemon/notify.hpp"

#include <cstdint>
#include <cstdlib>
#include <string>

#if TVP_HAVE_LIBSYSTEMD
#include <systemd/sd-daemon.h>
#endif

namespace tvp::daemon {

Notifier::Notifier() {
  const char* socket = std::getenv("NOTIFY_SOCKET");
  active_ = socket != nullptr && *socket != '\0' && supported();
#if TVP_HAVE_LIBSYSTEMD
  std::uint64_t usec = 0;
  if (active_ && sd_watchdog_enabled(0, &usec) > 0 && usec > 0) watchdog_ = std::chrono::microseconds(usec);
#endif
}

bool Notifier::supported() noexcept {
#if TVP_HAVE_LIBSYSTEMD
  return true;
#else
  return false;
#endif
}

bool Notifier::send(std::string_view state) const {
  if (!active_) return false;
#if TVP_HAVE_LIBSYSTEMD
  const std::string s(state);
  return sd_notify(0, s.c_str()) > 0;
#else
  (void)state;
  return false;
#endif
}

}  // namespace tvp::daemon
