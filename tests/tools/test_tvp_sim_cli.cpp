// tvp-sim end to end: the recording it writes is valid for the reader, its truth is
// consistent with its frames, and the same seed gives byte-identical output.

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include <unistd.h>

#include <gtest/gtest.h>
#include <opencv2/core.hpp>

#include "tvp/config/config.hpp"
#include "tvp/recording/recording.hpp"

#ifndef TVP_SIM_EXE
#error "TVP_SIM_EXE must name the tvp-sim executable"
#endif

namespace tvp::recording {
namespace {

namespace fs = std::filesystem;

std::string slurp(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::ostringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

class SimCli : public ::testing::Test {
 protected:
  void SetUp() override {
    // Unique per test and process: CTest runs tests in parallel, maybe from several builds.
    root_ = fs::temp_directory_path() /
            ("tvp-sim-cli-" + std::string(::testing::UnitTest::GetInstance()->current_test_info()->name()) + "-" +
             std::to_string(::getpid()));
    fs::remove_all(root_);
    fs::create_directories(root_);
  }
  void TearDown() override { fs::remove_all(root_); }
  int run(const std::string& args) {
    const std::string cmd = std::string(TVP_SIM_EXE) + " " + args + " > " + (root_ / "log.txt").string() + " 2>&1";
    return std::system(cmd.c_str());
  }
  fs::path root_;
};

TEST_F(SimCli, LandingRecordingIsValidConsistentAndDeterministic) {
  const std::string common = "--scenario landing --start-height-m 20 --end-height-m 2 --width 320 --height 180 "
                             "--duration-s 0.5 --seed 11 --threads 2";
  ASSERT_EQ(run(common + " --out " + (root_ / "a").string()), 0) << slurp(root_ / "log.txt");
  ASSERT_EQ(run(common + " --out " + (root_ / "b").string()), 0) << slurp(root_ / "log.txt");
  for (const char* f : {"frames.csv", "telemetry.csv", "truth.csv", "config.toml"})
    EXPECT_EQ(slurp(root_ / "a" / f), slurp(root_ / "b" / f)) << f << " differs between identical runs";

  RecordingReader ra((root_ / "a").string()), rb((root_ / "b").string());
  ASSERT_EQ(ra.frames().size(), 15u);
  const auto truth = ra.read_truth();
  ASSERT_TRUE(truth.has_value());
  ASSERT_EQ(truth->size(), ra.frames().size());
  for (std::size_t i = 0; i < truth->size(); ++i) {
    EXPECT_EQ((*truth)[i].t_ns, ra.frames()[i].t_ns);
    EXPECT_TRUE((*truth)[i].target_visible.value());
  }
  // 20 m → 2 m in 0.5 s: the first frame is 17 ms into a fast descent, the last near 2 m.
  EXPECT_GT(-truth->front().uav_ned_m->z(), 15.0);
  EXPECT_LT(-truth->front().uav_ned_m->z(), 20.1);
  EXPECT_NEAR(-truth->back().uav_ned_m->z(), 2.0, 0.3);
  // Telemetry covers every frame; baro is the height above the platform plus its error.
  EXPECT_LT(ra.telemetry().attitude.front().t_ns, ra.frames().front().t_ns);
  EXPECT_GT(ra.telemetry().attitude.back().t_ns, ra.frames().back().t_ns);
  EXPECT_NEAR(ra.telemetry().height.front().height_m, 20.0, 2.0);
  cv::Mat ga, gb;
  FrameRow row;
  int n = 0;
  while (ra.next(ga, row)) {
    ASSERT_TRUE(rb.next(gb, row));
    EXPECT_EQ(cv::norm(ga, gb, cv::NORM_INF), 0.0) << "frame " << n;
    ASSERT_EQ(ga.cols, 320);
    // The target's centre (the arrow's dark body) is dark in the image.
    const auto& px = *(*truth)[n].target_px;
    EXPECT_LT(ga.at<std::uint8_t>(static_cast<int>(std::lround(px.y())), static_cast<int>(std::lround(px.x()))), 90)
        << "frame " << n;
    ++n;
  }
  EXPECT_EQ(n, 15);
  // The recording's config.toml is in the daemon's schema.
  const std::string cfg = slurp(root_ / "a" / "config.toml");
  for (const char* key : {"[camera]", "width_px = 320", "[mount]", "[target]", "big_size_m", "[survey]", "heading_deg"})
    EXPECT_NE(cfg.find(key), std::string::npos) << key;
}

TEST_F(SimCli, RecordingConfigLoadsAndKeepsTheInputsOtherSections) {
  const fs::path in = root_ / "in.toml";
  std::ofstream(in) << "[camera]\nwidth_px = 200\nheight_px = 100\nfov_x_deg = 60.0\nk1 = -0.1\n"
                       "[mount]\nlever_arm_z_m = 0.1\n[survey]\nlat_deg = 47.5\nlon_deg = 8.25\nalt_m = 400.0\n"
                       "heading_deg = 33.0\n[smoothing]\nstep_h_m = 0.25\n";
  ASSERT_EQ(run("--config " + in.string() + " --duration-s 0.1 --height-m 20 --out " + (root_ / "r").string()), 0)
      << slurp(root_ / "log.txt");
  const config::Config cfg = config::load_file((root_ / "r" / "config.toml").string());
  EXPECT_EQ(cfg.camera.intrinsics.width_px, 200);
  EXPECT_DOUBLE_EQ(cfg.camera.distortion.k1, -0.1);
  EXPECT_DOUBLE_EQ(cfg.camera.fov_x_deg, 60.0);
  EXPECT_DOUBLE_EQ(cfg.mount.lever_arm_z_m, 0.1);
  EXPECT_DOUBLE_EQ(cfg.survey.heading_deg, 33.0);
  EXPECT_DOUBLE_EQ(cfg.survey.lat_deg, 47.5);
  EXPECT_DOUBLE_EQ(cfg.smoothing.step_h_m, 0.25);
  // The truth's geodetic positions are relative to the surveyed point.
  RecordingReader r((root_ / "r").string());
  const auto truth = r.read_truth();
  ASSERT_TRUE(truth && !truth->empty());
  EXPECT_NEAR(truth->front().geodetic->lat_deg, 47.5, 1e-4);
  EXPECT_NEAR(truth->front().geodetic->alt_m, 420.0, 1.0);
}

TEST_F(SimCli, NoTargetScenarioAndErrors) {
  ASSERT_EQ(run("--scenario no-target --height-m 30 --width 160 --height 120 --duration-s 0.2 --noise-model none "
                "--format png --out " +
                (root_ / "n").string()),
            0)
      << slurp(root_ / "log.txt");
  RecordingReader r((root_ / "n").string());
  const auto truth = r.read_truth();
  ASSERT_TRUE(truth.has_value());
  for (const auto& t : *truth) EXPECT_FALSE(t.target_visible.value());
  EXPECT_TRUE(fs::is_directory(root_ / "n" / "frames"));
  // Refuses to overwrite a recording; rejects unknown scenarios with a message.
  EXPECT_NE(run("--scenario hover --width 160 --height 120 --duration-s 0.1 --out " + (root_ / "n").string()), 0);
  EXPECT_NE(slurp(root_ / "log.txt").find("already holds a recording"), std::string::npos) << slurp(root_ / "log.txt");
  EXPECT_NE(run("--scenario crash --out " + (root_ / "c").string()), 0);
  EXPECT_NE(slurp(root_ / "log.txt").find("--scenario crash"), std::string::npos);
}

}  // namespace
}  // namespace tvp::recording
