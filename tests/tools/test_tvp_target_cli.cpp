// Drives the tvp-target CLI and checks what it writes.
#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include <opencv2/imgcodecs.hpp>

#include "tvp/target/target.hpp"

namespace {
namespace fs = std::filesystem;

std::string slurp(const fs::path& p) {
  std::ifstream f(p);
  std::stringstream ss;
  ss << f.rdbuf();
  return ss.str();
}

TEST(TvpTargetCli, WritesRastersPrintFilesAndDefinition) {
  const fs::path out = fs::temp_directory_path() / "tvp_target_cli_test";
  fs::remove_all(out);
  const std::string cmd = std::string(TVP_TARGET_CLI) + " --out " + out.string() +
                          " --big-size-m 2.5 --small-size-m 0.2 --png-px 300 --small-png-px 120 > /dev/null";
  ASSERT_EQ(std::system(cmd.c_str()), 0);
  const cv::Mat big = cv::imread((out / "big.png").string(), cv::IMREAD_UNCHANGED);
  const cv::Mat small = cv::imread((out / "small.png").string(), cv::IMREAD_UNCHANGED);
  ASSERT_EQ(big.rows, 300);
  ASSERT_EQ(big.cols, 300);
  ASSERT_EQ(small.rows, 120);
  EXPECT_EQ(big.type(), CV_8UC1);
  EXPECT_EQ(big.at<std::uint8_t>(0, 0), 255);
  EXPECT_EQ(big.at<std::uint8_t>(75, 150), 0);  // arrow head above the centre
  // Same raster as the library renders from the same definition.
  const cv::Mat ref = tvp::target::render_pattern({2.5, 0.2}, tvp::TargetKind::big, 300, 4);
  EXPECT_EQ(cv::norm(big, ref, cv::NORM_INF), 0.0);
  const std::string svg = slurp(out / "target_big.svg");
  EXPECT_NE(svg.find("width=\"2500mm\""), std::string::npos);
  EXPECT_NE(svg.find("height=\"2500mm\""), std::string::npos);
  EXPECT_NE(slurp(out / "target_small.svg").find("width=\"200mm\""), std::string::npos);
  const std::string toml = slurp(out / "target.toml");
  EXPECT_NE(toml.find("[target]"), std::string::npos);
  EXPECT_NE(toml.find("big_size_m = 2.5\n"), std::string::npos);
  EXPECT_NE(toml.find("small_size_m = 0.2\n"), std::string::npos);
  EXPECT_TRUE(fs::exists(out / "templates.png"));
  fs::remove_all(out);
}

TEST(TvpTargetCli, RejectsASmallTargetThatDoesNotNest) {
  const fs::path out = fs::temp_directory_path() / "tvp_target_cli_bad";
  const std::string cmd = std::string(TVP_TARGET_CLI) + " --out " + out.string() +
                          " --big-size-m 1.0 --small-size-m 0.5 > /dev/null 2>&1";
  EXPECT_NE(std::system(cmd.c_str()), 0);
  fs::remove_all(out);
}
}  // namespace
