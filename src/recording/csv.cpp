#include "tvp/recording/csv.hpp"

#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>

namespace tvp::recording {

namespace {

std::string_view trim(std::string_view s) noexcept {
  while (!s.empty() && (s.front() == ' ' || s.front() == '\t')) s.remove_prefix(1);
  while (!s.empty() && (s.back() == ' ' || s.back() == '\t' || s.back() == '\r')) s.remove_suffix(1);
  return s;
}

// Splits one line at commas into trimmed views appended to out.
void split_line(std::string_view line, std::vector<std::string_view>& out) {
  std::size_t start = 0;
  while (true) {
    const std::size_t comma = line.find(',', start);
    if (comma == std::string_view::npos) {
      out.push_back(trim(line.substr(start)));
      return;
    }
    out.push_back(trim(line.substr(start, comma - start)));
    start = comma + 1;
  }
}

std::string quoted(std::string_view s) {
  std::string q;
  q.reserve(s.size() + 2);
  q += '\'';
  // Keep messages one line and short even for binary garbage.
  for (char c : s.substr(0, 40)) q += (c >= 32 && c < 127) ? c : '?';
  if (s.size() > 40) q += "...";
  q += '\'';
  return q;
}

}  // namespace

std::optional<std::int64_t> parse_int(std::string_view text) noexcept {
  if (text.empty()) return std::nullopt;
  if (text.front() == '+') text.remove_prefix(1);
  std::int64_t v = 0;
  const auto [ptr, ec] = std::from_chars(text.data(), text.data() + text.size(), v);
  if (ec != std::errc() || ptr != text.data() + text.size()) return std::nullopt;
  return v;
}

std::optional<double> parse_double(std::string_view text) noexcept {
  if (text.empty()) return std::nullopt;
  if (text.front() == '+') text.remove_prefix(1);
  double v = 0.0;
  const auto [ptr, ec] =
      std::from_chars(text.data(), text.data() + text.size(), v, std::chars_format::general);
  if (ec != std::errc() || ptr != text.data() + text.size() || !std::isfinite(v)) return std::nullopt;
  return v;
}

CsvTable CsvTable::read_file(const std::string& path) {
  std::error_code ec;
  if (std::filesystem::is_directory(path, ec)) throw CsvError(path + ": is a directory, expected a CSV file");
  std::ifstream in(path, std::ios::binary);
  if (!in) throw CsvError(path + ": cannot open (" + std::strerror(errno) + ")");
  std::ostringstream ss;
  ss << in.rdbuf();
  if (in.bad()) throw CsvError(path + ": read error");
  return parse(std::move(ss).str(), path);
}

CsvTable CsvTable::parse(std::string text, std::string name) {
  CsvTable t;
  t.name_ = std::move(name);
  t.text_ = std::move(text);
  const std::string_view all(t.text_);
  std::vector<std::string_view> row;
  std::size_t pos = 0;
  // A UTF-8 byte-order mark (spreadsheets write one) is not part of the first column's name.
  constexpr std::string_view kUtf8Bom = "\xEF\xBB\xBF";
  if (all.substr(0, kUtf8Bom.size()) == kUtf8Bom) pos = kUtf8Bom.size();
  int line_no = 0;
  bool have_header = false;
  while (pos < all.size()) {
    std::size_t end = all.find('\n', pos);
    if (end == std::string_view::npos) end = all.size();
    const std::string_view line = all.substr(pos, end - pos);
    pos = end + 1;
    ++line_no;
    if (trim(line).empty()) continue;
    if (line.find('\0') != std::string_view::npos)
      throw CsvError(t.name_ + ":" + std::to_string(line_no) + ": binary data (NUL byte), not a CSV text file");
    row.clear();
    split_line(line, row);
    if (!have_header) {
      for (std::size_t i = 0; i < row.size(); ++i) {
        if (row[i].empty())
          throw CsvError(t.name_ + ":" + std::to_string(line_no) + ": header column " + std::to_string(i + 1) +
                         " has no name");
        for (std::size_t j = 0; j < i; ++j)
          if (row[j] == row[i])
            throw CsvError(t.name_ + ":" + std::to_string(line_no) + ": header names column " + quoted(row[i]) +
                           " twice");
      }
      t.header_.assign(row.begin(), row.end());
      have_header = true;
      continue;
    }
    if (row.size() != t.header_.size())
      throw CsvError(t.name_ + ":" + std::to_string(line_no) + ": " + std::to_string(row.size()) +
                     " cells, the header has " + std::to_string(t.header_.size()) + " columns");
    for (const std::string_view c : row)
      t.cells_.push_back({static_cast<std::size_t>(c.data() - all.data()), c.size()});
    t.line_of_row_.push_back(line_no);
  }
  if (!have_header) throw CsvError(t.name_ + ": empty file, expected a header line");
  return t;
}

std::optional<std::size_t> CsvTable::find_column(std::string_view column) const noexcept {
  for (std::size_t i = 0; i < header_.size(); ++i)
    if (header_[i] == column) return i;
  return std::nullopt;
}

std::size_t CsvTable::require_column(std::string_view column) const {
  if (auto i = find_column(column)) return *i;
  std::string have;
  for (std::size_t i = 0; i < header_.size(); ++i) {
    if (i) have += ',';
    have += header_[i];
  }
  throw CsvError(name_ + ": missing column '" + std::string(column) + "' (header: " + have + ")");
}

void CsvTable::fail(std::size_t row, std::size_t col, const std::string& what) const {
  throw CsvError(name_ + ":" + std::to_string(line_of(row)) + ": column '" + header_[col] + "' (" +
                 std::to_string(col + 1) + "): " + what);
}

void CsvTable::fail_row(std::size_t row, const std::string& what) const {
  throw CsvError(name_ + ":" + std::to_string(line_of(row)) + ": " + what);
}

std::int64_t CsvTable::get_int(std::size_t row, std::size_t col) const {
  const std::string_view c = cell(row, col);
  if (c.empty()) fail(row, col, "empty cell, expected an integer");
  if (auto v = parse_int(c)) return *v;
  fail(row, col, "cannot parse " + quoted(c) + " as an integer");
}

double CsvTable::get_double(std::size_t row, std::size_t col) const {
  const std::string_view c = cell(row, col);
  if (c.empty()) fail(row, col, "empty cell, expected a number");
  if (auto v = parse_double(c)) return *v;
  fail(row, col, "cannot parse " + quoted(c) + " as a finite number");
}

std::optional<double> CsvTable::get_optional_double(std::size_t row, std::size_t col) const {
  if (cell(row, col).empty()) return std::nullopt;
  return get_double(row, col);
}

bool CsvTable::get_bool(std::size_t row, std::size_t col) const {
  const std::string_view c = cell(row, col);
  if (c == "1" || c == "true") return true;
  if (c == "0" || c == "false") return false;
  fail(row, col, "cannot parse " + quoted(c) + " as a boolean (0, 1, true, false)");
}

void append_int(std::string& out, std::int64_t v) {
  char buf[24];
  const auto [ptr, ec] = std::to_chars(buf, buf + sizeof buf, v);
  (void)ec;  // 24 chars always suffice for int64
  out.append(buf, ptr);
}

void append_fixed(std::string& out, double v, int decimals) {
  if (!std::isfinite(v)) return;
  // 1e300 in fixed notation needs ~300 digits; CSV values here are far smaller, but
  // fall back to a larger buffer rather than truncate.
  char buf[64];
  auto res = std::to_chars(buf, buf + sizeof buf, v, std::chars_format::fixed, decimals);
  std::string big;
  const char* begin = buf;
  if (res.ec != std::errc()) {
    big.resize(400 + static_cast<std::size_t>(decimals));
    res = std::to_chars(big.data(), big.data() + big.size(), v, std::chars_format::fixed, decimals);
    begin = big.data();
  }
  // "-0.000" → "0.000": the sign of a value that rounds to zero is noise.
  if (*begin == '-') {
    bool all_zero = true;
    for (const char* p = begin + 1; p < res.ptr; ++p)
      if (*p != '0' && *p != '.') all_zero = false;
    if (all_zero) ++begin;
  }
  out.append(begin, static_cast<std::size_t>(res.ptr - begin));
}

CsvWriter::CsvWriter(const std::string& path, const std::vector<std::string>& columns)
    : path_(path), columns_(columns.size()) {
  file_ = std::fopen(path.c_str(), "wb");
  if (!file_) throw CsvError(path + ": cannot create (" + std::strerror(errno) + ")");
  line_.reserve(512);
  for (const auto& c : columns) text(c);
  end_row();
}

CsvWriter::~CsvWriter() {
  try {
    close();
  } catch (...) {
    // A destructor must not throw; call close() explicitly to see write errors.
  }
}

void CsvWriter::separator() {
  if (cells_in_row_ > 0) line_ += ',';
  ++cells_in_row_;
}

CsvWriter& CsvWriter::integer(std::int64_t v) {
  separator();
  append_int(line_, v);
  return *this;
}

CsvWriter& CsvWriter::fixed(double v, int decimals) {
  separator();
  append_fixed(line_, v, decimals);
  return *this;
}

CsvWriter& CsvWriter::fixed(const std::optional<double>& v, int decimals) {
  separator();
  if (v) append_fixed(line_, *v, decimals);
  return *this;
}

CsvWriter& CsvWriter::text(std::string_view v) {
  separator();
  line_ += v;
  return *this;
}

CsvWriter& CsvWriter::empty() {
  separator();
  return *this;
}

void CsvWriter::end_row() {
  if (!file_) throw CsvError(path_ + ": write after close");
  if (cells_in_row_ != columns_)
    throw CsvError(path_ + ": internal error: row with " + std::to_string(cells_in_row_) + " cells, header has " +
                   std::to_string(columns_));
  line_ += '\n';
  if (std::fwrite(line_.data(), 1, line_.size(), file_) != line_.size())
    throw CsvError(path_ + ": write error (" + std::strerror(errno) + ")");
  line_.clear();
  cells_in_row_ = 0;
}

void CsvWriter::flush() {
  if (file_ && std::fflush(file_) != 0) throw CsvError(path_ + ": write error (" + std::strerror(errno) + ")");
}

void CsvWriter::close() {
  if (!file_) return;
  std::FILE* f = file_;
  file_ = nullptr;
  const bool flushed = std::fflush(f) == 0;
  const bool closed = std::fclose(f) == 0;
  if (!flushed || !closed) throw CsvError(path_ + ": write error on close (" + std::strerror(errno) + ")");
}

}  // namespace tvp::recording
