// Outputs that never destroy or truncate a user's data: temporaries beside the final name,
// renamed only when complete; failures (a full disk) and abandoned runs leave nothing under
// a final name, and the temporaries of dead processes are swept.

#include "tvp/recording/output_files.hpp"

#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include <sys/mount.h>
#include <sys/wait.h>
#include <unistd.h>

#include <gtest/gtest.h>

#include "tvp/recording/csv.hpp"

namespace tvp::recording {
namespace {

namespace fs = std::filesystem;

std::string slurp(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::ostringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

class OutputFiles : public ::testing::Test {
 protected:
  void SetUp() override {
    root_ = fs::temp_directory_path() /
            ("tvp-output-files-" + std::string(::testing::UnitTest::GetInstance()->current_test_info()->name()) +
             "-" + std::to_string(::getpid()));
    fs::remove_all(root_);
    fs::create_directories(root_);
  }
  void TearDown() override {
    if (mounted_) ::umount2(small_.c_str(), MNT_DETACH);
    fs::remove_all(root_);
  }
  // Names in dir other than those listed (debris).
  static std::vector<std::string> entries(const fs::path& dir) {
    std::vector<std::string> names;
    for (const auto& e : fs::directory_iterator(dir)) names.push_back(e.path().filename().string());
    std::sort(names.begin(), names.end());
    return names;
  }
  // A 64 KiB file system: a full disk without filling the real one (needs root).
  bool mount_small_disk() {
    small_ = root_ / "small";
    fs::create_directories(small_);
    mounted_ = ::mount("tmpfs", small_.c_str(), "tmpfs", 0, "size=64k") == 0;
    return mounted_;
  }
  fs::path root_, small_;
  bool mounted_ = false;
};

TEST_F(OutputFiles, AtomicFileAppearsOnlyOnCommit) {
  const fs::path p = root_ / "out.csv";
  {
    AtomicFile f(p.string(), "tvp-test");
    f.write(std::string_view("a,b\n"));
    EXPECT_FALSE(fs::exists(p)) << "the final name must not exist before commit";
    f.commit();
  }
  EXPECT_EQ(slurp(p), "a,b\n");
  {
    AtomicFile f(p.string(), "tvp-test");
    f.write(std::string_view("replaced but abandoned"));
  }  // no commit: the old complete file stays, the temporary is gone
  EXPECT_EQ(slurp(p), "a,b\n");
  EXPECT_EQ(entries(root_), std::vector<std::string>{"out.csv"});
}

TEST_F(OutputFiles, PendingFileKeepsTheExtensionForLibrariesThatChooseByIt) {
  const fs::path p = root_ / "annotated.mkv";
  PendingFile f(p.string(), "tvp-test");
  EXPECT_EQ(fs::path(f.temp_path()).extension(), ".mkv");
  EXPECT_EQ(fs::path(f.temp_path()).parent_path(), root_);
  EXPECT_EQ(fs::path(f.temp_path()).filename().string().front(), '.');
  std::ofstream(f.temp_path()) << "x";
  f.commit();
  EXPECT_EQ(slurp(p), "x");
}

TEST_F(OutputFiles, FullDiskThrowsNamingTheFinalPathAndLeavesNothing) {
  if (!mount_small_disk()) GTEST_SKIP() << "cannot mount a tmpfs here (needs root): full-disk case not exercised";
  const fs::path p = small_ / "big.png";
  const std::string bytes(256 * 1024, 'x');  // 4× the file system
  try {
    write_file_atomically(p.string(), bytes, "tvp-test");
    FAIL() << "a write to a full disk must fail";
  } catch (const CsvError& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find(p.string()), std::string::npos) << what;
    EXPECT_EQ(what.find(".partial"), std::string::npos) << "the message names the temporary: " << what;
    EXPECT_NE(what.find("No space"), std::string::npos) << what;
  }
  EXPECT_TRUE(entries(small_).empty()) << "debris on the full disk";
}

TEST_F(OutputFiles, StagedDirectoryCommitsFilesAndRemovesReplacedOutputs) {
  const fs::path out = root_ / "replay";
  fs::create_directories(out);
  std::ofstream(out / "north_east.png") << "old plot of an earlier run";
  std::ofstream(out / "notes.txt") << "the user's own file";
  {
    StagedDirectory s(out.string(), "tvp-test");
    std::ofstream(s.staged("fixes.csv")) << "new";
    EXPECT_FALSE(fs::exists(out / "fixes.csv"));
    s.commit({"fixes.csv", "north_east.png"});
  }
  EXPECT_EQ(slurp(out / "fixes.csv"), "new");
  EXPECT_FALSE(fs::exists(out / "north_east.png")) << "a stale output of an earlier run survived";
  EXPECT_EQ(slurp(out / "notes.txt"), "the user's own file");
  EXPECT_EQ(entries(root_), std::vector<std::string>{"replay"});
}

TEST_F(OutputFiles, StagedDirectoryAbandonedLeavesNoDebrisAndNewDirectoryAppearsWhole) {
  const fs::path out = root_ / "recording";
  {
    StagedDirectory s(out.string(), "tvp-test");
    std::ofstream(s.staged("frames.csv")) << "index,t_ns\n";
  }
  EXPECT_TRUE(entries(root_).empty());
  {
    StagedDirectory s(out.string(), "tvp-test");
    std::ofstream(s.staged("frames.csv")) << "index,t_ns\n0,1\n";
    s.commit_as_new();
  }
  EXPECT_EQ(entries(out), std::vector<std::string>{"frames.csv"});
  EXPECT_EQ(entries(root_), std::vector<std::string>{"recording"});
}

TEST_F(OutputFiles, TemporariesOfDeadProcessesAreSweptOthersKept) {
  const pid_t child = ::fork();
  if (child == 0) ::_exit(0);
  ASSERT_GT(child, 0);
  int status = 0;
  ASSERT_EQ(::waitpid(child, &status, 0), child);  // reaped: its pid no longer runs
  const std::string dead = ".rec.tvp-test-" + std::to_string(child);
  const std::string dead_file = ".fixes.tvp-test-" + std::to_string(child) + ".partial.csv";
  const std::string alive = ".rec.tvp-test-" + std::to_string(::getppid());
  fs::create_directories(root_ / dead);
  std::ofstream(root_ / dead / "frames.csv") << "half";
  std::ofstream(root_ / dead_file) << "half";
  fs::create_directories(root_ / alive);
  std::ofstream(root_ / ".hidden-user-file") << "keep";
  std::ofstream(root_ / ".rec.other-tool-1") << "keep";
  EXPECT_EQ(remove_stale_temporaries(root_.string(), "tvp-test"), 2);
  EXPECT_EQ(entries(root_), (std::vector<std::string>{".hidden-user-file", ".rec.other-tool-1", alive}));
}

TEST_F(OutputFiles, SameFileAndWithin) {
  fs::create_directories(root_ / "a" / "b");
  std::ofstream(root_ / "a" / "f") << "x";
  EXPECT_TRUE(same_file((root_ / "a" / "f").string(), (root_ / "a" / "b" / ".." / "f").string()));
  EXPECT_FALSE(same_file((root_ / "a" / "f").string(), (root_ / "a" / "g").string()));
  EXPECT_TRUE(is_within((root_ / "a" / "b" / "new.mkv").string(), (root_ / "a").string()));
  EXPECT_TRUE(is_within((root_ / "a").string(), (root_ / "a").string()));
  EXPECT_FALSE(is_within((root_ / "ab").string(), (root_ / "a").string()));
  EXPECT_FALSE(is_within((root_ / "a").string(), (root_ / "a" / "b").string()));
}

}  // namespace
}  // namespace tvp::recording
