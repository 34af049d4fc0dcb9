// The tools never destroy or silently truncate a user's data (issue: "tools that never
// destroy or silently truncate a user's data"). Each case is what a new user tried: the run
// must fail with one line naming the problem, leave every input byte-identical, and leave
// no file under a final name and no debris — also when it is interrupted or the disk fills.

#include <algorithm>
#include <chrono>
#include <csignal>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include <fcntl.h>
#include <sys/mount.h>
#include <sys/wait.h>
#include <unistd.h>

#include <gtest/gtest.h>

#if !defined(TVP_SIM_EXE) || !defined(TVP_REPLAY_EXE) || !defined(TVP_TARGET_EXE)
#error "TVP_SIM_EXE, TVP_REPLAY_EXE and TVP_TARGET_EXE must name the tools"
#endif

namespace {

namespace fs = std::filesystem;

std::string slurp(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::ostringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

// Every file under dir (relative path → content), to prove a run left it untouched.
std::vector<std::pair<std::string, std::string>> snapshot(const fs::path& dir) {
  std::vector<std::pair<std::string, std::string>> files;
  for (const auto& e : fs::recursive_directory_iterator(dir))
    if (e.is_regular_file()) files.emplace_back(fs::relative(e.path(), dir).string(), slurp(e.path()));
  std::sort(files.begin(), files.end());
  return files;
}

std::vector<std::string> names(const fs::path& dir) {
  std::vector<std::string> out;
  for (const auto& e : fs::directory_iterator(dir)) out.push_back(e.path().filename().string());
  std::sort(out.begin(), out.end());
  return out;
}

struct Result {
  int code = -1;
  std::string output;
};

class DataSafety : public ::testing::Test {
 protected:
  // One small recording shared by every test (rendered once per test binary).
  static void SetUpTestSuite() {
    shared_ = fs::temp_directory_path() / ("tvp-data-safety-" + std::to_string(::getpid()));
    fs::remove_all(shared_);
    fs::create_directories(shared_);
    const std::string cmd = std::string(TVP_SIM_EXE) +
                            " --scenario hover --height-m 30 --width 320 --height 180 --duration-s 0.5 --seed 7 --out " +
                            (shared_ / "rec").string() + " > " + (shared_ / "sim.log").string() + " 2>&1";
    ASSERT_EQ(std::system(cmd.c_str()), 0) << slurp(shared_ / "sim.log");
  }
  static void TearDownTestSuite() { fs::remove_all(shared_); }

  void SetUp() override {
    root_ = shared_ / ::testing::UnitTest::GetInstance()->current_test_info()->name();
    fs::create_directories(root_);
    fs::copy(shared_ / "rec", root_ / "rec", fs::copy_options::recursive);
    rec_ = root_ / "rec";
  }
  void TearDown() override {
    if (mounted_) ::umount2(small_.c_str(), MNT_DETACH);
    fs::remove_all(root_);
  }

  Result run(const std::string& exe, const std::string& args) {
    const fs::path log = root_ / "log.txt";
    const std::string cmd = "cd " + root_.string() + " && " + exe + " " + args + " > " + log.string() + " 2>&1";
    const int status = std::system(cmd.c_str());
    Result r;
    r.code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
    r.output = slurp(log);
    fs::remove(log);
    return r;
  }
  Result replay(const std::string& args) { return run(TVP_REPLAY_EXE, args); }
  Result sim(const std::string& args) { return run(TVP_SIM_EXE, args); }
  Result target(const std::string& args) { return run(TVP_TARGET_EXE, args); }

  // Starts a tool in the background (for signals); argv[0] is the executable.
  pid_t spawn(const std::vector<std::string>& argv) {
    const pid_t pid = ::fork();
    if (pid == 0) {
      if (::chdir(root_.c_str()) != 0) ::_exit(127);
      const int devnull = ::open("/dev/null", O_WRONLY);
      ::dup2(devnull, STDOUT_FILENO);
      ::dup2(devnull, STDERR_FILENO);
      std::vector<char*> args;
      for (const auto& a : argv) args.push_back(const_cast<char*>(a.c_str()));
      args.push_back(nullptr);
      ::execv(args[0], args.data());
      ::_exit(127);
    }
    return pid;
  }
  // Waits (bounded) until a hidden staging entry of the process appears in dir.
  static bool wait_for_staging(const fs::path& dir, pid_t pid) {
    const std::string tag = "-" + std::to_string(pid);
    for (int i = 0; i < 600; ++i) {
      for (const auto& n : names(dir))
        if (n.front() == '.' && n.find(tag) != std::string::npos) return true;
      std::this_thread::sleep_for(std::chrono::milliseconds(50));
    }
    return false;
  }
  static int wait_exit(pid_t pid) {
    int status = 0;
    ::waitpid(pid, &status, 0);
    return WIFEXITED(status) ? WEXITSTATUS(status) : 128 + (WIFSIGNALED(status) ? WTERMSIG(status) : 0);
  }
  bool mount_small_disk(const char* size) {
    small_ = root_ / "small";
    fs::create_directories(small_);
    mounted_ = ::mount("tmpfs", small_.c_str(), "tmpfs", 0, (std::string("size=") + size).c_str()) == 0;
    return mounted_;
  }

  static inline fs::path shared_;
  fs::path root_, rec_, small_;
  bool mounted_ = false;
};

void expect_one_line_naming(const Result& r, std::initializer_list<std::string> parts) {
  EXPECT_EQ(r.code, 1) << r.output;
  EXPECT_EQ(std::count(r.output.begin(), r.output.end(), '\n'), 1) << r.output;
  for (const auto& p : parts) EXPECT_NE(r.output.find(p), std::string::npos) << "'" << p << "' not in: " << r.output;
}

// 1. --out naming another recording: its live fixes.csv (what the daemon sent) survives.
TEST_F(DataSafety, ReplayRefusesToWriteIntoAnotherRecording) {
  fs::copy(rec_, root_ / "other", fs::copy_options::recursive);
  std::ofstream(root_ / "other" / "fixes.csv") << "t_ns,valid\n1,1\n";
  const auto before = snapshot(root_ / "other");
  expect_one_line_naming(replay("rec --out other --quiet"), {"other", "holds a recording"});
  EXPECT_EQ(snapshot(root_ / "other"), before);
}

// 2. --video-out naming the input video (or adding a video.* to the recording).
TEST_F(DataSafety, ReplayNeverWritesTheAnnotatedVideoOverAnInput) {
  const auto before = snapshot(rec_);
  expect_one_line_naming(replay("rec --out out --quiet --video-out rec/video.mkv"), {"rec/video.mkv", "input"});
  expect_one_line_naming(replay("rec --out out --quiet --video-out rec/video.avi"), {"rec/video.avi", "video.*"});
  expect_one_line_naming(replay("rec --out out --quiet --video-out rec/frames.csv"), {"rec/frames.csv"});
  EXPECT_EQ(snapshot(rec_), before);
  EXPECT_FALSE(fs::exists(root_ / "out"));
}

// 3. A full disk: no output is cut short under its final name, the run fails.
TEST_F(DataSafety, ReplayOnAFullDiskFailsAndLeavesNothing) {
  if (!mount_small_disk("16k")) GTEST_SKIP() << "cannot mount a tmpfs here (needs root): full-disk case not exercised";
  const Result r = replay("rec --out small/out --quiet --reference rec/truth.csv");
  EXPECT_EQ(r.code, 1) << r.output;
  EXPECT_NE(r.output.find("No space"), std::string::npos) << r.output;
  EXPECT_EQ(r.output.find(".partial"), std::string::npos) << "names a temporary: " << r.output;
  EXPECT_TRUE(names(small_).empty()) << "debris left on the full disk";
}

TEST_F(DataSafety, AnnotatedVideoCutShortByAFullDiskIsAnError) {
  if (!mount_small_disk("64k")) GTEST_SKIP() << "cannot mount a tmpfs here (needs root): full-disk case not exercised";
  // 15 lossless 320×180 colour frames need far more than 64 KiB.
  const Result r = replay("rec --out out --quiet --video-out small/annotated.mkv");
  EXPECT_EQ(r.code, 1) << r.output;
  EXPECT_NE(r.output.find("small/annotated.mkv"), std::string::npos) << r.output;
  EXPECT_EQ(r.output.find(".partial"), std::string::npos) << "names a temporary: " << r.output;
  EXPECT_TRUE(names(small_).empty()) << "a partial video was left behind";
  EXPECT_FALSE(fs::exists(root_ / "out")) << "a failed run committed its other outputs";
}

TEST_F(DataSafety, TargetFilesOnAFullDiskFailAndLeaveNothing) {
  if (!mount_small_disk("64k")) GTEST_SKIP() << "cannot mount a tmpfs here (needs root): full-disk case not exercised";
  const Result r = target("--out small/target --png-px 4096");
  EXPECT_EQ(r.code, 1) << r.output;
  EXPECT_NE(r.output.find("No space"), std::string::npos) << r.output;
  EXPECT_TRUE(names(small_).empty()) << "partial target files were left behind";
}

// 4. A reference of another flight (no time in common) is an error, not 0.000 m statistics.
TEST_F(DataSafety, ReferenceThatDoesNotOverlapTheFlightIsAnError) {
  std::ifstream in(rec_ / "truth.csv");
  std::ofstream out(root_ / "other_truth.csv");
  std::string line;
  std::getline(in, line);
  out << line << "\n";
  while (std::getline(in, line)) {
    const auto comma = line.find(',');
    out << std::stoll(line.substr(0, comma)) + 3'600'000'000'000LL << line.substr(comma) << "\n";
  }
  out.close();
  expect_one_line_naming(replay("rec --out out --quiet --reference other_truth.csv"), {"other_truth.csv", "no overlap"});
  EXPECT_FALSE(fs::exists(root_ / "out"));
}

// 5. Options that would be silently ignored.
TEST_F(DataSafety, ConfigDirectoryAndFramesWithARecordingAreErrors) {
  expect_one_line_naming(replay("rec --out out --quiet --config rec"), {"--config rec", "is a directory"});
  expect_one_line_naming(replay("rec --out out --quiet --frames missing.csv"), {"--frames missing.csv", "only for a plain video"});
  EXPECT_FALSE(fs::exists(root_ / "out"));
}

// 6. Telemetry outside its physical range names the row, not a symptom many frames later.
TEST_F(DataSafety, ImplausibleTelemetryIsAnErrorNamingFileLineAndColumn) {
  std::ifstream in(rec_ / "telemetry.csv");
  std::vector<std::string> lines;
  for (std::string l; std::getline(in, l);) lines.push_back(l);
  in.close();
  auto write_with = [&](std::size_t row, const std::string& roll, const std::string& baro) {
    std::ofstream out(rec_ / "telemetry.csv");
    for (std::size_t i = 0; i < lines.size(); ++i) {
      if (i != row) {
        out << lines[i] << "\n";
        continue;
      }
      std::stringstream ss(lines[i]);
      std::vector<std::string> cells;
      for (std::string c; std::getline(ss, c, ',');) cells.push_back(c);
      cells.resize(5);
      if (!roll.empty()) cells[1] = roll, cells[2] = "0", cells[3] = "0";
      if (!baro.empty()) cells[4] = baro;
      out << cells[0] << "," << cells[1] << "," << cells[2] << "," << cells[3] << "," << cells[4] << "\n";
    }
  };
  write_with(4, "720", "");
  expect_one_line_naming(replay("rec --out out --quiet"), {"telemetry.csv:5", "roll_deg", "720"});
  write_with(4, "", "1e308");
  expect_one_line_naming(replay("rec --out out --quiet"), {"telemetry.csv:5", "baro_alt_m"});
}

// 7. Interrupted runs leave no debris, and a killed one does not block a rerun.
TEST_F(DataSafety, InterruptedRenderLeavesNothingAndARerunWorks) {
  const pid_t pid = spawn({TVP_SIM_EXE, "--scenario", "hover", "--width", "320", "--height", "180", "--duration-s",
                           "100", "--out", "flight"});
  ASSERT_TRUE(wait_for_staging(root_, pid));
  ::kill(pid, SIGINT);
  EXPECT_EQ(wait_exit(pid), 128 + SIGINT);
  EXPECT_EQ(names(root_), std::vector<std::string>{"rec"});

  const pid_t killed = spawn({TVP_SIM_EXE, "--scenario", "hover", "--width", "320", "--height", "180", "--duration-s",
                              "100", "--out", "flight"});
  ASSERT_TRUE(wait_for_staging(root_, killed));
  ::kill(killed, SIGKILL);
  wait_exit(killed);
  EXPECT_FALSE(fs::exists(root_ / "flight")) << "a half-written recording under the final name";
  const Result r = sim("--scenario hover --width 160 --height 90 --duration-s 0.1 --out flight");
  EXPECT_EQ(r.code, 0) << r.output;
  EXPECT_EQ(names(root_), (std::vector<std::string>{"flight", "rec"})) << "the killed run's temporary survived";
}

TEST_F(DataSafety, InterruptedReplayLeavesNoStagingOrPartialVideo) {
  const auto before = snapshot(rec_);
  const pid_t pid = spawn({TVP_REPLAY_EXE, "rec", "--out", "out", "--realtime", "--quiet", "--video-out", "v.mkv"});
  ASSERT_TRUE(wait_for_staging(root_, pid));
  ::kill(pid, SIGTERM);
  EXPECT_EQ(wait_exit(pid), 128 + SIGTERM);
  EXPECT_EQ(names(root_), std::vector<std::string>{"rec"});
  EXPECT_EQ(snapshot(rec_), before);
}

// 8. Numbers that used to be replaced silently by defaults, or printed as nonsense.
TEST_F(DataSafety, BadNumbersAreRefusedBeforeAnythingIsWritten) {
  for (const char* d : {"-1", "0", "nan"}) {
    expect_one_line_naming(sim(std::string("--scenario hover --duration-s ") + d + " --out flight"), {"--duration-s"});
  }
  expect_one_line_naming(sim("--scenario hover --fps 0 --out flight"), {"--fps"});
  expect_one_line_naming(target("--out t1 --fov-x-deg 200"), {"--fov-x-deg"});
  expect_one_line_naming(target("--out t2 --print-dpi 1200"), {"--print-dpi", "limit"});
  EXPECT_EQ(names(root_), std::vector<std::string>{"rec"});
}

// 9. An unusable --out is reported before the replay, not after it: with a video that
// cannot be decoded as well, the --out error is the one reported.
TEST_F(DataSafety, OutThatIsAFileFailsBeforeTheReplay) {
  std::ofstream(root_ / "afile") << "keep me";
  std::ofstream(rec_ / "video.mkv", std::ios::trunc) << "not a video";
  expect_one_line_naming(replay("rec --out afile --quiet"), {"--out afile", "not a directory"});
  EXPECT_EQ(slurp(root_ / "afile"), "keep me");
}

// 10. Messages that named the wrong thing.
TEST_F(DataSafety, MessagesNameTheRealProblem) {
  // A byte-order mark before the header is accepted.
  const std::string frames = slurp(rec_ / "frames.csv");
  std::ofstream(rec_ / "frames.csv", std::ios::trunc) << "\xEF\xBB\xBF" << frames;
  const Result ok = replay("rec --out out --quiet");
  EXPECT_EQ(ok.code, 0) << ok.output;
  // A header-only frames.csv names frames.csv, not the video.
  std::ofstream(rec_ / "frames.csv", std::ios::trunc) << "index,t_ns\n";
  expect_one_line_naming(replay("rec --out out2 --quiet"), {"frames.csv", "no frame rows"});
  // A CSV that is a directory.
  fs::remove(rec_ / "frames.csv");
  fs::create_directories(rec_ / "frames.csv");
  expect_one_line_naming(replay("rec --out out2 --quiet"), {"frames.csv", "is a directory"});
  fs::remove(rec_ / "frames.csv");
  std::ofstream(rec_ / "frames.csv") << frames;
  // --video-out problems name the file the user gave, never the temporary.
  const Result v = replay("rec --out out2 --quiet --video-out annotated.txt");
  expect_one_line_naming(v, {"annotated.txt"});
  EXPECT_EQ(v.output.find(".partial"), std::string::npos) << v.output;
  // A calibration of another size names the calibration, not config.toml.
  {
    std::ofstream cal(rec_ / "camera.yml");
    cal << "%YAML:1.0\n---\nimage_width: 640\nimage_height: 360\ncamera_matrix: !!opencv-matrix\n   rows: 3\n"
           "   cols: 3\n   dt: d\n   data: [ 300., 0., 319.5, 0., 300., 179.5, 0., 0., 1. ]\n"
           "distortion_coefficients: !!opencv-matrix\n   rows: 1\n   cols: 5\n   dt: d\n   data: [ 0., 0., 0., 0., 0. ]\n";
  }
  std::ofstream(root_ / "cal.toml") << "[camera]\ncalibration_file = \"rec/camera.yml\"\n";
  const Result c = replay("rec --out out2 --quiet --config cal.toml");
  expect_one_line_naming(c, {"camera.yml", "640x360", "320x180"});
}

}  // namespace
