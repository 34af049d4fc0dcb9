#include "interrupt.hpp"

#include <csignal>
#include <cstring>
#include <string>

namespace tvp::tools {

namespace {

volatile std::sig_atomic_t g_signal = 0;
constexpr int kSignals[] = {SIGINT, SIGTERM, SIGHUP};
struct sigaction g_previous[3];

extern "C" void on_signal(int sig) {
  g_signal = sig;
  // The next one of the same kind gets the default action (terminate).
  std::signal(sig, SIG_DFL);
}

}  // namespace

Interrupted::Interrupted(int signal)
    : std::runtime_error(std::string("interrupted by ") + (signal == SIGINT ? "SIGINT" : signal == SIGTERM ? "SIGTERM" : signal == SIGHUP ? "SIGHUP" : "a signal") +
                         "; temporary outputs removed, nothing written"),
      signal_(signal) {}

InterruptGuard::InterruptGuard() {
  struct sigaction sa;
  std::memset(&sa, 0, sizeof sa);
  sa.sa_handler = on_signal;
  sigemptyset(&sa.sa_mask);
  sa.sa_flags = SA_RESTART;  // library reads (video decoding) must not see EINTR
  for (int i = 0; i < 3; ++i) sigaction(kSignals[i], &sa, &g_previous[i]);
}

InterruptGuard::~InterruptGuard() {
  for (int i = 0; i < 3; ++i) sigaction(kSignals[i], &g_previous[i], nullptr);
}

int InterruptGuard::received() noexcept { return g_signal; }

void InterruptGuard::check() {
  if (g_signal != 0) throw Interrupted(g_signal);
}

}  // namespace tvp::tools
