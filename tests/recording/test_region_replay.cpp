// The search-region mode replays what the detector saw, through the real CLIs: tvp-sim
// renders a flight twice from the same seed — lossless FFV1, and region mode (which runs
// the daemon's pipeline live for the regions and writes the fixes it gave) — and
// tvp-replay's fixes of the region recording must equal, byte for byte, both the live fixes
// and the lossless replay's. One flight stays locked (tracking), one loses the target
// (growing, then full-frame search, where the region is the whole frame).

#include <sys/wait.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include <gtest/gtest.h>

#include "tvp/recording/regions.hpp"

namespace {

namespace fs = std::filesystem;
const std::string kSim = TVP_SIM_EXE;
const std::string kReplay = TVP_REPLAY_EXE;
const fs::path kDir = TVP_REGION_E2E_DIR;

std::string slurp(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::ostringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

int run(const std::string& cmd, const fs::path& log) {
  const int rc = std::system((cmd + " > '" + log.string() + "' 2>&1").c_str());
  return WIFEXITED(rc) ? WEXITSTATUS(rc) : 128;
}

/// Renders a fresh flight (these are small: 640×360, a few seconds).
fs::path render(const std::string& name, const std::string& args) {
  fs::create_directories(kDir);
  const fs::path dir = kDir / name;
  fs::remove_all(dir);
  const fs::path log = kDir / (name + ".sim.log");
  EXPECT_EQ(run(kSim + " --out '" + dir.string() + "' " + args, log), 0) << slurp(log);
  return dir;
}

std::string replay_fixes(const fs::path& rec, const std::string& name) {
  const fs::path out = kDir / (name + ".replay");
  fs::remove_all(out);
  const fs::path log = kDir / (name + ".replay.log");
  EXPECT_EQ(run(kReplay + " '" + rec.string() + "' --quiet --out '" + out.string() + "'", log), 0) << slurp(log);
  return slurp(out / "fixes.csv");
}

/// "" when equal, else the first differing line of each.
std::string first_difference(const std::string& a, const std::string& b) {
  std::istringstream x(a), y(b);
  std::string lx, ly;
  for (int line = 1;; ++line) {
    const bool gx = static_cast<bool>(std::getline(x, lx)), gy = static_cast<bool>(std::getline(y, ly));
    if (!gx && !gy) return "";
    if (!gx || !gy || lx != ly) return "line " + std::to_string(line) + ":\n  " + lx + "\n  " + ly;
  }
}

void check_flight(const std::string& name, const std::string& args, bool expect_full_search) {
  const fs::path lossless = render(name + "-ffv1", args + " --format ffv1");
  const fs::path region = render(name + "-region", args + " --format region");
  const std::string live = slurp(region / "fixes.csv");
  ASSERT_FALSE(live.empty());
  const std::string from_regions = replay_fixes(region, name + "-region");
  const std::string from_lossless = replay_fixes(lossless, name + "-ffv1");
  EXPECT_EQ(first_difference(from_regions, live), "") << name << ": region-mode replay differs from the live fixes";
  EXPECT_EQ(first_difference(from_regions, from_lossless), "")
      << name << ": region-mode replay differs from the lossless replay";
  // The recording really is regions: most records are partial, and full-frame searches
  // (lost target) store the whole frame.
  const auto index = tvp::recording::read_region_index((region / "regions.tvpr").string());
  int partial = 0;
  for (const auto& r : index) partial += r.full ? 0 : 1;
  EXPECT_GT(partial, static_cast<int>(index.size()) / 2) << name;
  // Every flight starts with one full-frame search; a lost target brings more.
  int full_searches = 0;
  for (std::size_t at = live.find(",full,"); at != std::string::npos; at = live.find(",full,", at + 1)) ++full_searches;
  EXPECT_EQ(full_searches > 1, expect_full_search) << name << ": " << full_searches << " full-frame searches";
  EXPECT_LT(fs::file_size(region / "regions.tvpr"), fs::file_size(lossless / "video.mkv")) << name;
}

TEST(RegionReplay, LockedHoverReplaysTheLiveFixesExactly) {
  check_flight("hover", "--scenario hover --height-m 40 --width 640 --height 360 --duration-s 4 --seed 21 "
                        "--noise-model paper --rock-deg 2",
               false);
}

TEST(RegionReplay, LostTargetReplaysTheLiveFixesExactly) {
  check_flight("leave", "--scenario leave --height-m 40 --width 640 --height 360 --duration-s 6 --seed 22 "
                        "--noise-model paper",
               true);
}

}  // namespace
