// tvpd end to end, the real programs on ptys (label e2e): the file source plays a
// rendered flight at real-time pace, the FC simulator (pymavlink) plays its telemetry and
// answers SET_MESSAGE_INTERVAL and TIMESYNC, gpsd reads the NMEA port. What gpsd reports and
// the GPS_INPUTs the simulator decodes must match the rendered truth within the replay bars;
// the FC parser models must accept the streams; tvp-replay of the daemon's recording must
// reproduce its fixes.csv byte for byte; SIGTERM under load stops it within 1 s.
#include <arpa/inet.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <sys/un.h>

#include <cmath>
#include <set>

#include "tvpd_bench.hpp"
#include "fc_oracles.hpp"
#include "tvp/geometry/geodesy.hpp"
#include "tvp/recording/files.hpp"
#include "tvp/recording/recording.hpp"

namespace tvp::test {
namespace {

struct Tools {
  std::string tvpd = TVP_TVPD_EXE, sim = TVP_SIM_EXE, replay = TVP_REPLAY_EXE, python = TVP_PYTHON_EXE,
              fc_sim = TVP_FC_SIM_PY;
  std::string socat, gpsd, gpspipe;
};

Tools& tools() {
  static Tools t = [] {
    Tools x;
    x.socat = find_program("socat").value_or("");
    x.gpsd = find_program("gpsd").value_or("");
    x.gpspipe = find_program("gpspipe").value_or("");
    return x;
  }();
  return t;
}

int free_tcp_port() {
  const int s = ::socket(AF_INET, SOCK_STREAM, 0);
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  ::bind(s, reinterpret_cast<sockaddr*>(&a), sizeof a);
  socklen_t len = sizeof a;
  ::getsockname(s, reinterpret_cast<sockaddr*>(&a), &len);
  ::close(s);
  return ntohs(a.sin_port);
}

/// A hover at 50 m rocking ±2° at 0.5 Hz, exact telemetry, 640×360 at 30 frames/s, 8 s:
/// rendered once for all tests of this binary.
const fs::path& flight() {
  static TempDir dir("tvpd-flight");
  static fs::path rec = [] {
    const fs::path r = dir.path() / "hover";
    Proc p({tools().sim, "--scenario", "hover", "--height-m", "50", "--width", "640", "--height", "360", "--fps", "30",
            "--duration-s", "8", "--rock-deg", "2", "--rock-hz", "0.5", "--noise-model", "none", "--seed", "1207",
            "--out", r.string()},
           (dir.path() / "sim.out").string(), (dir.path() / "sim.err").string());
    EXPECT_EQ(p.wait(300s), 0) << slurp(dir.path() / "sim.err");
    return r;
  }();
  return rec;
}

std::string base_config(const fs::path& rec, const std::string& nmea, const std::string& mav, const fs::path& rec_dir) {
  return "[camera]\nwidth_px = 640\nheight_px = 360\n"
         "[capture]\nsource = \"file\"\ndevice = \"" + rec.string() + "\"\n"
         "[daemon]\nfile_clock = \"fc\"\nready_timeout_s = 5\n"
         "[outputs.nmea]\ndevice = \"" + nmea + "\"\nbaud = 115200\n"
         "[outputs.mavlink]\ndevice = \"" + mav + "\"\n"
         "[recording]\nenabled = true\ndirectory = \"" + rec_dir.string() + "\"\nmin_free_mb = 10\n";
}

/// Seconds the FC simulator must run ahead of tvpd so that every frame arrives after its
/// telemetry (the recording's telemetry starts before its first frame).
double lead_s(const fs::path& rec) {
  const auto frames = recording::read_frames_csv((rec / "frames.csv").string());
  const auto tel = recording::read_telemetry_csv((rec / "telemetry.csv").string());
  const std::int64_t t_tel = std::min(tel.attitude.front().t_ns, tel.height.front().t_ns);
  return static_cast<double>(frames.front().t_ns - t_tel) * 1e-9 + 0.3;
}

struct Truth {
  std::map<std::int64_t, recording::TruthRow> by_t;
  std::vector<std::int64_t> frame_t;  // source frames.csv t_ns by index
};
Truth read_truth(const fs::path& rec) {
  Truth t;
  for (const auto& r : recording::read_truth_csv((rec / "truth.csv").string())) t.by_t[r.t_ns] = r;
  for (const auto& f : recording::read_frames_csv((rec / "frames.csv").string())) t.frame_t.push_back(f.t_ns);
  return t;
}

double rms(const std::vector<double>& v) {
  double s = 0;
  for (double x : v) s += x * x;
  return v.empty() ? 0.0 : std::sqrt(s / static_cast<double>(v.size()));
}

TEST(Tvpd, EndToEndWithTheFcSimulatorAndGpsd) {
  const Tools& t = tools();
  if (t.socat.empty() || t.gpsd.empty() || t.gpspipe.empty()) GTEST_SKIP() << "socat, gpsd or gpspipe not installed";
  const fs::path rec = flight();
  TempDir d("tvpd-e2e");
  SocatPair mav(t.socat, d / "mav", d / "mav-fc", d.path());
  SocatPair gps(t.socat, d / "gpsd-in", d / "gpsd-dev", d.path());
  LinkedPty nmea(d / "gps");
  const int fwd = ::open((d / "gpsd-in").c_str(), O_WRONLY | O_NOCTTY);
  ASSERT_GE(fwd, 0);
  nmea.forward_to(fwd);  // what tvpd sends goes on to gpsd, and is kept for the FC models
  const std::string port = std::to_string(free_tcp_port());
  Proc gpsd({t.gpsd, "-N", "-n", "-b", "-S", port, "-F", d / "gpsd.sock", "-P", d / "gpsd.pid", d / "gpsd-dev"},
            d / "gpsd.out", d / "gpsd.err");
  std::this_thread::sleep_for(300ms);
  Proc gpspipe({t.gpspipe, "-w", "localhost:" + port}, d / "tpv.jsonl", d / "gpspipe.err");

  write_text(d.path() / "tvpd.toml", base_config(rec, d / "gps", d / "mav", d.path() / "rec"));
  Proc sim({t.python, t.fc_sim, "--port", d / "mav-fc", "--recording", rec.string(), "--log", d / "sim.jsonl", "--raw",
            d / "mav.bin"},
           d / "sim.out", d / "sim.err");
  std::this_thread::sleep_for(std::chrono::duration<double>(lead_s(rec)));
  Proc tvpd({t.tvpd, "--config", d / "tvpd.toml"}, d / "tvpd.out", d / "tvpd.err");
  ASSERT_TRUE(tvpd.started());

  // SIGTERM under load: frames are still being processed.
  std::this_thread::sleep_for(6500ms);
  ASSERT_TRUE(tvpd.running()) << slurp(d.path() / "tvpd.err");
  const auto t0 = std::chrono::steady_clock::now();
  tvpd.signal(SIGTERM);
  const std::optional<int> code = tvpd.wait(5000ms);
  const auto stop_time = std::chrono::steady_clock::now() - t0;
  sim.signal(SIGTERM);
  sim.wait(5000ms);
  std::this_thread::sleep_for(300ms);  // gpsd reports the last epochs
  gpspipe.signal(SIGTERM);
  gpsd.signal(SIGTERM);
  gpspipe.wait(2000ms);
  nmea.forward_to(-1);
  ::close(fwd);
  const std::string log = slurp(d.path() / "tvpd.err");
  ASSERT_EQ(code, 0) << log;
  EXPECT_LT(stop_time, 1000ms) << "SIGTERM to exit";
  std::printf("tvpd stopped %.0f ms after SIGTERM\n", std::chrono::duration<double, std::milli>(stop_time).count());

  // --- the recording: one session, one part, that replays byte for byte ----------------
  const std::vector<fs::path> parts = parts_under(d.path() / "rec");
  ASSERT_EQ(parts.size(), 1U) << log;
  const fs::path part = parts[0];
  Proc replay({t.replay, part.string(), "--out", d / "replay", "--quiet"}, d / "replay.out", d / "replay.err");
  ASSERT_EQ(replay.wait(120s), 0) << slurp(d.path() / "replay.err");
  const std::string live_fixes = slurp(part / "fixes.csv");
  EXPECT_EQ(slurp(d.path() / "replay" / "fixes.csv"), live_fixes) << "tvp-replay reproduces the daemon's fixes.csv";
  const nlohmann::json summary = nlohmann::json::parse(slurp(d.path() / "replay" / "summary.json"));
  EXPECT_EQ(summary["telemetry_feed"], "recorded");
  EXPECT_EQ(summary["inconsistent_frames"], 0);

  // --- the daemon's fixes against the rendered truth ------------------------------------
  const Truth truth = read_truth(rec);
  recording::RecordingReader daemon_rec(part.string());
  const std::vector<Fix> fixes = recording::read_fixes_csv((part / "fixes.csv").string());
  const auto& rows = daemon_rec.frames();
  ASSERT_EQ(fixes.size(), rows.size());
  ASSERT_GT(rows.size(), 150U) << "frames processed in 6.5 s at 30 frames/s";
  const geometry::LocalFrame local(geometry::GeodeticPoint{0.0, 0.0, 0.0});
  std::vector<double> err_h;
  std::map<std::int64_t, std::size_t> by_t, by_cs;
  for (std::size_t i = 0; i < rows.size(); ++i) {
    by_t[rows[i].t_ns / 1000] = i;
    if (rows[i].utc_ns) by_cs[(*rows[i].utc_ns + 5'000'000) / 10'000'000] = i;
    if (!fixes[i].valid) continue;
    ASSERT_TRUE(rows[i].sequence);
    const auto& tr = truth.by_t.at(truth.frame_t.at(static_cast<std::size_t>(*rows[i].sequence)));
    err_h.push_back((fixes[i].uav_ned_m.head<2>() - tr.uav_ned_m->head<2>()).norm());
  }
  // Until the FC simulator's first attitude reaches tvpd, its frames have no telemetry
  // (about 0.3 s idle, 0.6 s on a loaded 2-core machine): bounded on its own. From then
  // on, every frame of this hover with exact telemetry should be a valid fix.
  std::size_t startup = 0;
  while (startup < fixes.size() && fixes[startup].status == FixStatus::telemetry_missing) ++startup;
  const double valid_share = static_cast<double>(err_h.size()) / static_cast<double>(rows.size() - startup);
  std::printf("daemon: %zu frames, %zu before the first telemetry, then %.1f %% valid, horizontal RMS %.4f m"
              " against the truth\n",
              rows.size(), startup, 100 * valid_share, rms(err_h));
  EXPECT_LE(startup, 45U) << "frames without telemetry at the start (1.5 s at 30 frames/s)";
  EXPECT_GE(valid_share, 0.98);
  EXPECT_LE(rms(err_h), 0.10) << "the replay bar for a hover with exact telemetry";

  // --- what gpsd reports ----------------------------------------------------------------
  std::size_t tpv = 0;
  std::vector<double> gpsd_err;
  double worst_deg = 0;
  std::istringstream tpvs(slurp(d.path() / "tpv.jsonl"));
  for (std::string line; std::getline(tpvs, line);) {
    const auto j = nlohmann::json::parse(line, nullptr, false);
    // gpsd may report mode 3 before a cycle's position (a TPV with the time only).
    if (j.is_discarded() || j.value("class", "") != "TPV" || j.value("mode", 0) != 3 || !j.contains("time") ||
        !j.contains("lat") || !j.contains("lon"))
      continue;
    // "2024-06-01T10:00:01.030Z" → centiseconds of UTC
    std::tm tm{};
    const std::string ts = j["time"];
    strptime(ts.c_str(), "%Y-%m-%dT%H:%M:%S", &tm);
    const std::int64_t cs = static_cast<std::int64_t>(timegm(&tm)) * 100 + std::lround(std::strtod(ts.c_str() + 19, nullptr) * 100);
    const auto it = by_cs.find(cs);
    if (it == by_cs.end()) continue;
    const Fix& f = fixes[it->second];
    if (!f.valid) continue;
    ++tpv;
    worst_deg = std::max({worst_deg, std::abs(j["lat"].get<double>() - f.lat_deg), std::abs(j["lon"].get<double>() - f.lon_deg)});
    const auto& tr = truth.by_t.at(truth.frame_t.at(static_cast<std::size_t>(*rows[it->second].sequence)));
    const Eigen::Vector3d ned = local.to_ned({j["lat"].get<double>(), j["lon"].get<double>(), f.alt_m});
    gpsd_err.push_back((ned.head<2>() - tr.uav_ned_m->head<2>()).norm());
  }
  std::printf("gpsd: %zu TPV of valid fixes, worst |Δ| to the fix %.1e°, horizontal RMS %.4f m against the truth\n", tpv,
              worst_deg, rms(gpsd_err));
  EXPECT_GE(tpv, 20U) << "5 Hz NMEA over 6 s, less gpsd's learning cycles";
  EXPECT_LE(worst_deg, 1e-7);
  EXPECT_LE(rms(gpsd_err), 0.10);

  // --- what the FC simulator decoded ----------------------------------------------------
  std::size_t gps_inputs = 0, gps_valid = 0, interval_requests = 0;
  std::vector<double> gi_err;
  for (const auto& e : json_lines(d.path() / "sim.jsonl")) {
    if (e["event"] == "COMMAND_LONG" && e["command"] == 511 && e["param1"] == 30.0 && e["param2"] == 20000.0)
      ++interval_requests;  // ATTITUDE at 50 Hz
    if (e["event"] != "GPS_INPUT") continue;
    ++gps_inputs;
    if (e["fix_type"] != 3) continue;
    const auto it = by_t.find(e["time_usec"].get<std::int64_t>());
    ASSERT_NE(it, by_t.end()) << "GPS_INPUT.time_usec is a frame's exposure time";
    const Fix& f = fixes[it->second];
    ASSERT_TRUE(f.valid);
    ++gps_valid;
    EXPECT_EQ(e["lat"].get<std::int64_t>(), std::llround(f.lat_deg * 1e7));
    EXPECT_EQ(e["lon"].get<std::int64_t>(), std::llround(f.lon_deg * 1e7));
    const auto& tr = truth.by_t.at(truth.frame_t.at(static_cast<std::size_t>(*rows[it->second].sequence)));
    const Eigen::Vector3d ned = local.to_ned({e["lat"].get<double>() * 1e-7, e["lon"].get<double>() * 1e-7, f.alt_m});
    gi_err.push_back((ned.head<2>() - tr.uav_ned_m->head<2>()).norm());
  }
  std::printf("FC simulator: %zu GPS_INPUT (%zu 3D), horizontal RMS %.4f m against the truth\n", gps_inputs, gps_valid,
              rms(gi_err));
  EXPECT_GE(interval_requests, 1U);
  EXPECT_GE(gps_valid, 25U);
  EXPECT_LE(rms(gi_err), 0.10);

  // --- the FC parser models on what tvpd sent -------------------------------------------
  Px4NmeaOracle px4;
  const std::string nmea_bytes = nmea.data();
  px4.feed(nmea_bytes);
  EXPECT_EQ(px4.stats().checksum_errors, 0U);
  EXPECT_EQ(px4.stats().ignored, 0U);
  EXPECT_EQ(px4.stats().positions_dropped, 0U);
  EXPECT_EQ(px4.reports().size(), static_cast<std::size_t>(count_of(nmea_bytes, "GGA,")));
  std::size_t px4_valid = 0;
  for (std::size_t k = 0; k < px4.reports().size(); ++k) {
    const Px4Report& r = px4.reports()[k];
    if (k > 0) {
      EXPECT_GT(r.time_utc_usec, px4.reports()[k - 1].time_utc_usec);
    }
    if (r.fix_type != 3) continue;
    const auto it = by_cs.find((static_cast<std::int64_t>(r.time_utc_usec) * 1000 + 5'000'000) / 10'000'000);
    if (it == by_cs.end()) {
      std::printf("PX4 report at %llu µs matches no frame\n", static_cast<unsigned long long>(r.time_utc_usec));
      continue;
    }
    ++px4_valid;
    EXPECT_NEAR(r.latitude_deg, fixes[it->second].lat_deg, 1e-7);
    EXPECT_NEAR(r.longitude_deg, fixes[it->second].lon_deg, 1e-7);
  }
  ArduPilotNmeaOracle ap;
  const std::vector<std::uint32_t> arrival = nmea_arrival_ms(nmea_bytes, 115200);
  for (std::size_t i = 0; i < nmea_bytes.size(); ++i) ap.feed(static_cast<std::uint8_t>(nmea_bytes[i]), arrival[i]);
  ArduPilotGpsInputOracle gi;
  const std::string mav_bytes = slurp(d.path() / "mav.bin");
  gi.feed({reinterpret_cast<const std::uint8_t*>(mav_bytes.data()), mav_bytes.size()});
  std::size_t aligned = 0, gi3 = 0;
  for (const ApGpsInputState& s : gi.messages()) {
    if (s.status != 3) continue;
    ++gi3;
    aligned += s.time_aligned;
  }
  std::printf("FC models: PX4 %zu reports (%zu 3D), ArduPilot NMEA %zu fixes, GPS_INPUT %zu 3D (%zu time-aligned)\n",
              px4.reports().size(), px4_valid, ap.fixes().size(), gi3, aligned);
  EXPECT_GE(px4_valid, 20U);
  EXPECT_EQ(ap.fixes().size(), px4.reports().size()) << "one ArduPilot fix per epoch";
  EXPECT_EQ(aligned, gi3) << "every 3D GPS_INPUT carries its GPS week and time of week";

  // --- the exit summary -------------------------------------------------------------------
  EXPECT_NE(log.find("latency exposure -> serial"), std::string::npos) << log;
  EXPECT_NE(log.find("<5>daemon: ready:"), std::string::npos) << log;
}

}  // namespace
}  // namespace tvp::test

