// Golden byte streams: the committed recordings under tests/golden/<name>/ replayed by the
// real tvp-replay must give exactly the committed expected/fixes.csv, nmea.txt and
// mavlink.bin. A difference fails with a summary (which lines, which MAVLink frames) and the
// command that re-blesses them after an intended change (tools/bless-golden.sh). The
// expected streams themselves must pass the flight-controller oracles.
#include <sys/wait.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "fc_stream_checks.hpp"
#include "tvp/config/config.hpp"
#include "tvp/recording/files.hpp"

namespace fs = std::filesystem;

namespace {

const std::string kReplay = TVP_REPLAY_EXE;
const fs::path kGolden = TVP_GOLDEN_DIR;
const fs::path kOut = TVP_GOLDEN_OUT;
constexpr const char* kStreams[] = {"fixes.csv", "nmea.txt", "mavlink.bin"};
constexpr std::size_t kShownDifferences = 5;

std::string slurp(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::ostringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

std::vector<std::string> lines_of(const std::string& text) {
  std::vector<std::string> out;
  std::istringstream in(text);
  for (std::string l; std::getline(in, l);) {
    if (!l.empty() && l.back() == '\r') l.pop_back();
    out.push_back(l);
  }
  return out;
}

/// Text streams: how many lines differ, and the first few side by side.
std::string text_diff(const std::string& expected, const std::string& actual) {
  const auto e = lines_of(expected), a = lines_of(actual);
  std::ostringstream os;
  std::size_t differing = 0;
  for (std::size_t i = 0; i < std::max(e.size(), a.size()); ++i) {
    const std::string* le = i < e.size() ? &e[i] : nullptr;
    const std::string* la = i < a.size() ? &a[i] : nullptr;
    if (le && la && *le == *la) continue;
    if (++differing <= kShownDifferences)
      os << "    line " << i + 1 << "\n      expected: " << (le ? *le : "(none)") << "\n      actual:   " << (la ? *la : "(none)")
         << "\n";
  }
  return "  " + std::to_string(differing) + " of " + std::to_string(e.size()) + " expected lines differ (" +
         std::to_string(a.size()) + " now)\n" + os.str();
}

/// MAVLink 2 frames of a stream: [offset, length, msgid] (0xFD, payload length, 10 header
/// bytes + 2 CRC, + 13 when signed).
struct Frame {
  std::size_t offset, length;
  std::uint32_t msgid;
};
std::vector<Frame> frames_of(const std::string& b) {
  std::vector<Frame> out;
  for (std::size_t i = 0; i + 12 <= b.size();) {
    if (static_cast<unsigned char>(b[i]) != 0xFD) {
      out.push_back({i, 1, 0xFFFFFFFF});  // not a frame start: report the byte
      ++i;
      continue;
    }
    const std::size_t len = 12 + static_cast<unsigned char>(b[i + 1]) + ((static_cast<unsigned char>(b[i + 2]) & 1) ? 13 : 0);
    const std::uint32_t id = static_cast<unsigned char>(b[i + 7]) | (static_cast<unsigned char>(b[i + 8]) << 8) |
                             (static_cast<unsigned char>(b[i + 9]) << 16);
    out.push_back({i, std::min(len, b.size() - i), id});
    i += len;
  }
  return out;
}

std::string mavlink_diff(const std::string& expected, const std::string& actual) {
  const auto e = frames_of(expected), a = frames_of(actual);
  std::ostringstream os;
  std::size_t differing = 0;
  for (std::size_t i = 0; i < std::max(e.size(), a.size()); ++i) {
    const bool same = i < e.size() && i < a.size() &&
                      expected.compare(e[i].offset, e[i].length, actual, a[i].offset, a[i].length) == 0;
    if (same) continue;
    if (++differing <= kShownDifferences) {
      os << "    frame " << i << ": expected ";
      if (i < e.size()) {
        os << "msgid " << e[i].msgid << " (" << e[i].length << " bytes at " << e[i].offset << ")";
      } else {
        os << "(none)";
      }
      os << ", actual ";
      if (i < a.size()) {
        os << "msgid " << a[i].msgid << " (" << a[i].length << " bytes at " << a[i].offset << ")";
      } else {
        os << "(none)";
      }
      if (i < e.size() && i < a.size()) {
        std::size_t j = 0;
        while (j < std::min(e[i].length, a[i].length) && expected[e[i].offset + j] == actual[a[i].offset + j]) ++j;
        os << ", first difference at frame byte " << j << (j < 10 ? " (header)" : " (payload or CRC)");
      }
      os << "\n";
    }
  }
  return "  " + std::to_string(differing) + " of " + std::to_string(e.size()) + " expected frames differ (" +
         std::to_string(a.size()) + " now; msgid 0 HEARTBEAT, 48 SET_GPS_GLOBAL_ORIGIN, 102 VISION_POSITION_ESTIMATE, "
         "149 LANDING_TARGET, 232 GPS_INPUT)\n" +
         os.str();
}

#ifdef TVP_GOLDEN_FIXES_TOLERANT
// fixes.csv of another architecture: the same rows and decisions, numbers within the
// cross-replay tolerances (tools/compare-replays.py: 1e-4 m, 1e-9° lat/lon, 1e-4° yaw).
std::string fixes_within_tolerance(const fs::path& expected, const fs::path& actual) {
  const auto e = tvp::recording::read_fixes_csv(expected.string());
  const auto a = tvp::recording::read_fixes_csv(actual.string());
  if (e.size() != a.size()) return "  " + std::to_string(a.size()) + " fixes, blessed " + std::to_string(e.size()) + "\n";
  std::ostringstream os;
  for (std::size_t i = 0; i < e.size(); ++i) {
    const tvp::Fix& x = e[i];
    const tvp::Fix& y = a[i];
    const bool same_decisions = x.t_ns == y.t_ns && x.valid == y.valid && x.status == y.status &&
                                x.target == y.target && x.mode == y.mode && x.yaw_valid == y.yaw_valid &&
                                x.height_source == y.height_source;
    const bool close = (x.uav_ned_m - y.uav_ned_m).cwiseAbs().maxCoeff() <= 1e-4 &&
                       std::abs(x.lat_deg - y.lat_deg) <= 1e-9 && std::abs(x.lon_deg - y.lon_deg) <= 1e-9 &&
                       std::abs(x.alt_m - y.alt_m) <= 1e-4 && std::abs(x.yaw_rad - y.yaw_rad) * 180.0 / M_PI <= 1e-4 &&
                       std::abs(x.sigma_h_m - y.sigma_h_m) <= 1e-4 && std::abs(x.sigma_v_m - y.sigma_v_m) <= 1e-4;
    if (!same_decisions || !close) os << "  fix " << i << " (t_ns " << x.t_ns << ") differs beyond the tolerances\n";
  }
  return os.str();
}
#endif

class Golden : public testing::TestWithParam<std::string> {};

TEST_P(Golden, ReplayGivesTheBlessedStreamsByteForByte) {
  const fs::path rec = kGolden / GetParam();
  const fs::path out = kOut / GetParam();
  fs::remove_all(out);
  fs::create_directories(kOut);
  const fs::path log = kOut / (GetParam() + ".log");
  const std::string cmd = kReplay + " '" + rec.string() + "' --quiet --out '" + out.string() + "' > '" + log.string() + "' 2>&1";
  const int rc = std::system(cmd.c_str());
  ASSERT_TRUE(WIFEXITED(rc) && WEXITSTATUS(rc) == 0) << cmd << "\n" << slurp(log);
  std::string report;
  for (const char* name : kStreams) {
    const fs::path expected = rec / "expected" / name;
    ASSERT_TRUE(fs::exists(expected)) << expected << " missing: run tools/bless-golden.sh";
    const std::string e = slurp(expected), a = slurp(out / name);
    if (e == a) continue;
#ifdef TVP_GOLDEN_FIXES_TOLERANT
    if (std::string(name) == "fixes.csv") {
      const std::string why = fixes_within_tolerance(expected, out / name);
      if (why.empty()) {
        std::printf("%s: fixes.csv within the cross-architecture tolerances (not byte-identical)\n", GetParam().c_str());
        continue;
      }
      report += "fixes.csv beyond the cross-architecture tolerances:\n" + why;
      continue;
    }
#endif
    report += std::string(name) + " (" + std::to_string(e.size()) + " bytes blessed, " + std::to_string(a.size()) +
              " now):\n" + (std::string(name) == "mavlink.bin" ? mavlink_diff(e, a) : text_diff(e, a));
  }
  EXPECT_TRUE(report.empty()) << "tvp-replay " << rec.string() << " no longer gives the blessed streams:\n"
                              << report << "If the change is intended: tools/bless-golden.sh, then commit the diff of "
                              << (rec / "expected").string() << " with it.";
}

TEST_P(Golden, BlessedStreamsAreAcceptedByTheFlightControllers) {
  const fs::path rec = kGolden / GetParam();
  const auto fixes = tvp::recording::read_fixes_csv((rec / "expected" / "fixes.csv").string());
  const auto frames = tvp::recording::read_frames_csv((rec / "frames.csv").string());
  std::vector<std::int64_t> utc;
  for (const auto& f : frames) utc.push_back(f.utc_ns.value_or(0));
  const auto cfg = tvp::config::load_file((rec / "config.toml").string());
  const std::string mav = slurp(rec / "expected" / "mavlink.bin");
  const auto sum = tvp::test::check_fc_streams(slurp(rec / "expected" / "nmea.txt"),
                                               std::vector<std::uint8_t>(mav.begin(), mav.end()), fixes, utc, cfg.outputs);
  std::printf("%s: %zu epochs; PX4 %zu reports (%zu fix_type 3, %zu fix_type 0); ArduPilot %zu fixes (%zu 3D, %zu "
              "NO_FIX); GPS_INPUT %zu (%zu time-aligned)\n",
              GetParam().c_str(), sum.epochs, sum.px4_reports, sum.px4_valid, sum.px4_invalid, sum.ap_fixes,
              sum.ap_valid, sum.ap_invalid, sum.gps_inputs, sum.gps_inputs_aligned);
  EXPECT_GT(sum.px4_valid, 0u);
  if (GetParam() == "leave") {
    EXPECT_GT(sum.px4_invalid, 0u) << "the target leaves the view: invalid epochs";
  }
}

INSTANTIATE_TEST_SUITE_P(Recordings, Golden, testing::Values("landing", "leave"),
                         [](const testing::TestParamInfo<std::string>& i) { return i.param; });

}  // namespace
