#include "tvp/core/params.hpp"

#include <cmath>
#include <sstream>

namespace tvp {

std::string number_text(double v) {
  std::ostringstream os;
  os << v;
  return os.str();
}

bool Range::contains(double v) const noexcept {
  if (!std::isfinite(v)) return false;
  if (lo_open ? !(v > lo) : !(v >= lo)) return false;
  if (hi_open ? !(v < hi) : !(v <= hi)) return false;
  return true;
}

std::string Range::text() const {
  std::ostringstream os;
  os << "a number";
  const bool has_lo = std::isfinite(lo), has_hi = std::isfinite(hi);
  if (has_lo && has_hi) {
    os << " in " << (lo_open ? "(" : "[") << lo << ", " << hi << (hi_open ? ")" : "]");
  } else if (has_lo) {
    os << (lo_open ? " > " : " >= ") << lo;
  } else if (has_hi) {
    os << (hi_open ? " < " : " <= ") << hi;
  }
  return os.str();
}

std::string IntRange::text() const {
  std::ostringstream os;
  os << "an integer in [" << lo << ", " << hi << "]";
  return os.str();
}

std::string choices_text(std::span<const std::string_view> names) {
  std::string s = "one of";
  for (const auto& n : names) s += " \"" + std::string(n) + "\"";
  return s;
}

ParamError::ParamError(std::string key, std::string message, std::vector<std::string> related)
    : std::invalid_argument(key + ": " + message),
      key_(std::move(key)),
      message_(std::move(message)),
      related_(std::move(related)) {}

ParamError ParamError::within(std::string_view prefix) const {
  std::vector<std::string> related;
  related.reserve(related_.size());
  for (const std::string& r : related_) related.push_back(std::string(prefix) + "." + r);
  return ParamError(std::string(prefix) + "." + key_, message_, std::move(related));
}

void ParamChecker::number(const char* key, double v, const Range& allowed) const {
  if (!allowed.contains(v)) throw ParamError(key, "expected " + allowed.text() + ", got " + number_text(v));
}

void ParamChecker::check_integer(const char* key, std::int64_t v, const IntRange& allowed) const {
  if (!allowed.contains(v)) throw ParamError(key, "expected " + allowed.text() + ", got " + std::to_string(v));
}

void ParamChecker::duration_ms(const char* key, std::int64_t ns, const Range& allowed_ms) const {
  constexpr double kNsPerMs = 1e6;
  number(key, static_cast<double>(ns) / kNsPerMs, allowed_ms);
}

void ParamChecker::fail_array(const char* key, std::size_t n, const IntRange& allowed) {
  std::ostringstream os;
  os << "expected an array of " << n << " integers in [" << allowed.lo << ", " << allowed.hi << "]";
  throw ParamError(key, os.str());
}

void ParamChecker::fail_choice(const char* key, long long value) {
  throw ParamError(key, "value " + std::to_string(value) + " is not one of the listed choices");
}

}  // namespace tvp