namespace tvp::test {
namespace {

/// systemd's side of sd_notify(3): a datagram socket that keeps every message.
class NotifySocket {
 public:
  explicit NotifySocket(std::string path) : path_(std::move(path)) {
    fd_ = ::socket(AF_UNIX, SOCK_DGRAM | SOCK_CLOEXEC, 0);
    sockaddr_un a{};
    a.sun_family = AF_UNIX;
    std::snprintf(a.sun_path, sizeof a.sun_path, "%s", path_.c_str());
    bound_ = ::bind(fd_, reinterpret_cast<sockaddr*>(&a), sizeof a) == 0;
    reader_ = std::thread([this] {
      char b[4096];
      while (!stop_) {
        pollfd p{fd_, POLLIN, 0};
        if (::poll(&p, 1, 20) <= 0) continue;
        const ssize_t n = ::recv(fd_, b, sizeof b, 0);
        if (n <= 0) continue;
        std::lock_guard lock(mutex_);
        messages_.emplace_back(std::chrono::steady_clock::now(), std::string(b, static_cast<std::size_t>(n)));
      }
    });
  }
  ~NotifySocket() {
    stop_ = true;
    reader_.join();
    ::close(fd_);
  }
  [[nodiscard]] bool bound() const { return bound_; }
  [[nodiscard]] const std::string& path() const { return path_; }
  /// Every assignment received (one message may hold several lines), with its arrival.
  [[nodiscard]] std::vector<std::pair<std::chrono::steady_clock::time_point, std::string>> lines() const {
    std::lock_guard lock(mutex_);
    std::vector<std::pair<std::chrono::steady_clock::time_point, std::string>> out;
    for (const auto& [t, m] : messages_) {
      std::istringstream in(m);
      for (std::string l; std::getline(in, l);) out.emplace_back(t, l);
    }
    return out;
  }

