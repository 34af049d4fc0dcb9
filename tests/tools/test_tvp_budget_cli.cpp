// Drives the tvp-budget CLI with the paper's camera (1920×1080, 70° HFOV) and compares
// with the paper's tables 1–5 (§4). Every cell is either reproduced within the paper's
// rounding or listed below with the reason the paper's value cannot be reproduced.
#include <array>
#include <cmath>
#include <cstdio>
#include <memory>
#include <string>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

namespace {

std::string run(const std::string& args, int* status = nullptr) {
  const std::string cmd = std::string(TVP_BUDGET_EXE) + " " + args + " 2>&1";
  std::unique_ptr<FILE, int (*)(FILE*)> pipe(popen(cmd.c_str(), "r"), pclose);
  std::string out;
  std::array<char, 4096> buf{};
  while (std::fgets(buf.data(), buf.size(), pipe.get())) out += buf.data();
  const int rc = pclose(pipe.release());
  if (status) *status = WEXITSTATUS(rc);
  return out;
}

constexpr double kDeg = M_PI / 180.0;
const double kFx = 960.0 / std::tan(35.0 * kDeg);  // 1371.0 px

struct PaperCell {
  const char* key;
  double height_m;
  double paper_m;
  double rounding_m;  // half a unit in the paper's last printed digit
  const char* why_not;  // nullptr when the paper's value must be reproduced
};

// Why the paper's cells differ from the physics for a 1920 px, 70° camera:
// - T1: the paper's 1.22/0.84/0.0038 m are H·0.00381, i.e. tan(0.218°), not tan(0.2°) = 0.00349.
// - T2/T3/T5-algorithm: the paper uses ~0.00060–0.00064 m per pixel per metre of height
//   (fx ≈ 1560–1660 px, a ~60° lens), and not one value across its own tables; 70° gives 1/1371.
// - T5 attitude: the same 0.2° gives 1.22 m in T1 but 1.20 m in T5 at 320 m, 0.84 vs 0.80 m at
//   220 m (its text even says 1.0 m), and 0.01 m at 1 m where T1 gives 0.0038 m.
// - T5 height: ±10 m moves the fix by 10 m·tan(off-nadir angle); the paper's 0.8/0.6 m imply
//   4.6°/3.4°, and 0.02 m for ±0.03 m at 1 m implies 34°: no single geometry. tvp evaluates at 5°.
// - T5 at 1 m: 0.02 m for 5 px needs 0.004 m/px at 1 m, six times the paper's own T2 scale.
const PaperCell kPaper[] = {
    {"mount_m", 320, 1.2200, 5e-5, "paper's 0.2° acts as 0.218°"},
    {"mount_m", 220, 0.8400, 5e-5, "paper's 0.2° acts as 0.218°"},
    {"mount_m", 1, 0.0038, 5e-5, "paper's 0.2° acts as 0.218°"},
    {"optical_centre_m", 320, 0.5800, 5e-5, "paper's pixel scale implies fx ~ 1655 px"},
    {"optical_centre_m", 220, 0.4000, 5e-5, "paper's pixel scale implies fx ~ 1650 px"},
    {"optical_centre_m", 1, 0.0018, 5e-5, "paper's pixel scale implies fx ~ 1667 px"},
    {"distortion_m", 320, 0.1900, 5e-5, "paper's pixel scale implies fx ~ 1684 px"},
    {"distortion_m", 220, 0.1300, 5e-5, "paper's pixel scale implies fx ~ 1692 px"},
    {"distortion_m", 1, 0.0006, 5e-5, "paper's pixel scale implies fx ~ 1667 px"},
    {"attitude_m", 320, 1.20, 5e-3, "T5 and T1 disagree for the same 0.2°"},
    {"attitude_m", 220, 0.80, 5e-3, "T5 and T1 disagree for the same 0.2°"},
    {"attitude_m", 1, 0.01, 4e-3, "T1 gives 0.0038 m at 1 m for the same 0.2°"},
    {"height_term_m", 320, 0.80, 5e-3, "implies a 4.6° line of sight"},
    {"height_term_m", 220, 0.60, 5e-3, "implies a 3.4° line of sight"},
    {"height_term_m", 1, 0.02, 5e-3, "implies a 34° line of sight"},
    {"algorithm_m", 320, 1.00, 5e-3, "paper's pixel scale implies fx ~ 1600 px"},
    {"algorithm_m", 220, 0.70, 5e-3, "paper's pixel scale implies fx ~ 1571 px"},
    {"algorithm_m", 1, 0.02, 5e-3, "needs 0.004 m/px at 1 m"},
};

}  // namespace

