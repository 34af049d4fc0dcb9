#include "tvp/core/params.hpp"

#include <array>
#include <cmath>
#include <limits>
#include <string>

#include <gtest/gtest.h>

namespace tvp {
namespace {

enum class Mode : std::uint8_t { a, b, c };
inline constexpr Choice<Mode> kModes[] = {{"a", Mode::a}, {"b", Mode::b}};

struct Inner {
  double rate_hz = 5.0;
};
template <class V>
void visit_params(V& v, Inner& p) {
  v.number("rate_hz", p.rate_hz, between(1.0, 20.0));
}

struct Example {
  double step_m = 0.4;
  int frames = 3;
  std::array<int, 3> reach = {1, 3, 9};
  Mode mode = Mode::a;
  std::int64_t window_ns = 10'000'000;
  Inner inner;
};
template <class V>
void visit_params(V& v, Example& p) {
  v.number("step_m", p.step_m, above(0.0));
  v.integer("frames", p.frames, IntRange{1, 1000});
  v.int_array("reach", p.reach, IntRange{1, 64});
  v.choice("mode", p.mode, kModes);
  v.duration_ms("window_ms", p.window_ns, above(0.0));
  v.section("inner", [&](auto& s) { visit_params(s, p.inner); });
}

std::string key_of(const Example& e) {
  try {
    check_params(e);
  } catch (const ParamError& err) {
    return err.key() + " | " + err.message();
  }
  return "(ok)";
}

TEST(Range, TextAndBounds) {
  EXPECT_EQ(above(0.0).text(), "a number > 0");
  EXPECT_EQ(at_least(4.0).text(), "a number >= 4");
  EXPECT_EQ(between(-90.0, 90.0).text(), "a number in [-90, 90]");
  EXPECT_EQ((Range{0.05, 0.95, true, true}).text(), "a number in (0.05, 0.95)");
  EXPECT_EQ(any_number().text(), "a number");
  EXPECT_EQ((IntRange{2, 64}).text(), "an integer in [2, 64]");
  EXPECT_TRUE(above(0.0).contains(1e-300));
  EXPECT_FALSE(above(0.0).contains(0.0));
  EXPECT_TRUE((Range{0.0, 1.0, false, true}).contains(0.0));
  EXPECT_FALSE((Range{0.0, 1.0, false, true}).contains(1.0));
  EXPECT_FALSE(any_number().contains(std::numeric_limits<double>::quiet_NaN()));
  EXPECT_FALSE(any_number().contains(std::numeric_limits<double>::infinity()));
}

TEST(ParamChecker, NamesTheFirstParameterOutOfRange) {
  Example e;
  EXPECT_EQ(key_of(e), "(ok)");
  e.step_m = 0.0;
  EXPECT_EQ(key_of(e), "step_m | expected a number > 0, got 0");
  e = {};
  e.frames = 1001;
  EXPECT_EQ(key_of(e), "frames | expected an integer in [1, 1000], got 1001");
  e = {};
  e.reach[2] = 65;
  EXPECT_EQ(key_of(e), "reach | expected an array of 3 integers in [1, 64]");
  e = {};
  e.mode = Mode::c;  // not spelled in the table: no configuration could say it
  EXPECT_EQ(key_of(e), "mode | value 2 is not one of the listed choices");
  e = {};
  e.window_ns = 0;
  EXPECT_EQ(key_of(e), "window_ms | expected a number > 0, got 0");
  e = {};
  e.inner.rate_hz = 50.0;
  EXPECT_EQ(key_of(e), "inner.rate_hz | expected a number in [1, 20], got 50");
}

TEST(ParamError, WhatNamesTheKeyAndWithinNests) {
  const ParamError e("rate_hz", "expected a number in [1, 20], got 50");
  EXPECT_STREQ(e.what(), "rate_hz: expected a number in [1, 20], got 50");
  const ParamError n = e.within("nmea");
  EXPECT_EQ(n.key(), "nmea.rate_hz");
  EXPECT_EQ(n.message(), e.message());
  EXPECT_EQ(choice_name(kModes, Mode::b), "b");
  EXPECT_EQ(choice_name(kModes, Mode::c), "");
}

}  // namespace
}  // namespace tvp
