#include "tvp/config/config.hpp"

#include <filesystem>
#include <fstream>
#include <sstream>
#include <algorithm>
#include <string_view>
#include <type_traits>

#include <toml++/toml.h>

#include "tvp/config/toml_section.hpp"

namespace tvp::config {
namespace {

/// [recording] is one section holding two stages' keys: the format the frames are written
/// in (recording::visit_params, the recording library's) and the daemon recorder's
/// (daemon::visit_params: enabled, directory, split, free space, queue). This view onto both
/// is read, checked for unknown keys over the union, validated and written like any other
/// section, so that neither stage knows the other's keys.
struct RecordingSection {
  recording::RecordingParams& format;
  daemon::RecorderParams& recorder;
};
template <class V>
void visit_params(V& v, RecordingSection& s) {
  recording::visit_params(v, s.format);
  daemon::visit_params(v, s.recorder);
}
void validate(const RecordingSection& s) {
  recording::validate(s.format);
  daemon::validate(s.recorder);
}

/// Every section of a configuration in file order, with the stage struct it maps onto: the
/// one list behind reading, the "unknown section" message and --set. A new section is one
/// line here and a member of Config (see toml_section.hpp).
template <class F>
void for_each_section(Config& cfg, F&& f) {
  f("camera", cfg.camera);
  f("mount", cfg.mount);
  f("target", cfg.target);
  f("survey", cfg.survey);
  f("detector", cfg.detector);
  f("telemetry", cfg.telemetry);
  f("height", cfg.height);
  f("smoothing", cfg.smoothing);
  f("uncertainty", cfg.uncertainty);
  f("outputs", cfg.outputs);
  f("capture", cfg.capture);
  f("daemon", cfg.daemon);
  f("logging", cfg.logging);
  RecordingSection recording{cfg.recording, cfg.recorder};
  f("recording", recording);
}

/// A visitor that only collects the nested sections' names ("outputs.nmea").
struct NestedSections : IgnoreParams {
  NestedSections(std::string p, std::vector<std::string>* n) : prefix(std::move(p)), names(n) {}
  std::string prefix;
  std::vector<std::string>* names = nullptr;
  template <class F>
  void section(const char* key, F&& fn) {
    NestedSections sub{prefix + "." + key, names};
    names->push_back(sub.prefix);
    fn(sub);
  }
};

/// The top-level section names, or (nested = true) every section a --set may name.
std::vector<std::string> section_names(bool nested) {
  Config cfg;
  std::vector<std::string> names;
  for_each_section(cfg, [&](const char* name, auto& params) {
    names.emplace_back(name);
    if (nested) {
      NestedSections v{name, &names};
      visit_params(v, params);
    }
  });
  return names;
}

std::string joined(const std::vector<std::string>& names) {
  std::string list;
  for (const auto& n : names) list += (list.empty() ? "" : ", ") + n;
  return list;
}

/// [capture]: the frame size 0 x 0 is [camera]'s, any other must agree with it (the
/// pipeline's camera model is for one image size); a relative file-source device is
/// relative to the configuration's folder. Before the stage's validate(), which then sees
/// the size the frames will have.
void resolve_capture(const TomlContext& ctx, const TomlSection& s, const geometry::Intrinsics& camera,
                     capture::CaptureParams& c) {
  if (c.width_px == 0 && c.height_px == 0) {
    c.width_px = camera.width_px;
    c.height_px = camera.height_px;
  } else if (c.width_px != camera.width_px || c.height_px != camera.height_px) {
    const char* key = c.width_px != camera.width_px ? "width_px" : "height_px";
    s.fail(key, s.node(key),
           std::to_string(c.width_px) + "x" + std::to_string(c.height_px) + " disagrees with [camera] " +
               std::to_string(camera.width_px) + "x" + std::to_string(camera.height_px) +
               " (set both, or leave [capture] width_px/height_px at 0)");
  }
  if (c.source == capture::SourceKind::file && !c.device.empty()) {
    const std::filesystem::path p(c.device);
    if (p.is_relative() && !ctx.base_dir.empty()) c.device = (std::filesystem::path(ctx.base_dir) / p).string();
  }
}

/// [recording] directory: relative to the configuration's folder (like every path in it).
void resolve_recorder(const TomlContext& ctx, daemon::RecorderParams& r) {
  const std::filesystem::path p(r.directory);
  if (!r.directory.empty() && p.is_relative() && !ctx.base_dir.empty()) {
    r.directory = (std::filesystem::path(ctx.base_dir) / p).string();
  }
}

/// One section onto its stage's struct: the stage's keys, then nothing else, then what
/// the section takes from the others (resolve), then the stage's own validate() (whose
/// message gets the file, line and key).
template <class P, class Resolve>
void read_section(const TomlContext& ctx, const toml::table& root, const char* name, P& params, Resolve&& resolve) {
  TomlSection s(ctx, &root, name);
  visit_params(s, params);
  s.finish();
  resolve(s);
  s.check([&] { validate(params); });
}

/// [camera] names a calibration file relative to the configuration's folder, or gives the
/// field of view: the intrinsics either way.
void resolve_camera(const TomlContext& ctx, const toml::table& root, geometry::CameraConfig& c) {
  TomlSection s(ctx, &root, "camera");
  c.resolved_calibration_path.clear();
  if (!c.calibration_file.empty()) {
    std::filesystem::path p(c.calibration_file);
    if (p.is_relative() && !ctx.base_dir.empty()) p = std::filesystem::path(ctx.base_dir) / p;
    c.resolved_calibration_path = p.string();
  }
  try {
    c.intrinsics = geometry::CameraModel::from_config(c, c.resolved_calibration_path).intrinsics();
  } catch (const std::exception& e) {
    if (!c.calibration_file.empty()) s.fail("calibration_file", s.node("calibration_file"), e.what());
    s.fail("", nullptr, e.what());
  }
}

void apply_overrides(TomlContext& ctx, toml::table& root, const std::vector<Override>& overrides) {
  for (const Override& o : overrides) {
    const std::string text = o.section + "." + o.key + "=" + o.value;
    const std::vector<std::string> sections = section_names(true);
    if (std::find(sections.begin(), sections.end(), o.section) == sections.end()) {
      throw ConfigError("--set " + text + ": unknown section [" + o.section + "] (known: " + joined(sections) + ")");
    }
    // Walk (and create) the tables of a dotted section name.
    toml::table* tbl = &root;
    std::string_view rest = o.section;
    while (!rest.empty()) {
      const auto dot = rest.find('.');
      const std::string part(rest.substr(0, dot));
      rest = dot == std::string_view::npos ? std::string_view{} : rest.substr(dot + 1);
      if (tbl->get(part) == nullptr) tbl->insert_or_assign(part, toml::table{});
      tbl = tbl->get(part)->as_table();
      if (tbl == nullptr) throw ConfigError("--set " + text + ": [" + o.section + "] is not a table in " + ctx.name);
    }
    // The value is TOML; a bare word that is not TOML (yaw_source=vision) is a string.
    toml::table parsed;
    try {
      parsed = toml::parse("v = " + o.value);
    } catch (const toml::parse_error&) {
      parsed = toml::table{};
      parsed.insert_or_assign("v", o.value);
    }
    tbl->insert_or_assign(o.key, std::move(*parsed.get("v")));
    ctx.overridden[o.section + "." + o.key] = text;
  }
}

Config from_table(TomlContext& ctx, toml::table& root, const std::vector<Override>& overrides) {
  apply_overrides(ctx, root, overrides);
  const std::vector<std::string> sections = section_names(false);
  for (auto&& [k, v] : root) {
    if (std::find(sections.begin(), sections.end(), k.str()) == sections.end()) {
      std::ostringstream os;
      os << ctx.name << ":" << v.source().begin.line << ": unknown section or key \"" << k.str()
         << "\" (known sections: " << joined(sections) << ")";
      throw ConfigError(os.str());
    }
  }
  Config cfg = defaults();
  cfg.path = ctx.name;
  // [capture] width_px/height_px: 0 (the key's default) = [camera]'s, filled in when read.
  cfg.capture.width_px = 0;
  cfg.capture.height_px = 0;
  for_each_section(cfg, [&](const char* name, auto& params) {
    using P = std::decay_t<decltype(params)>;
    read_section(ctx, root, name, params, [&](const TomlSection& s) {
      if constexpr (std::is_same_v<P, capture::CaptureParams>) resolve_capture(ctx, s, cfg.camera.intrinsics, params);
      if constexpr (std::is_same_v<P, RecordingSection>) resolve_recorder(ctx, params.recorder);
    });
    if constexpr (std::is_same_v<P, geometry::CameraConfig>) {
      resolve_camera(ctx, root, params);
    }
  });
  // eq. 6 compares sizes with heights through the focal length: the camera's, not a key.
  cfg.detector.fx_px = cfg.camera.intrinsics.fx_px;
  return cfg;
}

Config parse_text(const std::string& text, const std::string& name, const std::string& base_dir,
                  const std::vector<Override>& overrides) {
  TomlContext ctx{name, base_dir, {}};
  toml::table root;
  try {
    root = toml::parse(text, name);
  } catch (const toml::parse_error& e) {
    std::ostringstream os;
    os << name << ":" << e.source().begin.line << ": TOML syntax error: " << e.description();
    throw ConfigError(os.str());
  }
  return from_table(ctx, root, overrides);
}

}  // namespace

Override Override::parse(const std::string& text) {
  const auto eq = text.find('=');
  // The key is after the last dot before '=' (sections may be nested: outputs.nmea.rate_hz).
  const auto dot = eq == std::string::npos ? std::string::npos : text.rfind('.', eq);
  if (eq == std::string::npos || dot == std::string::npos || dot > eq || dot == 0 || dot + 1 == eq) {
    throw ConfigError("--set " + text + ": expected section.key=value (e.g. smoothing.step_h_m=0.2)");
  }
  auto trim = [](std::string s) {
    const auto b = s.find_first_not_of(" \t");
    const auto e = s.find_last_not_of(" \t");
    return b == std::string::npos ? std::string() : s.substr(b, e - b + 1);
  };
  Override o;
  o.section = trim(text.substr(0, dot));
  o.key = trim(text.substr(dot + 1, eq - dot - 1));
  o.value = trim(text.substr(eq + 1));
  if (o.value.empty()) throw ConfigError("--set " + text + ": empty value");
  return o;
}

Config defaults() {
  Config cfg;
  cfg.camera.intrinsics = geometry::CameraModel::from_config(cfg.camera, "").intrinsics();
  cfg.detector.fx_px = cfg.camera.intrinsics.fx_px;
  cfg.capture.width_px = cfg.camera.width_px;
  cfg.capture.height_px = cfg.camera.height_px;
  return cfg;
}

std::vector<std::string> section_names() { return section_names(false); }

std::string to_toml(const Config& cfg, const std::vector<std::string>& sections) {
  const std::vector<std::string> known = section_names(false);
  Config copy = cfg;  // the key lists take the fields by reference
  std::string out;
  for (const std::string& wanted : sections) {
    if (std::find(known.begin(), known.end(), wanted) == known.end()) {
      throw ConfigError("to_toml: unknown section [" + wanted + "] (known sections: " + joined(known) + ")");
    }
    for_each_section(copy, [&](const char* name, auto& params) {
      if (wanted != name) return;
      TomlWriter w(name);
      visit_params(w, params);
      if (!out.empty()) out += "\n";
      out += w.str();
    });
  }
  return out;
}

Config load_string(const std::string& text, const std::string& name, const std::string& base_dir,
                   const std::vector<Override>& overrides) {
  return parse_text(text, name, base_dir, overrides);
}

Config load_file(const std::string& path, const std::vector<Override>& overrides) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw ConfigError(path + ": cannot open the configuration file");
  std::ostringstream ss;
  ss << in.rdbuf();
  const std::string base = std::filesystem::path(path).parent_path().string();
  Config cfg = parse_text(ss.str(), path, base, overrides);
  cfg.path = path;
  return cfg;
}

}  // namespace tvp::config
