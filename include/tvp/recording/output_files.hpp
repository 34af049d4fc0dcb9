#pragma once
// Writing outputs without ever destroying or truncating a user's data.
//
// The rules every tool follows (tvp-replay, tvp-sim, tvp-target, later the daemon's
// tools):
//   1. An output is written under a temporary name beside its final path and renamed into
//      place only after every byte was written and the file was closed without error.
//      A run that fails, or is interrupted, leaves no file under a final name.
//   2. The temporary name carries the writer's pid; a later run removes the temporaries of
//      processes that no longer exist (a kill -9 or a power cut leaves them behind).
//   3. The input of a run is never an output of it (same_file / is_within).
//
// Renaming within one directory is atomic on POSIX file systems, so a reader sees either
// the old complete file or the new complete one, never a mixture.

#include <cstdint>
#include <cstdio>
#include <span>
#include <string>
#include <string_view>
#include <vector>

namespace tvp::recording {

/// A final path reserved for an output that some other writer produces (e.g. a video
/// written by OpenCV): the writer writes temp_path(), which keeps the final name's
/// extension (".<stem>.<tool>-<pid>.partial<ext>" in the same directory) so that a library
/// choosing the container from the extension still works. commit() renames it into place;
/// without commit() the destructor removes it.
class PendingFile {
 public:
  /// tool: short name of the writer, part of the temporary's name (e.g. "tvp-replay").
  PendingFile(std::string final_path, std::string_view tool);
  ~PendingFile();
  PendingFile(const PendingFile&) = delete;
  PendingFile& operator=(const PendingFile&) = delete;

  /// Renames the temporary to the final path. Throws CsvError naming the final path.
  void commit();
  const std::string& path() const noexcept { return final_; }
  const std::string& temp_path() const noexcept { return temp_; }

 private:
  std::string final_;
  std::string temp_;
  bool done_ = false;
};

/// One output file written through a PendingFile. commit() flushes, closes and renames it.
/// Errors (cannot create, a write error such as a full disk, close or rename failure)
/// throw CsvError naming the FINAL path, never the temporary one.
class AtomicFile {
 public:
  AtomicFile(std::string final_path, std::string_view tool);
  ~AtomicFile();
  AtomicFile(const AtomicFile&) = delete;
  AtomicFile& operator=(const AtomicFile&) = delete;

  void write(std::string_view bytes);
  void write(std::span<const std::uint8_t> bytes);
  /// All bytes written and closed without error: rename to the final path.
  void commit();
  const std::string& path() const noexcept { return pending_.path(); }

 private:
  PendingFile pending_;
  std::FILE* file_ = nullptr;
};

/// The whole file in one call (through AtomicFile).
void write_file_atomically(const std::string& path, std::string_view bytes, std::string_view tool);

/// A directory of outputs built under ".<name>.<tool>-<pid>" beside its final path.
/// commit() moves the staged files into the final directory (created if missing), each by
/// one rename; files of an earlier run listed in `replaces` that this run did not produce
/// are removed first, so stale outputs never sit beside new ones. Without commit() the
/// destructor removes the staging directory.
class StagedDirectory {
 public:
  StagedDirectory(std::string final_dir, std::string_view tool);
  ~StagedDirectory();
  StagedDirectory(const StagedDirectory&) = delete;
  StagedDirectory& operator=(const StagedDirectory&) = delete;

  /// Path of `name` inside the staging directory.
  std::string staged(std::string_view name) const;
  const std::string& staging_dir() const noexcept { return tmp_; }
  const std::string& final_dir() const noexcept { return final_; }

  /// Moves every staged file into the final directory; `replaces` names earlier outputs to
  /// remove from it first. Throws CsvError naming the final directory on failure.
  void commit(const std::vector<std::string>& replaces = {});
  /// The final directory must not exist yet (or be empty): the staging directory itself is
  /// renamed to it, so the final name appears complete or not at all (a recording).
  void commit_as_new();

 private:
  std::string final_;
  std::string tmp_;
  bool done_ = false;
};

/// Removes temporaries ".*.<tool>-<pid>[.partial]" in dir whose pid no longer runs (left by
/// a killed run). Returns how many were removed; never throws.
int remove_stale_temporaries(const std::string& dir, std::string_view tool) noexcept;

/// Both paths name the same existing file or directory.
bool same_file(const std::string& a, const std::string& b) noexcept;
/// path is dir itself or lies inside it (after resolving "..", symlinks of existing parts).
bool is_within(const std::string& path, const std::string& dir) noexcept;

}  // namespace tvp::recording
