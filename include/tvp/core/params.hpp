#pragma once
// A stage's parameters, described once. Each stage keeps its parameters in a plain struct
// (units in the field names, defaults in the initialisers) and lists them in one function
//
//   template <class V> void visit_params(V& v, SmoothingConfig& c) {
//     v.number("step_h_m", c.step_h_m, above(0.0));
//     v.integer("confirm_frames", c.confirm_frames, IntRange{1, 1000});
//     ...
//   }
//
// with the key (= the field's name in the configuration file), the field and its allowed
// values. That one list serves three visitors: ParamChecker below (the stage's validate()),
// the configuration reader (tvp::config::TomlSection: TOML → fields, with file/line/key in
// its messages) and the writer (tvp::config::TomlWriter: fields → TOML). A range therefore
// exists once, and the configuration cannot accept what the stage rejects.
//
// Visitor methods (every visitor implements all of them):
//   number(key, double&, Range)            boolean(key, bool&)
//   integer(key, T&, IntRange)             text(key, std::string&)
//   int_array(key, std::array<int,N>&, IntRange)
//   choice(key, E&, const Choice<E> (&)[N])        an enum, spelled by its names
//   duration_ms(key, std::int64_t& ns, Range)      a key in ms onto a field in ns
//   section(key, fn)                               a nested table: fn(visitor) for its keys
//
// Pure: no TOML, no I/O.

#include <array>
#include <cstdint>
#include <limits>
#include <stdexcept>
#include <string>
#include <span>
#include <string_view>
#include <vector>

namespace tvp {

/// Allowed interval of a number parameter; text() goes into error messages.
struct Range {
  double lo = -std::numeric_limits<double>::infinity();
  double hi = std::numeric_limits<double>::infinity();
  bool lo_open = false;
  bool hi_open = false;

  /// Finite and inside the interval.
  bool contains(double v) const noexcept;
  /// "a number in [1, 20]", "a number > 0", "a number in (0, 180)", "a number".
  std::string text() const;
};
constexpr Range any_number() noexcept { return Range{}; }
constexpr Range at_least(double lo) noexcept { return Range{lo, std::numeric_limits<double>::infinity(), false, false}; }
constexpr Range above(double lo) noexcept { return Range{lo, std::numeric_limits<double>::infinity(), true, false}; }
constexpr Range between(double lo, double hi) noexcept { return Range{lo, hi, false, false}; }

/// Allowed closed interval of an integer parameter.
struct IntRange {
  std::int64_t lo = 0;
  std::int64_t hi = 0;
  bool contains(std::int64_t v) const noexcept { return v >= lo && v <= hi; }
  /// "an integer in [1, 1000]".
  std::string text() const;
};

/// One spelling of an enum value (the configuration's string).
template <class E>
struct Choice {
  std::string_view name;
  E value;
};

/// The name of an enum value in its choice table ("" if it is not listed).
template <class E, std::size_t N>
constexpr std::string_view choice_name(const Choice<E> (&choices)[N], E value) noexcept {
  for (const auto& c : choices) {
    if (c.value == value) return c.name;
  }
  return {};
}

/// Whether an enum value is in its choice table (its name may be "", e.g. [logging]'s
/// "inherit the general level").
template <class E, std::size_t N>
constexpr bool choice_listed(const Choice<E> (&choices)[N], E value) noexcept {
  for (const auto& c : choices) {
    if (c.value == value) return true;
  }
  return false;
}

/// A number as the messages show it ("0.5", "100", "1e-07").
std::string number_text(double v);

/// "one of "a" "b" "c"".
std::string choices_text(std::span<const std::string_view> names);

/// A parameter that is not allowed. key() names it as the configuration does (a key of
/// the stage's section; "nmea.rate_hz" for a nested one), message() says what was
/// expected and what was given; what() is "key: message". A rule between keys names the
/// others in related() (same table as key()): when the file leaves key() at its default,
/// the configuration points at the first related key the file sets instead.
class ParamError : public std::invalid_argument {
 public:
  ParamError(std::string key, std::string message, std::vector<std::string> related = {});
  const std::string& key() const noexcept { return key_; }
  const std::string& message() const noexcept { return message_; }
  const std::vector<std::string>& related() const noexcept { return related_; }
  /// The same error one section further out: key "prefix.key" (and the related keys).
  ParamError within(std::string_view prefix) const;

 private:
  std::string key_;
  std::string message_;
  std::vector<std::string> related_;
};

/// A visitor that ignores every key: derive from it and define only the methods you need
/// (a method of the derived visitor hides the base's of the same name). section() of the
/// base visits the nested keys with the base; a visitor that needs them defines its own.
struct IgnoreParams {
  template <class... A>
  void number(A&&...) const noexcept {}
  template <class... A>
  void integer(A&&...) const noexcept {}
  template <class... A>
  void boolean(A&&...) const noexcept {}
  template <class... A>
  void text(A&&...) const noexcept {}
  template <class... A>
  void int_array(A&&...) const noexcept {}
  template <class... A>
  void choice(A&&...) const noexcept {}
  template <class... A>
  void duration_ms(A&&...) const noexcept {}
  template <class F>
  void section(const char*, F&& fn) const {
    fn(*this);
  }
};

/// The visitor behind a stage's validate(): throws ParamError for the first parameter
/// outside its allowed values, in the order of the stage's list.
class ParamChecker {
 public:
  void number(const char* key, double v, const Range& allowed) const;
  template <class T>
  void integer(const char* key, T v, const IntRange& allowed) const {
    check_integer(key, static_cast<std::int64_t>(v), allowed);
  }
  void boolean(const char*, bool) const noexcept {}
  void text(const char*, const std::string&) const noexcept {}
  template <std::size_t N>
  void int_array(const char* key, const std::array<int, N>& v, const IntRange& allowed) const {
    for (int x : v) {
      if (!allowed.contains(x)) fail_array(key, N, allowed);
    }
  }
  template <class E, std::size_t N>
  void choice(const char* key, E v, const Choice<E> (&choices)[N]) const {
    if (!choice_listed(choices, v)) fail_choice(key, static_cast<long long>(v));
  }
  void duration_ms(const char* key, std::int64_t ns, const Range& allowed_ms) const;
  template <class F>
  void section(const char* key, F&& fn) const {
    try {
      fn(*this);
    } catch (const ParamError& e) {
      throw e.within(key);
    }
  }

 private:
  void check_integer(const char* key, std::int64_t v, const IntRange& allowed) const;
  [[noreturn]] static void fail_array(const char* key, std::size_t n, const IntRange& allowed);
  [[noreturn]] static void fail_choice(const char* key, long long value);
};

/// Runs the checker over a stage's parameter list (visit_params of that type).
template <class P>
void check_params(const P& params) {
  P copy = params;  // visit_params takes the fields by reference (the reader writes them)
  ParamChecker checker;
  visit_params(checker, copy);
}

}  // namespace tvp
