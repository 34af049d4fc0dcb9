#include "tvp/config/toml_section.hpp"

#include <charconv>
#include <cstdio>
#include <sstream>

namespace tvp::config {
namespace {

constexpr double kNsPerMs = 1e6;

}  // namespace

std::string describe(const toml::node& n) {
  if (auto s = n.as_string()) return "\"" + s->get() + "\"";
  if (n.is_table()) return "a table";
  if (n.is_array()) return "an array";
  std::ostringstream os;
  n.visit([&os](auto&& v) {
    if constexpr (toml::is_value<decltype(v)>) os << v.get();
  });
  if (n.is_boolean()) return n.as_boolean()->get() ? "true" : "false";
  return os.str();
}

std::string TomlContext::where(std::string_view section, std::string_view key, const toml::node* n) const {
  std::ostringstream os;
  auto it = overridden.find(std::string(section) + "." + std::string(key));
  if (it != overridden.end()) {
    os << "--set " << it->second << ": ";
  } else if (n != nullptr && n->source().begin.line > 0) {
    os << name << ":" << n->source().begin.line << ": ";
  } else {
    os << name << ": ";
  }
  os << "[" << section << "]";
  if (!key.empty()) os << " " << key;
  os << ": ";
  return os.str();
}

TomlSection::TomlSection(const TomlContext& ctx, const toml::table* parent, std::string name, std::string_view key)
    : ctx_(ctx), name_(std::move(name)) {
  if (parent == nullptr) return;
  const toml::node* n = parent->get(key.empty() ? std::string_view(name_) : key);
  if (n == nullptr) return;
  tbl_ = n->as_table();
  if (tbl_ == nullptr) {
    throw ConfigError(ctx_.where(name_, "", n) + "expected a table (section), got " + describe(*n));
  }
}

void TomlSection::number(const char* key, double& value, const Range& allowed) {
  const toml::node* n = take(key);
  if (n == nullptr) return;
  double v = 0.0;
  if (auto i = n->as_integer()) {
    v = static_cast<double>(i->get());
  } else if (auto f = n->as_floating_point()) {
    v = f->get();
  } else {
    fail(key, n, "expected " + allowed.text() + ", got " + describe(*n));
  }
  if (!allowed.contains(v)) fail(key, n, "expected " + allowed.text() + ", got " + describe(*n));
  value = v;
}

std::int64_t TomlSection::read_integer(const char* key, std::int64_t current, const IntRange& allowed) {
  const toml::node* n = take(key);
  if (n == nullptr) return current;
  auto i = n->as_integer();
  if (i == nullptr || !allowed.contains(i->get())) fail(key, n, "expected " + allowed.text() + ", got " + describe(*n));
  return i->get();
}

void TomlSection::boolean(const char* key, bool& value) {
  const toml::node* n = take(key);
  if (n == nullptr) return;
  auto b = n->as_boolean();
  if (b == nullptr) fail(key, n, "expected true or false, got " + describe(*n));
  value = b->get();
}

void TomlSection::text(const char* key, std::string& value) {
  const toml::node* n = take(key);
  if (n == nullptr) return;
  auto s = n->as_string();
  if (s == nullptr) fail(key, n, "expected a string, got " + describe(*n));
  value = s->get();
}

std::size_t TomlSection::read_choice(const char* key, std::span<const std::string_view> names, std::size_t current) {
  const toml::node* n = take(key);
  if (n == nullptr) return current;
  const std::string expect = "expected " + choices_text(names);
  auto s = n->as_string();
  if (s == nullptr) fail(key, n, expect + ", got " + describe(*n));
  for (std::size_t i = 0; i < names.size(); ++i) {
    if (names[i] == s->get()) return i;
  }
  fail(key, n, expect + ", got " + describe(*n));
}

void TomlSection::read_int_array(const char* key, std::span<int> value, const IntRange& allowed) {
  const toml::node* n = take(key);
  if (n == nullptr) return;
  std::ostringstream expect;
  expect << "expected an array of " << value.size() << " integers in [" << allowed.lo << ", " << allowed.hi << "]";
  const toml::array* a = n->as_array();
  if (a == nullptr || a->size() != value.size()) fail(key, n, expect.str() + ", got " + describe(*n));
  std::vector<int> out(value.size());
  for (std::size_t i = 0; i < value.size(); ++i) {
    auto v = a->get(i)->as_integer();
    if (v == nullptr || !allowed.contains(v->get())) fail(key, n, expect.str() + ", got " + describe(*n));
    out[i] = static_cast<int>(v->get());
  }
  std::copy(out.begin(), out.end(), value.begin());
}

void TomlSection::duration_ms(const char* key, std::int64_t& ns, const Range& allowed_ms) {
  if (node(key) == nullptr) {
    (void)take(key);
    return;
  }
  double ms = static_cast<double>(ns) / kNsPerMs;
  number(key, ms, allowed_ms);
  ns = static_cast<std::int64_t>(ms * kNsPerMs);
}

const toml::node* TomlSection::node(const char* key) const { return tbl_ == nullptr ? nullptr : tbl_->get(key); }

const toml::node* TomlSection::take(const char* key) {
  known_.emplace_back(key);
  return node(key);
}

TomlSection TomlSection::sub(const char* key) {
  known_.emplace_back(key);
  return TomlSection(ctx_, tbl_, name_ + "." + key, key);
}

void TomlSection::fail(std::string_view key, const toml::node* n, const std::string& what) const {
  throw ConfigError(ctx_.where(name_, key, n) + what);
}

void TomlSection::fail_param(const ParamError& e) const {
  // "nmea.rate_hz": the key rate_hz of the nested table [name.nmea].
  std::string section = name_;
  const toml::table* tbl = tbl_;
  std::string_view key = e.key();
  for (auto dot = key.find('.'); dot != std::string_view::npos; dot = key.find('.')) {
    const std::string part(key.substr(0, dot));
    section += "." + part;
    const toml::node* n = tbl == nullptr ? nullptr : tbl->get(part);
    tbl = n == nullptr ? nullptr : n->as_table();
    key = key.substr(dot + 1);
  }
  const toml::node* n = tbl == nullptr || key.empty() ? nullptr : tbl->get(key);
  // A rule between keys may name one the file leaves at its default: point at a related
  // key the file sets (same table), else at the section.
  std::string shown(key);
  if (n == nullptr && tbl != nullptr) {
    for (const std::string& r : e.related()) {
      const std::string_view rk = std::string_view(r).substr(r.rfind('.') == std::string::npos ? 0 : r.rfind('.') + 1);
      if (const toml::node* rn = tbl->get(rk)) {
        n = rn;
        shown = rk;
        break;
      }
    }
  }
  if (n == nullptr) n = tbl;
  throw ConfigError(ctx_.where(section, shown, n) + e.message());
}

void TomlSection::finish() const {
  if (tbl_ == nullptr) return;
  for (auto&& [k, v] : *tbl_) {
    bool known = false;
    for (const auto& kn : known_) known = known || kn == k.str();
    if (!known) {
      std::string list;
      for (const auto& kn : known_) list += (list.empty() ? "" : ", ") + kn;
      fail(k.str(), &v, "unknown key (known keys: " + list + ")");
    }
  }
}

void TomlWriter::number(const char* key, double value, const Range&) {
  char buf[64];
  const auto r = std::to_chars(buf, buf + sizeof buf, value);
  std::string s(buf, r.ptr);
  // A TOML float needs a fraction or an exponent ("70" would read back as an integer).
  if (s.find_first_of(".en") == std::string::npos) s += ".0";
  line(key, s);
}

void TomlWriter::text(const char* key, const std::string& value) {
  std::string s = "\"";
  for (const char ch : value) {
    switch (ch) {
      case '"': s += "\\\""; break;
      case '\\': s += "\\\\"; break;
      case '\n': s += "\\n"; break;
      case '\t': s += "\\t"; break;
      default:
        if (static_cast<unsigned char>(ch) < 0x20) {
          char esc[8];
          std::snprintf(esc, sizeof esc, "\\u%04x", static_cast<unsigned>(ch));
          s += esc;
        } else {
          s += ch;
        }
    }
  }
  line(key, s + "\"");
}

void TomlWriter::duration_ms(const char* key, std::int64_t ns, const Range& allowed_ms) {
  number(key, static_cast<double>(ns) / kNsPerMs, allowed_ms);
}

std::string TomlWriter::str() const { return "[" + name_ + "]\n" + body_ + nested_; }

std::string TomlWriter::nested_name(const char* key) const { return name_ + "." + key; }

void TomlWriter::append_nested(const TomlWriter& sub) {
  nested_ += "\n";
  nested_ += sub.str();
}

}  // namespace tvp::config
