#pragma once
// What the end-to-end tests share: running the real tvp-sim and tvp-replay command lines.
// Flights are rendered into the build tree once and reused while tvp-sim and the command
// line are unchanged. TVP_SIM_EXE, TVP_REPLAY_EXE and TVP_E2E_DIR come from CMake.

#include <sys/stat.h>
#include <sys/wait.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <sstream>
#include <string>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

namespace tvp::e2e {

namespace fs = std::filesystem;
using nlohmann::json;

inline const std::string kSim = TVP_SIM_EXE;
inline const std::string kReplay = TVP_REPLAY_EXE;
inline const fs::path kDir = TVP_E2E_DIR;

inline std::string slurp(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::ostringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

inline void rewrite(const fs::path& file, const std::string& text) { std::ofstream(file, std::ios::binary) << text; }

/// Runs a shell command, stdout+stderr into log; returns the exit status.
inline int run(const std::string& cmd, const fs::path& log) {
  const int rc = std::system((cmd + " > '" + log.string() + "' 2>&1").c_str());
  return WIFEXITED(rc) ? WEXITSTATUS(rc) : 128;
}

/// Renders (or reuses) a flight; args are tvp-sim options besides --out.
inline fs::path render(const std::string& name, const std::string& args) {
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
inline json replay(const fs::path& rec, const std::string& out_name, const std::string& extra = "") {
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

}  // namespace tvp::e2e