TEST(Budget, PhysicsOfEachRow) {
  int rc = -1;
  const auto j = nlohmann::json::parse(run("--json", &rc));
  ASSERT_EQ(rc, 0);
  ASSERT_EQ(j["rows"].size(), 3u);
  for (const auto& r : j["rows"]) {
    const double h = r["height_m"];
    EXPECT_NEAR(r["mount_m"].get<double>(), h * std::tan(0.2 * kDeg), 1e-6 * h);
    EXPECT_NEAR(r["attitude_m"].get<double>(), h * std::tan(0.2 * kDeg), 1e-6 * h);
    EXPECT_NEAR(r["optical_centre_m"].get<double>(), 3.0 * h / kFx, 1e-6 * h);
    EXPECT_NEAR(r["distortion_m"].get<double>(), 1.0 * h / kFx, 1e-6 * h);
    EXPECT_NEAR(r["algorithm_m"].get<double>(), 5.0 * h / kFx, 1e-6 * h);
    // Height error δh seen 5° off nadir (δh·tan 5°), with the baro's 10 m high up and
    // vision height's 3 % below 40 m; the camera's 5° line of sight is below the image centre.
    const double dh = h < 40.0 ? 0.03 * h : 10.0;
    EXPECT_NEAR(r["height_term_m"].get<double>(), dh * std::tan(5.0 * kDeg), 1e-6 * h);
  }
}

TEST(Budget, AgainstThePapersTables) {
  const auto j = nlohmann::json::parse(run("--json"));
  int reproduced = 0, documented = 0;
  for (const PaperCell& c : kPaper) {
    const nlohmann::json* row = nullptr;
    for (const auto& r : j["rows"])
      if (r["height_m"].get<double>() == c.height_m) row = &r;
    ASSERT_NE(row, nullptr);
    const double ours = (*row)[c.key];
    const bool within = std::abs(ours - c.paper_m) <= c.rounding_m;
    if (c.why_not == nullptr) {
      EXPECT_TRUE(within) << c.key << " at " << c.height_m << " m: ours " << ours << ", paper " << c.paper_m;
      ++reproduced;
    } else {
      // A documented discrepancy must really be one; otherwise the note is stale.
      EXPECT_FALSE(within) << c.key << " at " << c.height_m << " m now matches the paper; drop the note";
      std::printf("%-17s %5.0f m  ours %.4f  paper %.4f  (%s)\n", c.key, c.height_m, ours, c.paper_m, c.why_not);
      ++documented;
    }
  }
  EXPECT_EQ(reproduced + documented, 18);
}

TEST(Budget, RejectsBadArguments) {
  int rc = 0;
  const std::string out = run("--heights 320,abc", &rc);
  EXPECT_NE(rc, 0);
  EXPECT_NE(out.find("abc"), std::string::npos) << out;
  run("--calibration /nonexistent.yaml", &rc);
  EXPECT_NE(rc, 0);
}

TEST(Budget, HelpDescribesTheTool) {
  int rc = -1;
  const std::string out = run("--help", &rc);
  EXPECT_EQ(rc, 0);
  EXPECT_NE(out.find("--mount-deg"), std::string::npos);
}
