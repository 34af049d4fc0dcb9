// End-to-end bars of issue 4, through the real command-line tools: tvp-sim renders a
// short flight, tvp-replay runs the pipeline over it with --reference truth.csv, and the
// figures in summary.json (or fixes.csv) are checked. Flights are rendered into the build
// tree once and reused while tvp-sim and the command line are unchanged.
//
// Flights are short to keep CI fast; where that changes what a bar measures the test says
// so (e.g. the landing descends far faster than a real one).

#include <sys/stat.h>
#include <sys/wait.h>

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <sstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "fc_stream_checks.hpp"
#include "tvp/config/config.hpp"
#include "tvp/link/mavlink.hpp"
#include "tvp/link/nmea.hpp"
#include "tvp/link/utc_time.hpp"
#include "tvp/recording/files.hpp"
#include "tvp/recording/frames.hpp"

namespace fs = std::filesystem;
using nlohmann::json;

namespace {

const std::string kSim = TVP_SIM_EXE;
const std::string kReplay = TVP_REPLAY_EXE;
const fs::path kDir = TVP_E2E_DIR;

std::string slurp(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::ostringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

void rewrite(const fs::path& file, const std::string& text) { std::ofstream(file, std::ios::binary) << text; }

/// Runs a shell command, stdout+stderr into log; returns the exit status.
int run(const std::string& cmd, const fs::path& log) {
  const int rc = std::system((cmd + " > '" + log.string() + "' 2>&1").c_str());
  return WIFEXITED(rc) ? WEXITSTATUS(rc) : 128;
}

/// Renders (or reuses) a flight; args are tvp-sim options besides --out.
fs::path render(const std::string& name, const std::string& args) {
  fs::create_directories(kDir);
  const fs::path dir = kDir / name;
  struct stat st {};
  ::stat(kSim.c_str(), &st);
  const std::string stamp = args + "\n" + std::to_string(st.st_mtime) + "\n";
  if (fs::exists(dir / ".rendered") && slurp(dir / ".rendered") == stamp) return dir;
  fs::remove_all(dir);
  const fs::path log = kDir / (name + ".sim.log");
  const int rc = run(kSim + " --out '" + dir.string() + "' " + args, log);
  if (rc != 0) {
    ADD_FAILURE() << "tvp-sim failed (" << rc << "):\n" << slurp(log);
    return dir;
  }
  std::ofstream(dir / ".rendered") << stamp;
  return dir;
}

/// Replays with --reference truth.csv; returns summary.json (empty on failure).
json replay(const fs::path& rec, const std::string& out_name, const std::string& extra = "") {
  const fs::path out = kDir / out_name;
  fs::remove_all(out);
  const fs::path log = kDir / (out_name + ".replay.log");
  const int rc = run(kReplay + " '" + rec.string() + "' --reference '" + (rec / "truth.csv").string() + "' --out '" +
                         out.string() + "' " + extra,
                     log);
  if (rc != 0) {
    ADD_FAILURE() << "tvp-replay failed (" << rc << "):\n" << slurp(log);
    return json{};
  }
  std::cout << slurp(log);  // the table, for the test log
  return json::parse(slurp(out / "summary.json"));
}

double hrms(const json& s) { return s.at("reference").at("horizontal_m").at("rms").get<double>(); }

std::vector<std::uint8_t> bytes_of(const fs::path& p) {
  const std::string s = slurp(p);
  return {s.begin(), s.end()};
}

/// The FC streams of a replay through the firmware oracles (tests/link/fc_stream_checks.hpp),
/// each fix stamped with its frame's recorded UTC (frames.csv utc_ns, constant offset).
tvp::test::FcStreamSummary check_replay_streams(const fs::path& rec, const fs::path& out) {
  const auto fixes = tvp::recording::read_fixes_csv((out / "fixes.csv").string());
  const auto frames = tvp::recording::read_frames_csv((rec / "frames.csv").string());
  std::vector<std::int64_t> utc;
  for (const auto& f : frames) {
    EXPECT_TRUE(f.utc_ns.has_value()) << "tvp-sim writes utc_ns";
    utc.push_back(f.utc_ns.value_or(0));
  }
  const tvp::config::Config cfg = tvp::config::load_file((rec / "config.toml").string());
  const auto sum = tvp::test::check_fc_streams(slurp(out / "nmea.txt"), bytes_of(out / "mavlink.bin"), fixes, utc,
                                               cfg.outputs);
  std::printf("FC oracles on %s: %zu epochs; PX4 %zu reports (%zu fix_type 3, %zu fix_type 0, %zu with heading; "
              "worst |dlat| %.1e deg |dlon| %.1e deg |dalt| %.4f m); ArduPilot NMEA %zu fixes (%zu 3D, %zu NO_FIX, %zu "
              "with heading); GPS_INPUT %zu (%zu time-aligned)\n",
              out.filename().c_str(), sum.epochs, sum.px4_reports, sum.px4_valid, sum.px4_invalid, sum.px4_heading,
              sum.px4_worst_dlat_deg, sum.px4_worst_dlon_deg, sum.px4_worst_dalt_m, sum.ap_fixes, sum.ap_valid,
              sum.ap_invalid, sum.ap_heading, sum.gps_inputs, sum.gps_inputs_aligned);
  return sum;
}

TEST(ReplayE2E, Hover220ExactTelemetry) {
  // The paper's camera (1920×1080, 70°); 1 s of hover keeps the render under ~30 s.
  const fs::path rec = render("hover220_exact", "--scenario hover --height-m 220 --width 1920 --height 1080 "
                                                "--duration-s 1 --noise-model none --seed 11");
  const json s = replay(rec, "hover220_exact.out");
  ASSERT_FALSE(s.is_null());
  EXPECT_GE(s["availability"].get<double>(), 0.95);
  EXPECT_LE(hrms(s), 0.10);

  // Deterministic: the same input gives a byte-identical fixes.csv.
  const json again = replay(rec, "hover220_exact.again");
  ASSERT_FALSE(again.is_null());
  const std::string a = slurp(kDir / "hover220_exact.out" / "fixes.csv");
  EXPECT_FALSE(a.empty());
  EXPECT_EQ(a, slurp(kDir / "hover220_exact.again" / "fixes.csv"));
}

TEST(ReplayE2E, Hover220PaperNoise) {
  const fs::path rec = render("hover220_noise", "--scenario hover --height-m 220 --width 1920 --height 1080 "
                                                "--duration-s 1 --noise-model paper --seed 12");
  const json s = replay(rec, "hover220_noise.out");
  ASSERT_FALSE(s.is_null());
  EXPECT_GE(s["availability"].get<double>(), 0.95);
  EXPECT_LE(hrms(s), 1.0);
}

TEST(ReplayE2E, Hover320PaperNoise) {
  const fs::path rec = render("hover320_noise", "--scenario hover --height-m 320 --width 1920 --height 1080 "
                                                "--duration-s 1 --noise-model paper --seed 13");
  const json s = replay(rec, "hover320_noise.out");
  ASSERT_FALSE(s.is_null());
  EXPECT_GE(s["availability"].get<double>(), 0.95);
  EXPECT_LE(hrms(s), 1.4);
}

TEST(ReplayE2E, Landing60To0p3) {
  // 640×360 and 6 s instead of a minute: the descent reaches ~40 m/s high up, so the
  // vertical step limit is raised for this flight (2 m per frame); the horizontal and
  // heading limits stay at their defaults.
  const fs::path rec = render("landing", "--scenario landing --start-height-m 60 --end-height-m 0.3 --width 640 "
                                         "--height 360 --duration-s 6 --max-supersample 3 --seed 14");
  const json s = replay(rec, "landing.out", "--set smoothing.step_v_m=2.0");
  ASSERT_FALSE(s.is_null());
  EXPECT_GE(s["availability"].get<double>(), 0.99);
  EXPECT_LE(s["reference"]["heading_deg"]["rms"].get<double>(), 0.5);
  bool checked = false;
  for (const json& b : s["reference"]["height_bands"]) {
    if (b["lo_m"].get<double>() == 0.0 && b["hi_m"].get<double>() == 5.0) {
      EXPECT_GT(b["horizontal_m"]["count"].get<int>(), 30);
      EXPECT_LE(b["horizontal_m"]["rms"].get<double>(), 0.05);
      checked = true;
    }
  }
  EXPECT_TRUE(checked) << "no 0-5 m band in the summary";
  // Both targets were used (the big/small switch happened).
  EXPECT_GT(s["targets"]["big"].get<int>(), 0);
  EXPECT_GT(s["targets"]["small"].get<int>(), 0);

  // The FC streams of this replay: every epoch accepted with its own heading by both FCs.
  const auto fc = check_replay_streams(rec, kDir / "landing.out");
  EXPECT_NEAR(static_cast<double>(fc.epochs), 30.0, 1.0);  // 5 Hz for 6 s
  EXPECT_GE(fc.px4_heading + 1, fc.px4_valid);
  EXPECT_EQ(fc.ap_heading, fc.px4_heading);
}

TEST(ReplayE2E, AttitudeLagInterpolationAtExposureTime) {
  // Rocking ±5° at 0.5 Hz at 220 m, 50 Hz attitude, exact values: the only error left is
  // the time alignment. The same flight with the newest sample before the exposure
  // instead of the slerp shows what interpolation gains.
  const fs::path rec = render("rocking220", "--scenario hover --height-m 220 --width 1280 --height 720 --duration-s 2 "
                                            "--rock-deg 5 --rock-hz 0.5 --noise-model none --seed 15");
  const json s = replay(rec, "rocking220.out");
  ASSERT_FALSE(s.is_null());
  const json latest = replay(rec, "rocking220.latest", "--set telemetry.attitude_mode=latest");
  ASSERT_FALSE(latest.is_null());
  std::cout << "rocking ±5° at 220 m: horizontal RMS " << hrms(s) << " m interpolated, " << hrms(latest)
            << " m with the latest sample\n";
  EXPECT_GE(s["availability"].get<double>(), 0.95);
  EXPECT_LE(hrms(s), 1.0);
  EXPECT_LT(hrms(s), hrms(latest));
}

TEST(ReplayE2E, TargetLeavesTheImage) {
  // 20 m, 320×180: the `leave` scenario is out of view for ~27 % of the flight: 3 s+ of 12 s.
  const fs::path rec = render("leave", "--scenario leave --height-m 20 --width 320 --height 180 --duration-s 12 "
                                       "--seed 16");
  const json s = replay(rec, "leave.out");
  ASSERT_FALSE(s.is_null());
  const json& v = s["visibility"];
  ASSERT_FALSE(v.is_null());
  ASSERT_GE(v["invisible_episodes"].size(), 1u);
  for (const json& e : v["invisible_episodes"]) {
    EXPECT_GE(e["duration_s"].get<double>(), 3.0);
    EXPECT_LE(e["valid_after_loss_max_s"].get<double>(), 0.2 + 1e-9);  // the default hold_s
    const int frames = e["reacquired_after_frames"].get<int>();
    EXPECT_GE(frames, 1);
    EXPECT_LE(frames, 3);
  }
  EXPECT_EQ(v["valid_fixes_target_invisible_beyond_hold"].get<int>(), 0);

  // The serial streams the daemon would have sent: NMEA at 5 Hz, MAVLink HEARTBEAT at 1 Hz
  // and GPS_INPUT at 5 Hz (the [outputs] defaults), every byte intact, and "no fix" in GGA
  // about as often as the fixes were invalid.
  const double duration_s = 12.0;
  const int frames = s["frames"].get<int>();
  const double invalid_fraction = 1.0 - s["valid_fixes"].get<double>() / frames;
  struct Gga : tvp::link::NmeaReader::Sink {
    int fix = 0, no_fix = 0;
    void on_sentence(const tvp::link::NmeaSentence& sentence) override {
      if (auto g = tvp::link::parse_gga(sentence)) (g->quality > 0 ? fix : no_fix) += 1;
    }
  } gga;
  tvp::link::NmeaReader nmea;
  const std::string nmea_bytes = slurp(kDir / "leave.out" / "nmea.txt");
  nmea.feed(reinterpret_cast<const std::uint8_t*>(nmea_bytes.data()), nmea_bytes.size(), gga);
  EXPECT_EQ(nmea.stats().checksum_errors, 0u);
  EXPECT_EQ(nmea.stats().garbage_bytes, 0u);
  EXPECT_NEAR(gga.fix + gga.no_fix, 5.0 * duration_s, 2.0);
  EXPECT_GT(gga.no_fix, 0);
  EXPECT_NEAR(static_cast<double>(gga.no_fix) / (gga.fix + gga.no_fix), invalid_fraction, 0.1);

  struct Frames : tvp::link::MavlinkSink {
    int heartbeats = 0, gps_inputs = 0;
    void on_frame(std::uint32_t msgid, std::uint8_t, std::uint8_t) override {
      heartbeats += msgid == 0 ? 1 : 0;
      gps_inputs += msgid == 232 ? 1 : 0;  // GPS_INPUT
    }
  } mav;
  tvp::link::MavlinkConfig ours_as_peer;  // accept frames from tvp's own ids
  ours_as_peer.fc_component_id = ours_as_peer.component_id;
  tvp::link::MavlinkReader reader(ours_as_peer);
  const std::string mav_bytes = slurp(kDir / "leave.out" / "mavlink.bin");
  reader.feed(std::span(reinterpret_cast<const std::uint8_t*>(mav_bytes.data()), mav_bytes.size()), 0, mav);
  EXPECT_EQ(reader.stats().crc_errors, 0u);
  EXPECT_EQ(reader.stats().garbage_bytes, 0u);
  EXPECT_NEAR(mav.heartbeats, 1.0 * duration_s, 1.0);
  EXPECT_NEAR(mav.gps_inputs, 5.0 * duration_s, 2.0);

  // What PX4 and ArduPilot make of them: every epoch accepted, invalid ones as no fix.
  const auto sum = check_replay_streams(rec, kDir / "leave.out");
  EXPECT_GT(sum.px4_valid, 20u);
  EXPECT_GT(sum.px4_invalid, 5u);
  EXPECT_EQ(sum.ap_valid, sum.px4_valid);
  EXPECT_EQ(sum.ap_invalid, sum.px4_invalid);
}

// frames.csv of `rec` rewritten: utc_ns per row from f(index, t_ns, recorded utc_ns) (nullopt
// = empty cell).
template <typename F>
fs::path with_utc(const fs::path& rec, const std::string& name, F&& f) {
  const fs::path dst = kDir / name;
  fs::remove_all(dst);
  fs::copy(rec, dst, fs::copy_options::recursive);
  auto rows = tvp::recording::read_frames_csv((rec / "frames.csv").string());
  for (auto& r : rows) r.utc_ns = f(r.index, r.t_ns, r.utc_ns.value_or(0));
  fs::remove(dst / "frames.csv");
  tvp::recording::write_frames_csv((dst / "frames.csv").string(), rows);
  return dst;
}

struct Stamps {
  std::vector<double> px4_time_of_day;
  std::vector<std::uint64_t> px4_utc_us;
  std::vector<std::pair<std::uint16_t, std::uint32_t>> gps_week_ms;
  std::size_t epochs = 0, dropped = 0;
};
Stamps stamps_of(const fs::path& out) {
  Stamps st;
  const std::string nmea = slurp(out / "nmea.txt");
  for (std::size_t p = nmea.find("GGA,"); p != std::string::npos; p = nmea.find("GGA,", p + 1)) ++st.epochs;
  tvp::test::Px4NmeaOracle px4;
  px4.feed(nmea);
  st.dropped = px4.stats().positions_dropped;
  for (const auto& r : px4.reports()) {
    st.px4_time_of_day.push_back(r.utc_time_of_day);
    st.px4_utc_us.push_back(r.time_utc_usec);
  }
  tvp::test::ArduPilotGpsInputOracle gi;
  gi.feed(bytes_of(out / "mavlink.bin"));
  for (const auto& g : gi.messages()) st.gps_week_ms.emplace_back(g.time_week, g.time_week_ms);
  return st;
}

TEST(ReplayE2E, TimeComesFromTheRecordingOrTheFallbackAndNeverGoesBack) {
  // Its own render (tests run in parallel: another test's render must not be rewritten under it).
  const fs::path good = render("utc_small", "--scenario hover --height-m 20 --width 320 --height 180 --duration-s 1 --seed 18");
  const auto frames = tvp::recording::read_frames_csv((good / "frames.csv").string());
  ASSERT_EQ(frames.size(), 30u);
  auto replay_quiet = [&](const fs::path& rec, const std::string& name) {
    const fs::path out = kDir / name;
    fs::remove_all(out);
    EXPECT_EQ(run(kReplay + " '" + rec.string() + "' --quiet --out '" + out.string() + "'", kDir / (name + ".log")), 0)
        << slurp(kDir / (name + ".log"));
    return stamps_of(out);
  };
  auto increasing = [](const Stamps& st) {
    EXPECT_EQ(st.dropped, 0u);
    EXPECT_EQ(st.px4_utc_us.size(), st.epochs) << "PX4 took every epoch";
    for (std::size_t i = 1; i < st.px4_utc_us.size(); ++i) EXPECT_GT(st.px4_utc_us[i], st.px4_utc_us[i - 1]) << i;
    for (std::size_t i = 1; i < st.gps_week_ms.size(); ++i) EXPECT_GT(st.gps_week_ms[i], st.gps_week_ms[i - 1]) << i;
  };

  // (a) The recording's UTC (tvp-sim: 2024-06-01T10:00:00Z at the first frame).
  const Stamps a = replay_quiet(good, "utc_recorded.out");
  increasing(a);
  ASSERT_FALSE(a.px4_utc_us.empty());
  EXPECT_EQ(a.px4_utc_us.front() / 1000, static_cast<std::uint64_t>(*frames.front().utc_ns / 1'000'000));
  EXPECT_EQ(a.px4_utc_us.front() / 1000, 1'717'236'000'000ULL);

  // (b) No utc_ns column: the fallback, 2020-01-01T00:00:00Z + CLOCK_MONOTONIC.
  const fs::path none = with_utc(good, "utc_none", [](auto, auto, auto) { return std::optional<std::int64_t>(); });
  EXPECT_EQ(slurp(none / "frames.csv").substr(0, 11), "index,t_ns\n");
  const Stamps b = replay_quiet(none, "utc_none.out");
  increasing(b);
  ASSERT_FALSE(b.px4_utc_us.empty());
  EXPECT_NEAR(static_cast<double>(b.px4_utc_us.front()) * 1e3,
              static_cast<double>(tvp::link::kFallbackUtcUnixNs + frames.front().t_ns), 5e6);  // 10 ms print resolution

  // (c) A recorder whose clock appeared after 10 frames (fallback → recording: a step forward)
  // and was stepped back by 0.5 s at frame 20 (slewed, not followed back).
  const fs::path switched = with_utc(good, "utc_switch", [](std::int64_t i, std::int64_t, std::int64_t u) {
    return i < 10 ? std::optional<std::int64_t>() : std::optional<std::int64_t>(i < 20 ? u : u - 500'000'000);
  });
  const Stamps c = replay_quiet(switched, "utc_switch.out");
  increasing(c);
  ASSERT_GE(c.px4_utc_us.size(), 4u);
  EXPECT_LT(c.px4_utc_us.front(), 1'600'000'000'000'000ULL) << "first epochs on the fallback (2020)";
  EXPECT_GT(c.px4_utc_us.back(), 1'717'236'000'000'000ULL) << "then the recording's 2024 clock";
  // Same input, same bytes.
  (void)replay_quiet(switched, "utc_switch.again");
  EXPECT_EQ(slurp(kDir / "utc_switch.out" / "nmea.txt"), slurp(kDir / "utc_switch.again" / "nmea.txt"));
  EXPECT_EQ(slurp(kDir / "utc_switch.out" / "mavlink.bin"), slurp(kDir / "utc_switch.again" / "mavlink.bin"));
}

TEST(ReplayE2E, SixtySecondsWithoutTargetGiveNoValidFix) {
  // Textured ground with lines, target-sized rectangles, a helipad and shadows, 30 m up;
  // 15 frames/s (900 full-frame searches) keeps the render under a minute.
  const fs::path rec = render("no_target", "--scenario no-target --height-m 30 --width 320 --height 180 "
                                           "--duration-s 60 --fps 15 --seed 17");
  const json s = replay(rec, "no_target.out", "--quiet");
  ASSERT_FALSE(s.is_null());
  EXPECT_EQ(s["frames"].get<int>(), 900);
  EXPECT_EQ(s["valid_fixes"].get<int>(), 0);
}

TEST(ReplayE2E, PlainVideoWithTelemetryAndAnnotatedVideo) {
  // Equipment other than tvpd gives a video and a telemetry CSV: replay them with
  // --telemetry/--frames/--config instead of a recording directory.
  const fs::path rec = render("plain", "--scenario hover --height-m 25 --width 320 --height 180 --duration-s 1 --seed 19");
  const fs::path out = kDir / "plain.out";
  fs::remove_all(out);
  const std::string video = fs::exists(rec / "video.mkv") ? (rec / "video.mkv").string() : (rec / "frames").string();
  const fs::path log = kDir / "plain.replay.log";
  const int rc = run(kReplay + " '" + video + "' --telemetry '" + (rec / "telemetry.csv").string() + "' --frames '" +
                         (rec / "frames.csv").string() + "' --config '" + (rec / "config.toml").string() + "' --out '" +
                         out.string() + "' --video-out '" + (out / "annotated.mkv").string() + "' --quiet",
                     log);
  ASSERT_EQ(rc, 0) << slurp(log);
  const json s = json::parse(slurp(out / "summary.json"));
  EXPECT_EQ(s["frames"].get<int>(), 30);
  EXPECT_GE(s["availability"].get<double>(), 0.95);
  EXPECT_EQ(tvp::recording::read_fixes_csv((out / "fixes.csv").string()).size(), 30u);
  auto source = tvp::recording::FrameSource::open((out / "annotated.mkv").string());
  cv::Mat frame;
  int n = 0;
  while (source->read(frame)) ++n;
  EXPECT_EQ(n, 30);
  EXPECT_EQ(frame.cols, 320);
  EXPECT_TRUE(fs::exists(out / "north_east.png"));

  // An RTK-style reference (WGS84 only) is converted through [survey] and gives the same
  // accuracy as the renderer's NED truth.
  {
    std::istringstream in(slurp(rec / "truth.csv"));
    std::string header, line;
    std::getline(in, header);
    std::vector<std::string> names;
    std::stringstream hs(header);
    for (std::string c; std::getline(hs, c, ',');) names.push_back(c);
    auto col = [&](const std::string& column) {
      return static_cast<std::size_t>(std::find(names.begin(), names.end(), column) - names.begin());
    };
    const std::size_t it = col("t_ns"), ilat = col("lat_deg"), ilon = col("lon_deg"), ialt = col("alt_m");
    ASSERT_LT(std::max({it, ilat, ilon, ialt}), names.size());
    std::string rtk = "t_ns,lat_deg,lon_deg,alt_m\n";
    while (std::getline(in, line)) {
      std::vector<std::string> cells;
      std::stringstream ls(line);
      for (std::string c; std::getline(ls, c, ',');) cells.push_back(c);
      rtk += cells[it] + "," + cells[ilat] + "," + cells[ilon] + "," + cells[ialt] + "\n";
    }
    rewrite(kDir / "plain_rtk.csv", rtk);
  }
  const fs::path out_ned = kDir / "plain.ned", out_rtk = kDir / "plain.rtk";
  fs::remove_all(out_ned);
  fs::remove_all(out_rtk);
  ASSERT_EQ(run(kReplay + " '" + rec.string() + "' --quiet --out '" + out_ned.string() + "' --reference '" +
                    (rec / "truth.csv").string() + "'",
                log),
            0)
      << slurp(log);
  ASSERT_EQ(run(kReplay + " '" + rec.string() + "' --quiet --out '" + out_rtk.string() + "' --reference '" +
                    (kDir / "plain_rtk.csv").string() + "'",
                log),
            0)
      << slurp(log);
  const json ned = json::parse(slurp(out_ned / "summary.json"));
  const json rtk = json::parse(slurp(out_rtk / "summary.json"));
  EXPECT_EQ(rtk["reference"]["matched_fixes"], ned["reference"]["matched_fixes"]);
  // The WGS84 columns carry 1e-10° (≈ 11 µm): the two agree to well under a millimetre.
  EXPECT_NEAR(rtk["reference"]["horizontal_m"]["rms"].get<double>(), ned["reference"]["horizontal_m"]["rms"].get<double>(),
              1e-3);
}

// ---- bad input: one clear line naming the file, exit code != 0, nothing written ----

struct Outcome {
  int rc = 0;
  std::string error_line;  ///< the "tvp-replay: error:" line
  int error_lines = 0;
  bool out_exists = false;
};

Outcome replay_bad(const fs::path& rec, const std::string& name, const std::string& extra = "") {
  const fs::path out = kDir / name;
  fs::remove_all(out);
  const fs::path log = kDir / (name + ".log");
  Outcome o;
  o.rc = run(kReplay + " '" + rec.string() + "' --out '" + out.string() + "' " + extra, log);
  std::istringstream lines(slurp(log));
  for (std::string l; std::getline(lines, l);) {
    if (l.find("error") != std::string::npos) {
      ++o.error_lines;
      o.error_line = l;
    }
  }
  o.out_exists = fs::exists(out);
  return o;
}

fs::path copy_recording(const fs::path& src, const std::string& name) {
  const fs::path dst = kDir / name;
  fs::remove_all(dst);
  fs::copy(src, dst, fs::copy_options::recursive);
  return dst;
}


TEST(ReplayE2E, BadInputGivesOneLineErrorsAndWritesNothing) {
  const fs::path good = render("small", "--scenario hover --height-m 20 --width 320 --height 180 --duration-s 1 --seed 18");
  {
    const Outcome o = replay_bad(good, "small.ok.out");
    EXPECT_EQ(o.rc, 0) << o.error_line;
    EXPECT_TRUE(o.out_exists);
  }
  {  // telemetry.csv without its yaw_deg column
    const fs::path rec = copy_recording(good, "bad_columns");
    std::istringstream in(slurp(rec / "telemetry.csv"));
    std::string out, line;
    while (std::getline(in, line)) {
      // Columns t_ns,roll_deg,pitch_deg,yaw_deg,baro_alt_m: drop the fourth cell.
      std::vector<std::string> cells;
      std::stringstream ls(line);
      for (std::string c; std::getline(ls, c, ',');) cells.push_back(c);
      if (line.back() == ',') cells.emplace_back();
      cells.erase(cells.begin() + 3);
      for (std::size_t i = 0; i < cells.size(); ++i) out += (i ? "," : "") + cells[i];
      out += "\n";
    }
    rewrite(rec / "telemetry.csv", out);
    const Outcome o = replay_bad(rec, "bad_columns.out");
    EXPECT_NE(o.rc, 0);
    EXPECT_EQ(o.error_lines, 1) << o.error_line;
    EXPECT_NE(o.error_line.find("telemetry.csv"), std::string::npos) << o.error_line;
    EXPECT_NE(o.error_line.find("yaw_deg"), std::string::npos) << o.error_line;
    EXPECT_FALSE(o.out_exists);
  }
  {  // frames.csv with two timestamps swapped
    const fs::path rec = copy_recording(good, "bad_order");
    std::istringstream in(slurp(rec / "frames.csv"));
    std::vector<std::string> rows;
    for (std::string l; std::getline(in, l);) rows.push_back(l);
    ASSERT_GT(rows.size(), 6u);
    auto t_of = [](const std::string& r) { return r.substr(r.find(',') + 1); };
    const std::string t4 = t_of(rows[4]), t5 = t_of(rows[5]);
    rows[4] = "3," + t5;
    rows[5] = "4," + t4;
    std::string text;
    for (const auto& r : rows) text += r + "\n";
    rewrite(rec / "frames.csv", text);
    const Outcome o = replay_bad(rec, "bad_order.out");
    EXPECT_NE(o.rc, 0);
    EXPECT_EQ(o.error_lines, 1) << o.error_line;
    EXPECT_NE(o.error_line.find("frames.csv"), std::string::npos) << o.error_line;
    EXPECT_FALSE(o.out_exists);
  }
  {  // video cut to half its size
    const fs::path rec = copy_recording(good, "bad_video");
    const fs::path video = rec / "video.mkv";
    if (fs::exists(video)) {
      fs::resize_file(video, fs::file_size(video) / 2);
    } else {  // PNG sequence: drop the last frames
      std::vector<fs::path> pngs;
      for (const auto& e : fs::directory_iterator(rec / "frames")) pngs.push_back(e.path());
      std::sort(pngs.begin(), pngs.end());
      for (std::size_t i = pngs.size() / 2; i < pngs.size(); ++i) fs::remove(pngs[i]);
    }
    const Outcome o = replay_bad(rec, "bad_video.out");
    EXPECT_NE(o.rc, 0);
    EXPECT_EQ(o.error_lines, 1) << o.error_line;
    EXPECT_TRUE(o.error_line.find("video.mkv") != std::string::npos ||
                o.error_line.find("frames") != std::string::npos)
        << o.error_line;
    EXPECT_FALSE(o.out_exists);
  }
  {  // unknown key in config.toml, and in --set
    const fs::path rec = copy_recording(good, "bad_config");
    std::string cfg = slurp(rec / "config.toml");
    cfg += "\n[smoothing]\nstep_hm = 0.3\n";
    rewrite(rec / "config.toml", cfg);
    Outcome o = replay_bad(rec, "bad_config.out");
    EXPECT_NE(o.rc, 0);
    EXPECT_EQ(o.error_lines, 1) << o.error_line;
    EXPECT_NE(o.error_line.find("config.toml:"), std::string::npos) << o.error_line;
    EXPECT_NE(o.error_line.find("[smoothing] step_hm: unknown key"), std::string::npos) << o.error_line;
    EXPECT_FALSE(o.out_exists);

    o = replay_bad(good, "bad_size.out", "--set camera.width_px=640");
    EXPECT_NE(o.rc, 0);
    EXPECT_NE(o.error_line.find("frames are 320x180 but [camera]"), std::string::npos) << o.error_line;
    EXPECT_FALSE(o.out_exists);

    o = replay_bad(good, "bad_set.out", "--set detector.min_scor=0.5");
    EXPECT_NE(o.rc, 0);
    EXPECT_NE(o.error_line.find("--set detector.min_scor=0.5: [detector] min_scor: unknown key"), std::string::npos)
        << o.error_line;
    EXPECT_FALSE(o.out_exists);
  }
}

}  // namespace