 private:
  std::string path_;
  int fd_ = -1;
  bool bound_ = false;
  std::atomic<bool> stop_{false};
  mutable std::mutex mutex_;
  std::vector<std::pair<std::chrono::steady_clock::time_point, std::string>> messages_;
  std::thread reader_;
};

/// The UTC seconds of day of every GGA in an NMEA byte stream, in order.
std::vector<double> gga_times_s(const std::string& nmea) {
  std::vector<double> out;
  std::istringstream in(nmea);
  for (std::string line; std::getline(in, line);) {
    const auto at = line.find("GGA,");
    if (at == std::string::npos || line.size() < at + 13) continue;
    const std::string hhmmss = line.substr(at + 4, line.find(',', at + 4) - (at + 4));
    if (hhmmss.size() < 6) continue;
    out.push_back(std::stod(hhmmss.substr(0, 2)) * 3600 + std::stod(hhmmss.substr(2, 2)) * 60 + std::stod(hhmmss.substr(4)));
  }
  return out;
}

double median(std::vector<double> v) {
  if (v.empty()) return 0.0;
  std::sort(v.begin(), v.end());
  return v[v.size() / 2];
}

// One real-time run of ~7 s with everything that goes wrong in the field, in turn:
//   systemd's notification socket (READY, WATCHDOG while frames are processed, STATUS,
//   RELOADING around a SIGHUP, STOPPING); a SIGHUP with a broken file (refused, the running
//   configuration stays, named by file:line:key) and one with a good file (NMEA at 10 Hz
//   instead of 5 from then on); the NMEA port unplugged for 0.8 s and plugged back in (tvpd
//   reopens it by itself); the FC's telemetry stopping for 2 s (no valid fix for any frame
//   exposed in the gap beyond [smoothing] hold_s, one STATUSTEXT to the FC, valid fixes
//   again afterwards).
TEST(Tvpd, SystemdProtocolReloadUnplugAndTelemetryGap) {
  const Tools& t = tools();
  if (t.socat.empty()) GTEST_SKIP() << "socat not installed";
  const fs::path rec = flight();
  TempDir d("tvpd-faults");
  SocatPair mav(t.socat, d / "mav", d / "mav-fc", d.path());
  auto nmea = std::make_unique<LinkedPty>(d / "gps");
  NotifySocket notify(d / "notify.sock");
  ASSERT_TRUE(notify.bound());

  const std::string good = base_config(rec, d / "gps", d / "mav", d.path() / "rec");
  write_text(d.path() / "tvpd.toml", good);
  const double lead = lead_s(rec);
  // The FC's telemetry stops 3.3 s into tvpd's run, for 2 s (the simulator counts from its start).
  const double gap_start_s = lead + 3.3, gap_s = 2.0;
  Proc sim({t.python, t.fc_sim, "--port", d / "mav-fc", "--recording", rec.string(), "--log", d / "sim.jsonl", "--gap",
            std::to_string(gap_start_s) + "," + std::to_string(gap_s)},
           d / "sim.out", d / "sim.err");
  std::this_thread::sleep_for(std::chrono::duration<double>(lead));
  const auto t0 = std::chrono::steady_clock::now();
  Proc tvpd({t.tvpd, "--config", d / "tvpd.toml"}, d / "tvpd.out", d / "tvpd.err",
            {{"NOTIFY_SOCKET", notify.path()}, {"WATCHDOG_USEC", "1000000"}});
  ASSERT_TRUE(tvpd.started());
  const auto at = [&](double s) { std::this_thread::sleep_until(t0 + std::chrono::duration<double>(s)); };

  // SIGHUP with a broken file, then with a good one that changes the NMEA rate.
  at(1.8);
  write_text(d.path() / "tvpd.toml", good + "[smoothing]\nstep_h_m = \"abc\"\n");
  tvpd.signal(SIGHUP);
  at(2.3);
  write_text(d.path() / "tvpd.toml",
             [&] {
               std::string c = good;
               c.replace(c.find("baud = 115200\n"), 14, "baud = 115200\nrate_hz = 10\n");
               return c;
             }());
  tvpd.signal(SIGHUP);
  // The NMEA adapter unplugged and plugged back in.
  at(3.0);
  const std::size_t before_unplug = nmea->data().size();
  nmea.reset();
  at(3.8);
  nmea = std::make_unique<LinkedPty>(d / "gps");
  at(7.2);
  ASSERT_TRUE(tvpd.running()) << slurp(d.path() / "tvpd.err");
  tvpd.signal(SIGTERM);
  const std::optional<int> code = tvpd.wait(5000ms);
  const auto stopped = std::chrono::steady_clock::now();
  sim.signal(SIGTERM);
  sim.wait(5000ms);
  const std::string log = slurp(d.path() / "tvpd.err");
  ASSERT_EQ(code, 0) << log;
  const std::string after_replug = nmea->data();
  nmea.reset();

  // --- systemd ---------------------------------------------------------------------------
  const auto lines = notify.lines();
  std::optional<std::chrono::steady_clock::time_point> ready, stopping;
  std::size_t watchdogs = 0, reloading = 0, readies = 0;
  std::string status;
  for (const auto& [when, l] : lines) {
    if (l == "READY=1") {
      ++readies;
      if (!ready) ready = when;
    }
    if (l == "WATCHDOG=1") ++watchdogs;
    if (l == "RELOADING=1") ++reloading;
    if (l == "STOPPING=1") stopping = when;
    if (l.rfind("STATUS=", 0) == 0) status = l;  // the last one: running, not starting
  }
  ASSERT_TRUE(ready) << log;
  EXPECT_LT(*ready - t0, 3s) << "READY=1 once frames flow and the FC link is up";
  EXPECT_EQ(reloading, 2U) << "one RELOADING=1 per SIGHUP";
  EXPECT_EQ(readies, 3U) << "READY=1 at start and after each reload";
  // Every 0.5 s (half of WATCHDOG_USEC) over about 7 s while frames are processed.
  EXPECT_GE(watchdogs, 8U);
  ASSERT_TRUE(stopping) << "STOPPING=1 on SIGTERM";
  EXPECT_LE(*stopping, stopped);
  EXPECT_NE(status.find("FC up"), std::string::npos) << status;
  EXPECT_NE(status.find("latency p50"), std::string::npos) << status;

  // --- SIGHUP ----------------------------------------------------------------------------
  EXPECT_NE(log.find("SIGHUP: reload refused, the running configuration stays"), std::string::npos) << log;
  EXPECT_NE(log.find("tvpd.toml:" ), std::string::npos);
  EXPECT_NE(log.find("[smoothing] step_h_m"), std::string::npos) << "the refusal names the key: " << log;
  EXPECT_NE(log.find("reloaded"), std::string::npos) << log;
  // NMEA at 10 Hz after the reload (the replugged port's stream is entirely after it).
  std::vector<double> dt;
  const std::vector<double> tt = gga_times_s(after_replug);
  for (std::size_t k = 1; k < tt.size(); ++k) dt.push_back(tt[k] - tt[k - 1]);
  std::printf("NMEA: %zu bytes before the unplug, %zu GGA after the replug, median interval %.3f s\n", before_unplug,
              tt.size(), median(dt));
  EXPECT_GT(before_unplug, 0U);
  ASSERT_GE(tt.size(), 10U) << "NMEA resumes on the replugged port: " << log;
  EXPECT_NEAR(median(dt), 0.1, 0.02) << "rate_hz = 10 from the reload on";
  EXPECT_NE(log.find("lost"), std::string::npos) << log;

  // --- the telemetry gap -----------------------------------------------------------------
  const std::vector<fs::path> parts = parts_under(d.path() / "rec");
  ASSERT_FALSE(parts.empty()) << log;
  // The reload started a new part; the gap is in the last one.
  const recording::TelemetryLog tel = recording::read_telemetry_csv((parts.back() / "telemetry.csv").string());
  std::int64_t gap_from = 0, gap_to = 0;
  for (std::size_t k = 1; k < tel.attitude.size(); ++k)
    if (tel.attitude[k].t_ns - tel.attitude[k - 1].t_ns > gap_to - gap_from) {
      gap_from = tel.attitude[k - 1].t_ns;
      gap_to = tel.attitude[k].t_ns;
    }
  const double gap_seen_s = static_cast<double>(gap_to - gap_from) * 1e-9;
  EXPECT_NEAR(gap_seen_s, gap_s, 0.2) << "the telemetry gap in the recording";
  constexpr std::int64_t kHoldNs = 200'000'000, kFramePeriodNs = 34'000'000;
  std::size_t in_gap = 0, valid_in_gap = 0, valid_after = 0;
  for (const fs::path& p : parts)
    for (const Fix& f : recording::read_fixes_csv((p / "fixes.csv").string())) {
      // The smoother holds the last output for [smoothing] hold_s (0.2 s) without a
      // measurement; after that and one frame period, nothing may be valid.
      if (f.t_ns > gap_from + kHoldNs + kFramePeriodNs && f.t_ns < gap_to) {
        ++in_gap;
        valid_in_gap += f.valid ? 1 : 0;
      }
      if (f.t_ns > gap_to) valid_after += f.valid ? 1 : 0;
    }
  std::printf("telemetry gap %.2f s: %zu fixes in it after the hold (%zu valid), %zu valid after it\n", gap_seen_s, in_gap,
              valid_in_gap, valid_after);
  EXPECT_GE(in_gap, 40U) << "frames go on during the gap";
  EXPECT_EQ(valid_in_gap, 0U) << "no fix is valid without telemetry, beyond the hold";
  EXPECT_GE(valid_after, 10U) << "and it recovers by itself";
  std::size_t stale_texts = 0, back_texts = 0;
  for (const auto& e : json_lines(d.path() / "sim.jsonl")) {
    if (e["event"] != "STATUSTEXT") continue;
    stale_texts += e["text"] == "tvp: FC telemetry stale, no fix";
    back_texts += e["text"] == "tvp: FC telemetry back";
  }
  EXPECT_EQ(stale_texts, 1U) << "STATUSTEXT once per event";
  EXPECT_EQ(back_texts, 1U);
}

}  // namespace
}  // namespace tvp::test
