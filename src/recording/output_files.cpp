#include "tvp/recording/output_files.hpp"

#include <cerrno>
#include <csignal>
#include <cstring>
#include <filesystem>
#include <system_error>

#include <unistd.h>

#include "tvp/recording/csv.hpp"

namespace tvp::recording {

namespace fs = std::filesystem;

namespace {

// Built by appending: GCC 12 warns (-Wrestrict, a known false positive) on "." + string.
std::string pid_tag(std::string_view tool) {
  std::string tag(1, '.');
  tag.append(tool).append(1, '-').append(std::to_string(::getpid()));
  return tag;
}

std::string hidden(const std::string& name, std::string_view tool, std::string_view suffix) {
  std::string s(1, '.');
  s.append(name).append(pid_tag(tool)).append(suffix);
  return s;
}

// ".<name>.<tool>-<pid>" beside `final_path` (a directory, or a file whose extension is
// kept at the end so that libraries choosing a format by extension still work).
std::string temp_beside(const fs::path& final_path, std::string_view tool, bool keep_extension) {
  const fs::path abs = fs::absolute(final_path).lexically_normal();
  const fs::path name = abs.has_filename() ? abs.filename() : abs.parent_path().filename();
  const fs::path dir = abs.has_filename() ? abs.parent_path() : abs.parent_path().parent_path();
  if (!keep_extension) return (dir / hidden(name.string(), tool, "")).string();
  return (dir / hidden(name.stem().string(), tool, ".partial" + name.extension().string())).string();
}

std::string errno_text(int err) { return std::strerror(err); }

// The pid in ".<anything>.<tool>-<pid>" or ".<anything>.<tool>-<pid>.partial<ext>"; 0 when
// the name is not one of our temporaries.
pid_t temporary_pid(const std::string& name, std::string_view tool) {
  if (name.empty() || name.front() != '.') return 0;
  std::string tag(1, '.');
  tag.append(tool).append(1, '-');
  const std::size_t at = name.rfind(tag);
  if (at == std::string::npos || at == 0) return 0;
  std::size_t i = at + tag.size();
  long pid = 0;
  const std::size_t digits_start = i;
  while (i < name.size() && name[i] >= '0' && name[i] <= '9' && i - digits_start < 10) pid = pid * 10 + (name[i++] - '0');
  if (i == digits_start || pid <= 0) return 0;
  if (i != name.size() && name.compare(i, 8, ".partial") != 0) return 0;
  return static_cast<pid_t>(pid);
}

bool process_exists(pid_t pid) noexcept { return ::kill(pid, 0) == 0 || errno == EPERM; }

}  // namespace

// ------------------------------------------------------------------------- PendingFile

PendingFile::PendingFile(std::string final_path, std::string_view tool) : final_(std::move(final_path)) {
  if (final_.empty()) throw CsvError("output path is empty");
  std::error_code ec;
  if (fs::is_directory(final_, ec)) throw CsvError(final_ + ": is a directory; give a file name");
  const fs::path parent = fs::absolute(final_).parent_path();
  fs::create_directories(parent, ec);
  if (ec) throw CsvError(final_ + ": cannot create its directory " + parent.string() + " (" + ec.message() + ")");
  remove_stale_temporaries(parent.string(), tool);
  temp_ = temp_beside(final_, tool, true);
  fs::remove(temp_, ec);
}

PendingFile::~PendingFile() {
  if (done_) return;
  std::error_code ec;
  fs::remove(temp_, ec);
}

void PendingFile::commit() {
  if (done_) return;
  std::error_code ec;
  fs::rename(temp_, final_, ec);
  if (ec) throw CsvError(final_ + ": cannot move the finished output into place (" + ec.message() + ")");
  done_ = true;
}

// -------------------------------------------------------------------------- AtomicFile

AtomicFile::AtomicFile(std::string final_path, std::string_view tool) : pending_(std::move(final_path), tool) {
  file_ = std::fopen(pending_.temp_path().c_str(), "wb");
  if (file_ == nullptr) {
    const int err = errno;
    throw CsvError(pending_.path() + ": cannot create (" + errno_text(err) + ")");
  }
}

AtomicFile::~AtomicFile() {
  if (file_ != nullptr) std::fclose(file_);
}

void AtomicFile::write(std::string_view bytes) {
  if (file_ == nullptr) throw CsvError(pending_.path() + ": write after commit");
  if (std::fwrite(bytes.data(), 1, bytes.size(), file_) != bytes.size()) {
    const int err = errno;
    throw CsvError(pending_.path() + ": write error (" + errno_text(err) + ")");
  }
}

void AtomicFile::write(std::span<const std::uint8_t> bytes) {
  write(std::string_view(reinterpret_cast<const char*>(bytes.data()), bytes.size()));
}

void AtomicFile::commit() {
  if (file_ == nullptr) return;
  std::FILE* f = file_;
  file_ = nullptr;
  // fclose flushes; a full disk often shows only here (buffered data), so both count.
  const bool flushed = std::fflush(f) == 0;
  const int flush_err = errno;
  const bool closed = std::fclose(f) == 0;
  const int close_err = errno;
  if (!flushed || !closed)
    throw CsvError(pending_.path() + ": write error (" + errno_text(flushed ? close_err : flush_err) + ")");
  pending_.commit();
}

void write_file_atomically(const std::string& path, std::string_view bytes, std::string_view tool) {
  AtomicFile f(path, tool);
  f.write(bytes);
  f.commit();
}

// --------------------------------------------------------------------- StagedDirectory

StagedDirectory::StagedDirectory(std::string final_dir, std::string_view tool) : final_(std::move(final_dir)) {
  if (final_.empty()) throw CsvError("output directory is empty");
  std::error_code ec;
  if (fs::exists(final_, ec) && !fs::is_directory(final_, ec))
    throw CsvError(final_ + ": exists and is not a directory");
  tmp_ = temp_beside(final_, tool, false);
  const fs::path parent = fs::path(tmp_).parent_path();
  fs::create_directories(parent, ec);
  if (ec) throw CsvError(final_ + ": cannot create its parent directory (" + ec.message() + ")");
  remove_stale_temporaries(parent.string(), tool);
  fs::remove_all(tmp_, ec);
  fs::create_directory(tmp_, ec);
  if (ec) throw CsvError(final_ + ": cannot create a staging directory beside it (" + ec.message() + ")");
}

StagedDirectory::~StagedDirectory() {
  if (done_) return;
  std::error_code ec;
  fs::remove_all(tmp_, ec);
}

std::string StagedDirectory::staged(std::string_view name) const { return (fs::path(tmp_) / name).string(); }

void StagedDirectory::commit(const std::vector<std::string>& replaces) {
  std::error_code ec;
  fs::create_directories(final_, ec);
  if (ec) throw CsvError(final_ + ": cannot create (" + ec.message() + ")");
  for (const std::string& name : replaces) fs::remove(fs::path(final_) / name, ec);
  for (const auto& e : fs::directory_iterator(tmp_, ec)) {
    fs::rename(e.path(), fs::path(final_) / e.path().filename(), ec);
    if (ec)
      throw CsvError((fs::path(final_) / e.path().filename()).string() + ": cannot move into place (" + ec.message() +
                     ")");
  }
  if (ec) throw CsvError(final_ + ": cannot list the staged outputs (" + ec.message() + ")");
  fs::remove(tmp_, ec);
  done_ = true;
}

void StagedDirectory::commit_as_new() {
  std::error_code ec;
  // rename(2) replaces an empty directory atomically; a non-empty one fails (ENOTEMPTY).
  fs::rename(tmp_, final_, ec);
  if (ec) throw CsvError(final_ + ": cannot move the finished output into place (" + ec.message() + ")");
  done_ = true;
}

int remove_stale_temporaries(const std::string& dir, std::string_view tool) noexcept {
  int removed = 0;
  std::error_code ec;
  for (const auto& e : fs::directory_iterator(dir, ec)) {
    const pid_t pid = temporary_pid(e.path().filename().string(), tool);
    if (pid == 0 || pid == ::getpid() || process_exists(pid)) continue;
    std::error_code rm;
    if (fs::remove_all(e.path(), rm) > 0 && !rm) ++removed;
  }
  return removed;
}

bool same_file(const std::string& a, const std::string& b) noexcept {
  std::error_code ec;
  return fs::exists(a, ec) && fs::exists(b, ec) && fs::equivalent(a, b, ec) && !ec;
}

bool is_within(const std::string& path, const std::string& dir) noexcept {
  std::error_code ec;
  const fs::path p = fs::weakly_canonical(fs::absolute(path), ec);
  if (ec) return false;
  const fs::path d = fs::weakly_canonical(fs::absolute(dir), ec);
  if (ec) return false;
  auto pi = p.begin();
  for (auto di = d.begin(); di != d.end(); ++di, ++pi) {
    if (di->empty()) continue;  // a trailing separator
    if (pi == p.end() || *pi != *di) return false;
  }
  return true;
}

}  // namespace tvp::recording
