#pragma once
// Ctrl-C (SIGINT), SIGTERM and SIGHUP for the command-line tools: the handler only records
// the signal (the one thing a handler may safely do); the tool's long loops call check(),
// which throws Interrupted, and the unwinding removes every temporary output (see
// tvp/recording/output_files.hpp), so an interrupted run leaves no debris. A second signal
// gets the default action (an impatient user can always kill the process; the next run
// then sweeps the temporaries it left).
//
// The flag is process-wide state by necessity (a signal handler has no other place to put
// it); one InterruptGuard per process, in main().

#include <stdexcept>

namespace tvp::tools {

class Interrupted : public std::runtime_error {
 public:
  explicit Interrupted(int signal);
  int signal() const noexcept { return signal_; }
  /// The conventional exit code: 128 + signal number.
  int exit_code() const noexcept { return 128 + signal_; }

 private:
  int signal_;
};

class InterruptGuard {
 public:
  InterruptGuard();   ///< installs the handlers
  ~InterruptGuard();  ///< restores the previous ones
  InterruptGuard(const InterruptGuard&) = delete;
  InterruptGuard& operator=(const InterruptGuard&) = delete;

  /// The signal received so far, 0 if none.
  static int received() noexcept;
  /// Throws Interrupted if a signal arrived.
  static void check();
};

}  // namespace tvp::tools
