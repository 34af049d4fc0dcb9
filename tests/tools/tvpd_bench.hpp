#pragma once
// A bench for the real tvpd in the tests: child processes with their output in files, ptys
// behind symlinks (as /dev/serial/by-id names are), socat pty pairs, rendered flights, and
// readers for what the daemon recorded. Header-only; needs GoogleTest.

#include <fcntl.h>
#include <poll.h>
#include <pty.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <mutex>
#include <optional>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "peer_process.hpp"  // find_program

extern char** environ;

namespace tvp::test {

namespace fs = std::filesystem;
using namespace std::chrono_literals;

inline std::string slurp(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::ostringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

inline void write_text(const fs::path& p, const std::string& text) {
  std::ofstream out(p, std::ios::binary | std::ios::trunc);
  out << text;
}

class TempDir {
 public:
  explicit TempDir(const std::string& tag) {
    std::string tmpl = (fs::temp_directory_path() / ("tvp-" + tag + "-XXXXXX")).string();
    path_ = ::mkdtemp(tmpl.data());
  }
  ~TempDir() {
    std::error_code ec;
    if (std::getenv("TVP_KEEP_TEST_DIRS") == nullptr) fs::remove_all(path_, ec);
  }
  [[nodiscard]] const fs::path& path() const { return path_; }
  [[nodiscard]] std::string operator/(const std::string& name) const { return (path_ / name).string(); }

 private:
  fs::path path_;
};

/// A child process: stdout and stderr into files, extra environment variables.
class Proc {
 public:
  Proc(const std::vector<std::string>& argv, const std::string& out_file, const std::string& err_file,
       const std::map<std::string, std::string>& env = {}) {
    std::vector<char*> args;
    for (const auto& a : argv) args.push_back(const_cast<char*>(a.c_str()));
    args.push_back(nullptr);
    std::vector<std::string> env_strings;
    for (char** e = environ; *e != nullptr; ++e) {
      const std::string s(*e);
      const auto eq = s.find('=');
      if (eq != std::string::npos && env.count(s.substr(0, eq))) continue;
      env_strings.push_back(s);
    }
    for (const auto& [k, v] : env) env_strings.push_back(k + "=" + v);
    std::vector<char*> envp;
    for (auto& s : env_strings) envp.push_back(s.data());
    envp.push_back(nullptr);
    posix_spawn_file_actions_t fa;
    posix_spawn_file_actions_init(&fa);
    posix_spawn_file_actions_addopen(&fa, STDOUT_FILENO, out_file.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    posix_spawn_file_actions_addopen(&fa, STDERR_FILENO, err_file.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    start_ = std::chrono::steady_clock::now();
    if (posix_spawn(&pid_, args[0], &fa, nullptr, args.data(), envp.data()) != 0) pid_ = -1;
    posix_spawn_file_actions_destroy(&fa);
  }
  ~Proc() {
    if (pid_ > 0 && !status_) {
      ::kill(pid_, SIGKILL);
      int st = 0;
      ::waitpid(pid_, &st, 0);
    }
  }
  Proc(const Proc&) = delete;
  Proc& operator=(const Proc&) = delete;

  [[nodiscard]] bool started() const { return pid_ > 0; }
  [[nodiscard]] pid_t pid() const { return pid_; }
  void signal(int sig) const {
    if (pid_ > 0) ::kill(pid_, sig);
  }
  [[nodiscard]] bool running() {
    poll_exit();
    return pid_ > 0 && !status_;
  }
  /// Exit code (128 + signal when killed), or nullopt if still running after timeout.
  std::optional<int> wait(std::chrono::milliseconds timeout) {
    const auto end = std::chrono::steady_clock::now() + timeout;
    while (!poll_exit() && std::chrono::steady_clock::now() < end) std::this_thread::sleep_for(2ms);
    return status_;
  }

 private:
  bool poll_exit() {
    if (pid_ <= 0 || status_) return status_.has_value();
    int st = 0;
    if (::waitpid(pid_, &st, WNOHANG) != pid_) return false;
    status_ = WIFEXITED(st) ? WEXITSTATUS(st) : 128 + WTERMSIG(st);
    return true;
  }
  pid_t pid_ = -1;
  std::optional<int> status_;
  std::chrono::steady_clock::time_point start_;
};

/// A pty whose slave is reached through a symlink (the daemon's device); a thread reads the
/// master into a buffer and can forward the bytes to another descriptor (gpsd's pty).
class LinkedPty {
 public:
  explicit LinkedPty(std::string link) : link_(std::move(link)) { open(); }
  ~LinkedPty() { close(); }
  void open() {
    int slave = -1;
    char name[128];
    if (::openpty(&master_, &slave, name, nullptr, nullptr) != 0) throw std::runtime_error("openpty");
    ::close(slave);
    // Not inherited by the processes a test starts (tvpd among them): closing it must hang
    // the line up, as an unplugged adapter does.
    ::fcntl(master_, F_SETFD, FD_CLOEXEC);
    std::error_code ec;
    fs::remove(link_, ec);
    fs::create_symlink(name, link_);
    stop_ = false;
    reader_ = std::thread([this] {
      char b[4096];
      while (!stop_) {
        pollfd p{master_, POLLIN, 0};
        if (::poll(&p, 1, 20) <= 0) continue;
        const ssize_t n = ::read(master_, b, sizeof b);
        if (n <= 0) {
          std::this_thread::sleep_for(5ms);  // EIO while nobody has the slave open
          continue;
        }
        std::lock_guard lock(mutex_);
        data_.append(b, static_cast<std::size_t>(n));
        if (forward_ >= 0) [[maybe_unused]] const ssize_t w = ::write(forward_, b, static_cast<std::size_t>(n));
      }
    });
  }
  /// The far end goes away (unplugged): the master closes and the device name disappears.
  void close() {
    stop_ = true;
    if (reader_.joinable()) reader_.join();
    if (master_ >= 0) ::close(master_);
    master_ = -1;
    std::error_code ec;
    fs::remove(link_, ec);
  }
  void forward_to(int fd) {
    std::lock_guard lock(mutex_);
    forward_ = fd;
  }
  [[nodiscard]] std::string data() const {
    std::lock_guard lock(mutex_);
    return data_;
  }
  [[nodiscard]] const std::string& path() const { return link_; }

 private:
  std::string link_;
  int master_ = -1;
  int forward_ = -1;
  mutable std::mutex mutex_;
  std::string data_;
  std::atomic<bool> stop_{false};
  std::thread reader_;
};

/// socat pty pair: both ends as named links.
class SocatPair {
 public:
  SocatPair(const std::string& socat, const std::string& a, const std::string& b, const fs::path& dir)
      : proc_({socat, "pty,raw,echo=0,link=" + a, "pty,raw,echo=0,link=" + b}, (dir / "socat.out").string(),
              (dir / ("socat-" + fs::path(a).filename().string() + ".err")).string()) {
    for (int i = 0; i < 300 && !(fs::exists(a) && fs::exists(b)); ++i) std::this_thread::sleep_for(10ms);
  }
  [[nodiscard]] bool ok() const { return proc_.started(); }

 private:
  Proc proc_;
};

/// JSON objects, one per line (the FC simulator's log).
inline std::vector<nlohmann::json> json_lines(const fs::path& p) {
  std::vector<nlohmann::json> out;
  std::istringstream in(slurp(p));
  for (std::string line; std::getline(in, line);) {
    if (line.empty() || line.front() != '{') continue;
    try {
      out.push_back(nlohmann::json::parse(line));
    } catch (const std::exception&) {
    }
  }
  return out;
}

/// The part directories of the daemon's recording sessions under dir, in order.
inline std::vector<fs::path> parts_under(const fs::path& dir) {
  std::vector<fs::path> parts;
  std::error_code ec;
  for (const auto& s : fs::directory_iterator(dir, ec))
    if (s.is_directory())
      for (const auto& p : fs::directory_iterator(s.path(), ec))
        if (p.is_directory() && fs::exists(p.path() / "frames.csv")) parts.push_back(p.path());
  std::sort(parts.begin(), parts.end());
  return parts;
}

inline int count_of(const std::string& text, const std::string& what) {
  int n = 0;
  for (std::size_t p = text.find(what); p != std::string::npos; p = text.find(what, p + 1)) ++n;
  return n;
}

}  // namespace tvp::test
