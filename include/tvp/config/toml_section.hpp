#pragma once
// Reading one TOML section onto a stage's parameter struct, strictly, with messages that
// name the file, the line and the key:
//
//   tvpd.toml:12: [smoothing] step_h_m: expected a number > 0, got "abc"
//   --set smoothing.step_h_m=abc: [smoothing] step_h_m: expected a number > 0, got "abc"
//
// TomlSection is the reading visitor of a stage's parameter list (visit_params, see
// tvp/core/params.hpp): each call reads one key if present (type and allowed values
// checked against the stage's own Range, so the configuration accepts exactly what the
// stage accepts), records it as known, and leaves the field's default otherwise. finish()
// turns every key that was not read into an error (a typo must not silently keep a
// default); check() runs the stage's validate() and puts file, line and key in front of
// its ParamError. TomlWriter is the writing visitor of the same list (config::to_toml:
// tvp-sim writes the sections it rendered with into a recording's config.toml).
//
// How a section is added (as [capture] and [recording] are, tvp/capture/params.hpp and
// tvp/recording/params.hpp): the stage declares a plain parameter struct, its
// visit_params() and a validate() that throws tvp::ParamError, in a header that includes
// no hardware header (no <linux/videodev2.h>, no <termios.h>), built into a library that
// links nothing hardware-specific; Config gets a member of that type and
// src/config/config.cpp one line in for_each_section(). Keys of an existing section go
// into its stage's visit_params() (the serial keys of [outputs.*]: serial::visit_params).
// Two stages' keys in one section ([recording]: the recording library's format and the
// daemon's recorder) are one view struct in config.cpp whose visit_params() visits both
// lists, so that unknown keys are checked over the union and each stage validates its own.
// A section that takes something from another (e.g. [capture]'s size from [camera]) gets
// a resolve step in config.cpp's from_table(), before its validate(). The hardware code
// (V4L2, termios) takes the struct and stays out of tvp::config.
//
// Why the loader knows every section's struct rather than keeping a registry that each
// program fills with the readers it links: every program that reads a config file must be
// equally strict about all of it. tvp-replay reads a daemon recording's config.toml,
// `tvpd --check-config` the installed file, tvp-sim a user's file; with a registry, a
// program that did not register [capture] would have to reject the section (and fail on
// every daemon recording) or skip it unread (and pass a typo in it that the daemon then
// rejects on the board). One compile-time list also gives typed members instead of
// type-erased storage, and one list of section names for the "unknown section" message and
// for --set. The cost is a link dependency of tvp::config on each stage's parameter
// library, which is why those libraries must stay free of hardware code.

#include <array>
#include <cstdint>
#include <map>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include <toml++/toml.h>

#include "tvp/config/config_error.hpp"
#include "tvp/core/params.hpp"

namespace tvp::config {

/// "\"abc\"", "50", "true", "a table": a TOML value as the messages show it.
std::string describe(const toml::node& n);

/// Where messages point: the file and the --set overrides applied to it.
struct TomlContext {
  std::string name;      ///< file name used in messages
  std::string base_dir;  ///< folder that relative paths in the file are relative to
  /// "section.key" → the --set text that put it there (such nodes have no source line).
  std::map<std::string, std::string> overridden;

  /// "file:line: [section] key: ", "--set section.key=v: [section] key: ", or without the
  /// line when the node has none.
  std::string where(std::string_view section, std::string_view key, const toml::node* n) const;
};

/// Reads the keys of one section, remembering which it knows so that the rest are errors.
class TomlSection {
 public:
  /// parent: the table holding this section (null: the section is absent, every key keeps
  /// its default); key: its name there; name: as shown in messages ("outputs.nmea" for a
  /// nested table). Throws ConfigError when the entry is not a table.
  TomlSection(const TomlContext& ctx, const toml::table* parent, std::string name, std::string_view key = {});

