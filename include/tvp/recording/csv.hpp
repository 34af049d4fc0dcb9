#pragma once
// Strict CSV reading and deterministic CSV writing for the files of docs/conventions.md.
//
// Format: comma-separated, one header line naming the columns, no quoting (every cell is
// a number, a short word or empty). Blank lines are ignored, a trailing '\r' (CRLF files)
// and spaces around cells are stripped. Extra columns are allowed and ignored by the typed
// readers. Every problem is a std::runtime_error (CsvError) whose what() is one line:
//   <file>:<line>: column '<name>' (<n>): <what is wrong>
// Numbers are written with std::to_chars in fixed notation with a fixed number of decimals,
// so identical input gives byte-identical files on every machine.

#include <cstdint>
#include <cstdio>
#include <optional>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

namespace tvp::recording {

/// Every recording/CSV problem; what() is one line naming the file (and line, column).
class CsvError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// A whole CSV file parsed in memory. Cells are kept as offsets into the owned text, so a
/// table stays valid when copied or moved.
class CsvTable {
 public:
  /// Reads and splits a file; throws CsvError naming the file when it cannot be read, has
  /// no header, has duplicate or empty column names, or a row with a different number of
  /// cells than the header.
  static CsvTable read_file(const std::string& path);
  /// Same for text in memory; name is used in the messages (normally the file path).
  static CsvTable parse(std::string text, std::string name);

  const std::string& name() const noexcept { return name_; }
  std::size_t rows() const noexcept { return line_of_row_.size(); }
  std::size_t columns() const noexcept { return header_.size(); }
  const std::vector<std::string>& header() const noexcept { return header_; }

  std::optional<std::size_t> find_column(std::string_view column) const noexcept;
  /// Throws CsvError "<file>: missing column '<name>' (header: a,b,c)".
  std::size_t require_column(std::string_view column) const;

  std::string_view cell(std::size_t row, std::size_t col) const noexcept {
    const Span& c = cells_[row * header_.size() + col];
    return std::string_view(text_).substr(c.offset, c.length);
  }
  /// 1-based line number of a data row in the file.
  int line_of(std::size_t row) const noexcept { return line_of_row_[row]; }

  /// Typed cells; each throws CsvError naming file, line and column on an empty or
  /// unparsable cell (for doubles also on nan/inf).
  std::int64_t get_int(std::size_t row, std::size_t col) const;
  double get_double(std::size_t row, std::size_t col) const;
  /// Empty cell → nullopt; anything else must parse.
  std::optional<double> get_optional_double(std::size_t row, std::size_t col) const;
  /// 0/1/true/false.
  bool get_bool(std::size_t row, std::size_t col) const;

  /// Throws CsvError "<file>:<line>: column '<name>' (<col+1>): <what>".
  [[noreturn]] void fail(std::size_t row, std::size_t col, const std::string& what) const;
  /// Throws CsvError "<file>:<line>: <what>".
  [[noreturn]] void fail_row(std::size_t row, const std::string& what) const;

 private:
  std::string name_;
  struct Span {
    std::size_t offset, length;
  };
  std::string text_;
  std::vector<std::string> header_;
  std::vector<Span> cells_;  // row-major, rows() × columns()
  std::vector<int> line_of_row_;
};

/// Parses a whole cell as a decimal integer / finite double (no surrounding text).
std::optional<std::int64_t> parse_int(std::string_view text) noexcept;
std::optional<double> parse_double(std::string_view text) noexcept;

/// Appends v in fixed notation with `decimals` digits (std::to_chars: locale-independent,
/// deterministic). A value that rounds to zero is written without a minus sign; a
/// non-finite value is written as an empty cell.
void append_fixed(std::string& out, double v, int decimals);
void append_int(std::string& out, std::int64_t v);

/// Writes one CSV file row by row. The line buffer is reserved once, so writing a row
/// does not allocate in steady state. Throws CsvError naming the file on I/O errors and
/// when a row has the wrong number of cells (a programming error caught early).
class CsvWriter {
 public:
  CsvWriter(const std::string& path, const std::vector<std::string>& columns);
  ~CsvWriter();
  CsvWriter(const CsvWriter&) = delete;
  CsvWriter& operator=(const CsvWriter&) = delete;

  CsvWriter& integer(std::int64_t v);
  CsvWriter& fixed(double v, int decimals);
  /// nullopt → empty cell.
  CsvWriter& fixed(const std::optional<double>& v, int decimals);
  CsvWriter& text(std::string_view v);
  CsvWriter& empty();
  void end_row();
  void flush();
  /// Flushes and closes; throws on a write error. Called by the destructor (which swallows).
  void close();

  const std::string& path() const noexcept { return path_; }

 private:
  void separator();
  std::string path_;
  std::FILE* file_ = nullptr;
  std::size_t columns_ = 0;
  std::size_t cells_in_row_ = 0;
  std::string line_;
};

}  // namespace tvp::recording
