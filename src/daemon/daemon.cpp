#include "tvp/daemon/daemon.hpp"

#include <poll.h>
#include <pthread.h>
#include <signal.h>
#include <sys/resource.h>
#include <fcntl.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>

#include <toml++/toml.h>

#include "io_thread.hpp"
#include "processing.hpp"
#include "recorder.hpp"
#include "tvp/daemon/log.hpp"
#include "tvp/daemon/notify.hpp"
#include "tvp/daemon/status.hpp"

namespace tvp::daemon {

namespace fs = std::filesystem;

namespace {

constexpr std::int64_t kNsPerMs = 1'000'000;
constexpr std::int64_t kNsPerS = 1'000'000'000;
/// The control loop's period: status, READY and watchdog decisions.
constexpr int kControlTickMs = 250;
constexpr std::int64_t kStatusPeriodNs = kNsPerS;

std::string read_text(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw config::ConfigError(path + ": cannot open the configuration file");
  std::ostringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

/// SIGTERM, SIGINT and SIGHUP become bytes on a pipe the control loop polls (the self-pipe
/// trick). Blocking them and reading a signalfd is not enough: libraries start threads
/// before main() (libcamera's tracing, LTTng-UST) that leave them unblocked, and the
/// kernel delivers a process signal to any thread that does not block it. The handler's
/// descriptor is process-wide state by necessity (a handler has no other place to find it).
int g_signal_pipe_write = -1;

extern "C" void on_signal(int signo) {
  const int saved = errno;
  const unsigned char b = static_cast<unsigned char>(signo);
  [[maybe_unused]] const ssize_t n = ::write(g_signal_pipe_write, &b, 1);
  errno = saved;
}

class SignalPipe {
 public:
  SignalPipe() {
    if (::pipe2(fds_, O_CLOEXEC | O_NONBLOCK) != 0) throw std::runtime_error(std::string("pipe2: ") + std::strerror(errno));
    g_signal_pipe_write = fds_[1];
    struct sigaction sa {};
    sa.sa_handler = on_signal;
    sigemptyset(&sa.sa_mask);
    sa.sa_flags = SA_RESTART;
    for (int s : {SIGTERM, SIGINT, SIGHUP}) ::sigaction(s, &sa, &old_[s == SIGTERM ? 0 : s == SIGINT ? 1 : 2]);
    // A closed stderr or serial peer must be an error return, not the end of the daemon.
    struct sigaction ign {};
    ign.sa_handler = SIG_IGN;
    ::sigaction(SIGPIPE, &ign, nullptr);
  }
  ~SignalPipe() {
    int i = 0;
    for (int s : {SIGTERM, SIGINT, SIGHUP}) ::sigaction(s, &old_[i++], nullptr);
    g_signal_pipe_write = -1;
    ::close(fds_[0]);
    ::close(fds_[1]);
  }
  SignalPipe(const SignalPipe&) = delete;
  SignalPipe& operator=(const SignalPipe&) = delete;
  [[nodiscard]] int fd() const noexcept { return fds_[0]; }
  /// The next signal received, 0 if none.
  int next() const noexcept {
    unsigned char b = 0;
    return ::read(fds_[0], &b, 1) == 1 ? b : 0;
  }

 private:
  int fds_[2] = {-1, -1};
  struct sigaction old_[3] {};
};

/// Keys that need a restart: whole sections, or (section, key) pairs.
struct Fixed {
  const char* section;
  const char* key;  // nullptr = the whole section
};
constexpr Fixed kNeedRestart[] = {
    {"camera", nullptr},           {"capture", nullptr},          {"survey", nullptr},
    {"outputs.nmea", "enabled"},   {"outputs.nmea", "device"},    {"outputs.nmea", "baud"},
    {"outputs.nmea", "rtscts"},    {"outputs.mavlink", "enabled"}, {"outputs.mavlink", "device"},
    {"outputs.mavlink", "baud"},   {"outputs.mavlink", "rtscts"}, {"outputs.mavlink", "system_id"},
    {"outputs.mavlink", "component_id"}, {"outputs.mavlink", "fc_system_id"}, {"outputs.mavlink", "fc_component_id"},
    {"daemon", "file_clock"},      {"daemon", "ready_timeout_s"},
    {"recording", nullptr},  // the recorder's format and limits are set when it starts
};

toml::table* table_at(toml::table& root, std::string_view dotted) {
  toml::table* t = &root;
  while (!dotted.empty()) {
    const auto dot = dotted.find('.');
    const std::string part(dotted.substr(0, dot));
    dotted = dot == std::string_view::npos ? std::string_view{} : dotted.substr(dot + 1);
    toml::node* n = t->get(part);
    if (n == nullptr || !n->is_table()) return nullptr;
    t = n->as_table();
  }
  return t;
}

/// Whether two TOML values are equal (toml++ compares tables and values, not nodes).
bool same(const toml::node& a, const toml::node& b) {
  toml::table ta, tb;
  ta.insert("v", a);
  tb.insert("v", b);
  return ta == tb;
}

std::string thread_cpu_report() {
  std::string out;
  std::error_code ec;
  for (const auto& e : fs::directory_iterator("/proc/self/task", ec)) {
    std::ifstream in(e.path() / "stat");
    std::string line;
    std::getline(in, line);
    const auto open = line.find('('), close = line.rfind(')');
    if (open == std::string::npos || close == std::string::npos) continue;
    const std::string name = line.substr(open + 1, close - open - 1);
    std::istringstream rest(line.substr(close + 2));
    std::string field;
    long long utime = 0, stime = 0;
    for (int i = 3; i <= 15 && rest >> field; ++i) {
      if (i == 14) utime = std::stoll(field);
      if (i == 15) stime = std::stoll(field);
    }
    const double s = static_cast<double>(utime + stime) / static_cast<double>(::sysconf(_SC_CLK_TCK));
    char b[96];
    std::snprintf(b, sizeof b, "%s%s %.2f s", out.empty() ? "" : ", ", name.c_str(), s);
    out += b;
  }
  return out;
}

double process_cpu_s() {
  rusage u{};
  ::getrusage(RUSAGE_SELF, &u);
  return static_cast<double>(u.ru_utime.tv_sec + u.ru_stime.tv_sec) +
         static_cast<double>(u.ru_utime.tv_usec + u.ru_stime.tv_usec) * 1e-6;
}

double peak_rss_mb() {
  rusage u{};
  ::getrusage(RUSAGE_SELF, &u);
  return static_cast<double>(u.ru_maxrss) / 1024.0;  // KiB on Linux
}

std::string f1(double v) {
  char b[32];
  std::snprintf(b, sizeof b, "%.1f", v);
  return b;
}

StatusSnapshot make_status(const config::Config& cfg, const ProcessingSnapshot& p, const IoSnapshot& io,
                           const RecorderStatus* rec) {
  StatusSnapshot s;
  s.camera_ok = p.camera_ok;
  s.camera_problem = p.camera_problem;
  s.fps = p.fps;
  s.detected = p.detected;
  s.mode = p.mode;
  s.target = p.target;
  s.fix_valid = p.last_fix.valid;
  s.fix_status = p.last_fix.status;
  s.sigma_h_m = p.last_fix.sigma_h_m;
  s.fc_enabled = cfg.outputs.mavlink;
  s.fc_heartbeat = io.session.heartbeat;
  s.fc_attitude = io.session.attitude_fresh;
  s.autopilot = io.session.autopilot;
  s.utc = io.session.utc_source;
  s.recording_enabled = rec != nullptr;
  if (rec != nullptr) {
    s.recording = rec->recording;
    s.recording_problem = rec->problem;
    s.recording_part = rec->part;
    s.free_mb = rec->free_mb;
  }
  s.latency_count = io.latency_count;
  s.latency_p50_ms = io.latency_p50_ms;
  s.latency_p99_ms = io.latency_p99_ms;
  s.latency_max_ms = io.latency_max_ms;
  return s;
}

}  // namespace

std::optional<std::string> daemon_config_problem(const config::Config& cfg) {
  if (cfg.outputs.nmea && cfg.outputs.nmea_port.device.empty())
    return "[outputs.nmea] device: not set while enabled = true; name the FC's GPS port "
           "(e.g. /dev/serial/by-id/...) or set enabled = false";
  if (cfg.outputs.mavlink && cfg.outputs.mavlink_port.device.empty())
    return "[outputs.mavlink] device: not set while enabled = true; name the FC's telemetry port or set enabled = false";
  if (cfg.outputs.nmea && cfg.outputs.mavlink && cfg.outputs.nmea_port.device == cfg.outputs.mavlink_port.device)
    return "[outputs.nmea] device: the same device as [outputs.mavlink] device; NMEA and MAVLink need two ports";
  return std::nullopt;
}

std::string effective_toml(const config::Config& cfg) {
  return "# The effective configuration of " + (cfg.path.empty() ? std::string("the defaults") : cfg.path) +
         ": every key, the file's values and --set overrides in place of the defaults.\n"
         "# Key by key documentation: config/tvpd.toml.\n\n" +
         config::to_toml(cfg, config::section_names());
}

LoadedConfig load_daemon_config(const DaemonOptions& o) {
  const std::string text = read_text(o.config_path);
  const std::string base = fs::path(o.config_path).parent_path().string();
  config::Config user = config::load_string(text, o.config_path, base, o.overrides);  // errors name its lines
  user.path = o.config_path;
  if (const auto p = daemon_config_problem(user)) throw config::ConfigError(o.config_path + ": " + *p);
  LoadedConfig l;
  l.effective_toml = effective_toml(user);
  l.config = config::load_string(l.effective_toml, o.config_path, base);
  l.config.path = o.config_path;
  return l;
}

std::string apply_live(const std::string& running_toml, const std::string& new_toml,
                       std::vector<std::string>& not_applied) {
  toml::table run = toml::parse(running_toml);
  toml::table fresh = toml::parse(new_toml);
  for (const Fixed& f : kNeedRestart) {
    toml::table* a = table_at(run, f.section);
    toml::table* b = table_at(fresh, f.section);
    if (a == nullptr || b == nullptr) continue;
    std::string name = "[";
    name += f.section;
    name += "]";
    if (f.key == nullptr) {
      if (*a != *b) not_applied.push_back(name);
      *b = *a;
      continue;
    }
    const toml::node* va = a->get(f.key);
    const toml::node* vb = b->get(f.key);
    if (va == nullptr) continue;
    if (vb == nullptr || !same(*va, *vb)) {
      name += " ";
      name += f.key;
      not_applied.push_back(name);
    }
    b->insert_or_assign(f.key, *va);
  }
  std::ostringstream os;
  os << "# The effective configuration after a reload (keys that need a restart kept as running).\n\n" << fresh << "\n";
  return os.str();
}

int run_daemon(const DaemonOptions& options) {
  // Signals are taken by the control loop (this thread). The threads started below block
  // them (they inherit the mask), so that none of their calls is interrupted; this thread
  // unblocks them again once they run.
  const SignalPipe signal_pipe;
  sigset_t signals;
  sigemptyset(&signals);
  sigaddset(&signals, SIGTERM);
  sigaddset(&signals, SIGINT);
  sigaddset(&signals, SIGHUP);
  sigset_t previous;
  ::pthread_sigmask(SIG_BLOCK, &signals, &previous);
  struct MaskRestorer {
    sigset_t mask;
    ~MaskRestorer() { ::pthread_sigmask(SIG_SETMASK, &mask, nullptr); }
  } restore_mask{previous};

  LoadedConfig loaded = load_daemon_config(options);
  const config::Config& cfg = loaded.config;
  std::string running_toml = loaded.effective_toml;

  Log log(cfg.logging);
  const Notifier notify;
  const std::int64_t start_ns = mono_ns();
  const double start_cpu = process_cpu_s();
  log.write(LogCategory::daemon, LogLevel::notice,
            "tvpd " TVP_VERSION " starting: " + options.config_path + "; camera " +
                std::string(capture::to_string(cfg.capture.source)) + " " + cfg.capture.device_or_default() +
                "; NMEA " + (cfg.outputs.nmea ? cfg.outputs.nmea_port.device : "off") + "; MAVLink " +
                (cfg.outputs.mavlink ? cfg.outputs.mavlink_port.device : "off") + "; recording " +
                (cfg.recorder.enabled ? cfg.recorder.directory + " (" + recording::to_string(cfg.recording.mode) + ")" : "off") +
                (notify.active() ? "; systemd notify" : "") +
                (notify.watchdog() ? ", watchdog " + std::to_string(notify.watchdog()->count() / 1000) + " ms" : ""));
  if (std::getenv("NOTIFY_SOCKET") != nullptr && !Notifier::supported())
    log.write(LogCategory::daemon, LogLevel::warning, "NOTIFY_SOCKET is set but this build has no libsystemd: no READY=1");

  std::unique_ptr<Recorder> recorder;
  if (cfg.recorder.enabled) {
    Recorder::Setup setup;
    setup.params = cfg.recorder;
    setup.format = cfg.recording;
    setup.width_px = cfg.capture.width_px;
    setup.height_px = cfg.capture.height_px;
    setup.fps = cfg.capture.fps > 0.0 ? cfg.capture.fps : 30.0;
    setup.effective_toml = running_toml;
    setup.calibration_path = cfg.camera.resolved_calibration_path;
    recorder = std::make_unique<Recorder>(std::move(setup), log);
  }
  TelemetryQueue telemetry;
  IoThread io(cfg, log, telemetry, recorder.get());
  Processing processing(cfg, log, telemetry, io, recorder.get());
  io.start();
  processing.start();
  ::pthread_sigmask(SIG_SETMASK, &previous, nullptr);

  bool ready = false;
  std::int64_t next_status = 0, next_watchdog = 0;
  std::uint64_t last_iterations = 0, last_frames = 0;
  const std::int64_t watchdog_ns = notify.watchdog() ? notify.watchdog()->count() * 1000 : 0;
  const std::int64_t ready_timeout_ns = static_cast<std::int64_t>(cfg.daemon.ready_timeout_s * 1e9);
  int stop_signal = 0;
  while (stop_signal == 0) {
    pollfd p{signal_pipe.fd(), POLLIN, 0};
    ::poll(&p, 1, kControlTickMs);
    for (int signo; (signo = signal_pipe.next()) != 0;) {
      if (signo == SIGHUP) {
        notify.send("RELOADING=1");
        try {
          const LoadedConfig fresh = load_daemon_config(options);
          std::vector<std::string> not_applied;
          const std::string applied = apply_live(running_toml, fresh.effective_toml, not_applied);
          const std::string base = fs::path(options.config_path).parent_path().string();
          auto pkg = std::make_unique<ReloadPackage>();
          pkg->config = config::load_string(applied, options.config_path + " (reloaded)", base);
          pkg->config.path = options.config_path;
          pkg->effective_toml = applied;
          pkg->pipeline = std::make_unique<pipeline::Pipeline>(pkg->config);
          log.set_levels(pkg->config.logging);
          io.reconfigure(pkg->config.outputs);
          processing.reload(std::move(pkg));
          running_toml = applied;
          std::string kept;
          for (const auto& k : not_applied) {
            if (!kept.empty()) kept += ", ";
            kept += k;
          }
          log.write(LogCategory::daemon, LogLevel::notice, "SIGHUP: " + options.config_path + " reloaded");
          if (!kept.empty())
            log.write(LogCategory::daemon, LogLevel::warning, "changed but in force only after a restart: " + kept);
        } catch (const std::exception& e) {
          log.write(LogCategory::daemon, LogLevel::error,
                    std::string("SIGHUP: reload refused, the running configuration stays: ") + e.what());
        }
        notify.send("READY=1");
      } else {
        stop_signal = signo;
      }
    }
    if (stop_signal != 0) break;

    const std::int64_t now = mono_ns();
    const ProcessingSnapshot ps = processing.snapshot();
    const IoSnapshot is = io.snapshot();
    const std::optional<RecorderStatus> rs = recorder ? std::optional(recorder->status()) : std::nullopt;
    const std::string line = status_line(make_status(cfg, ps, is, rs ? &*rs : nullptr));
    if (!ready) {
      const bool fc_ok = !cfg.outputs.mavlink || is.session.link_up();
      if (ps.camera_ok && ps.frames > 0 && fc_ok) {
        ready = true;
        notify.send("READY=1\nSTATUS=" + line);
        log.write(LogCategory::daemon, LogLevel::notice, "ready: " + line);
      } else if (now - start_ns >= ready_timeout_ns) {
        ready = true;
        std::string missing = !(ps.camera_ok && ps.frames > 0) ? "no frames from the camera" : "";
        if (!fc_ok) {
          if (!missing.empty()) missing += ", ";
          missing += "no FC link";
        }
        notify.send("READY=1\nSTATUS=degraded (" + missing + "): " + line);
        log.write(LogCategory::daemon, LogLevel::warning,
                  "ready, degraded after " + f1(cfg.daemon.ready_timeout_s) + " s (" + missing + "): " + line);
      }
    }
    if (ready && now >= next_status) {
      notify.send("STATUS=" + line);
      log.write(LogCategory::daemon, LogLevel::debug, line);
      next_status = now + kStatusPeriodNs;
    }
    // The watchdog is fed only while the processing loop turns and, with a camera that
    // delivers, while it processes frames: a hung pipeline gets the daemon restarted. A lost
    // camera does not (the capture library reopens it; a restart would not bring it back).
    if (watchdog_ns > 0 && now >= next_watchdog) {
      const bool turning = ps.iterations != last_iterations;
      const bool processing_frames = ps.frames != last_frames || !ps.camera_ok;
      if (turning && processing_frames) notify.send("WATCHDOG=1");
      last_iterations = ps.iterations;
      last_frames = ps.frames;
      next_watchdog = now + watchdog_ns / 2;
    }
  }

  // Stop: the pipeline first (no new fixes), then the recorder closes its part (it
  // replays), then the lines (closing never waits for unsent output).
  notify.send("STOPPING=1");
  const std::string cpu_threads = thread_cpu_report();
  const double wall_s = static_cast<double>(mono_ns() - start_ns) * 1e-9;
  const double cpu_s = process_cpu_s() - start_cpu;
  processing.stop();
  if (recorder) recorder->stop();
  const IoSnapshot is = io.snapshot();
  const LatencyHistogram lat = io.latency_total();
  io.stop();
  const ProcessingSnapshot ps = processing.snapshot();
  const std::optional<RecorderStatus> rs = recorder ? std::optional(recorder->status()) : std::nullopt;

  std::string s = "stopped by " + std::string(stop_signal == SIGINT ? "SIGINT" : "SIGTERM") + " after " + f1(wall_s) +
                  " s: " + std::to_string(ps.frames) + " frames processed (" +
                  f1(wall_s > 0 ? static_cast<double>(ps.frames) / wall_s : 0.0) + "/s), " +
                  std::to_string(ps.valid_fixes) + " valid fixes, " + std::to_string(ps.frames_dropped_capture) +
                  " dropped before the pipeline, " + std::to_string(ps.frames_skipped) + " skipped; released " +
                  std::to_string(ps.released_covered) + " covered / " + std::to_string(ps.released_stale) + " stale / " +
                  std::to_string(ps.released_deadline) + " at the deadline; " + std::to_string(ps.idle_epochs) +
                  " no-fix epochs without frames";
  log.write(LogCategory::daemon, LogLevel::notice, s);
  log.write(LogCategory::daemon, LogLevel::notice,
            "latency exposure -> serial: " + std::to_string(lat.count()) + " fixes, p50 " + f1(lat.percentile_ms(0.5)) +
                " ms, p99 " + f1(lat.percentile_ms(0.99)) + " ms, max " + f1(lat.max_ms()) + " ms");
  log.write(LogCategory::daemon, LogLevel::notice,
            "CPU " + f1(cpu_s) + " s = " + f1(wall_s > 0 ? 100.0 * cpu_s / wall_s : 0.0) + " % of one core (" + cpu_threads +
                "); peak RSS " + f1(peak_rss_mb()) + " MB");
  log.write(LogCategory::serial, LogLevel::notice,
            "NMEA " + std::to_string(is.nmea.messages_sent) + " sent, " + std::to_string(is.nmea.messages_dropped) +
                " dropped, " + std::to_string(is.nmea.failures) + " losses; MAVLink " +
                std::to_string(is.mavlink.messages_sent) + " sent, " + std::to_string(is.mavlink.messages_dropped) +
                " dropped, " + std::to_string(is.mavlink.failures) + " losses, " + std::to_string(is.mavlink.bytes_read) +
                " bytes received");
  if (rs)
    log.write(LogCategory::recording, LogLevel::notice,
              std::to_string(rs->parts) + " part(s) in " + (rs->session_dir.empty() ? "(none)" : rs->session_dir) + ": " +
                  std::to_string(rs->frames_recorded) + " frames recorded, " + std::to_string(rs->frames_dropped) +
                  " left out (slow disk), " + std::to_string(rs->frames_not_recorded) + " while recording was stopped");
  log.flush(std::chrono::milliseconds(500));
  return 0;
}

}  // namespace tvp::daemon