  // ---- the visitor methods of tvp/core/params.hpp ----
  void number(const char* key, double& value, const Range& allowed);
  template <class T>
  void integer(const char* key, T& value, const IntRange& allowed) {
    value = static_cast<T>(read_integer(key, static_cast<std::int64_t>(value), allowed));
  }
  void boolean(const char* key, bool& value);
  void text(const char* key, std::string& value);
  template <std::size_t N>
  void int_array(const char* key, std::array<int, N>& value, const IntRange& allowed) {
    read_int_array(key, std::span<int>(value), allowed);
  }
  template <class E, std::size_t N>
  void choice(const char* key, E& value, const Choice<E> (&choices)[N]) {
    std::array<std::string_view, N> names{};
    std::size_t current = N;
    for (std::size_t i = 0; i < N; ++i) {
      names[i] = choices[i].name;
      if (choices[i].value == value) current = i;
    }
    value = choices[read_choice(key, names, current)].value;
  }
  /// A key in milliseconds onto a field in nanoseconds (truncated to whole ns).
  void duration_ms(const char* key, std::int64_t& ns, const Range& allowed_ms);
  /// A nested table [name.key]; it is a known key of this one. fn(sub) reads its keys.
  template <class F>
  void section(const char* key, F&& fn) {
    TomlSection s = sub(key);
    fn(s);
    s.finish();
  }

  /// Runs a stage's validation (a callable that throws ParamError) and reports its error
  /// at the key it names, nested keys ("nmea.rate_hz") in their sub-table.
  template <class F>
  void check(F&& validate) const {
    try {
      validate();
    } catch (const ParamError& e) {
      fail_param(e);
    }
  }

  /// The node of a key (null if absent), for messages.
  const toml::node* node(const char* key) const;
  /// A nested section ([name.key]); it is a known key of this one.
  TomlSection sub(const char* key);
  [[noreturn]] void fail(std::string_view key, const toml::node* n, const std::string& what) const;
  [[noreturn]] void fail_param(const ParamError& e) const;
  /// Every key not read is unknown: an error naming the known ones.
  void finish() const;

  const std::string& name() const noexcept { return name_; }
  const TomlContext& context() const noexcept { return ctx_; }

 private:
  /// Records key as known; its node, or null when the file does not set it.
  const toml::node* take(const char* key);
  std::int64_t read_integer(const char* key, std::int64_t current, const IntRange& allowed);
  void read_int_array(const char* key, std::span<int> value, const IntRange& allowed);
  std::size_t read_choice(const char* key, std::span<const std::string_view> names, std::size_t current);

  const TomlContext& ctx_;
  std::string name_;
  const toml::table* tbl_ = nullptr;
  std::vector<std::string> known_;
};

/// Writes one section's keys as TOML ("[name]", then "key = value" per key of the stage's
/// list, nested tables after them). Numbers are written in their shortest form that reads
/// back to the same double.
class TomlWriter {
 public:
  explicit TomlWriter(std::string name) : name_(std::move(name)) {}

  // ---- the visitor methods of tvp/core/params.hpp ----
  void number(const char* key, double value, const Range&);
  template <class T>
  void integer(const char* key, T value, const IntRange&) {
    line(key, std::to_string(static_cast<long long>(value)));
  }
  void boolean(const char* key, bool value) { line(key, value ? "true" : "false"); }
  void text(const char* key, const std::string& value);
  template <std::size_t N>
  void int_array(const char* key, const std::array<int, N>& value, const IntRange&) {
    std::string s = "[";
    for (std::size_t i = 0; i < N; ++i) s += (i == 0 ? "" : ", ") + std::to_string(value[i]);
    line(key, s + "]");
  }
  template <class E, std::size_t N>
  void choice(const char* key, E value, const Choice<E> (&choices)[N]) {
    text(key, std::string(choice_name(choices, value)));
  }
  void duration_ms(const char* key, std::int64_t ns, const Range& allowed_ms);
  template <class F>
  void section(const char* key, F&& fn) {
    TomlWriter sub(nested_name(key));
    fn(sub);
    append_nested(sub);
  }

  /// The section's text, ending in a newline.
  std::string str() const;

 private:
  void line(const char* key, const std::string& value) { body_ += std::string(key) + " = " + value + "\n"; }
  // Out of line: inlined into every section's instantiation, GCC 12 misreads the string
  // concatenations (-Werror=restrict false positive).
  std::string nested_name(const char* key) const;
  void append_nested(const TomlWriter& sub);

  std::string name_;
  std::string body_;
  std::string nested_;
};

}  // namespace tvp::config
