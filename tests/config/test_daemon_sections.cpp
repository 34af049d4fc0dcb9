// [daemon], [logging], [recording] and the effective configuration (tvpd --check-config, a
// recording's config.toml).
#include <fstream>
#include <sstream>

#include <gtest/gtest.h>
#include <toml++/toml.h>

#include "tvp/config/config.hpp"

namespace tvp::config {
namespace {

std::string error_of(const std::string& text, const std::vector<Override>& overrides = {}) {
  try {
    (void)load_string(text, "t.toml", "/base", overrides);
  } catch (const ConfigError& e) {
    return e.what();
  }
  return "(no error)";
}

std::string shipped_text() {
  std::ifstream in(TVP_SOURCE_DIR "/config/tvpd.toml");
  std::ostringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

TEST(DaemonSections, ShippedFileDocumentsTheDefaults) {
  const Config c = load_file(TVP_SOURCE_DIR "/config/tvpd.toml");
  const daemon::DaemonParams d;
  EXPECT_DOUBLE_EQ(c.daemon.ready_timeout_s, d.ready_timeout_s);
  EXPECT_DOUBLE_EQ(c.daemon.telemetry_wait_ms, d.telemetry_wait_ms);
  EXPECT_DOUBLE_EQ(c.daemon.target_lost_s, d.target_lost_s);
  EXPECT_DOUBLE_EQ(c.daemon.telemetry_stale_ms, d.telemetry_stale_ms);
  EXPECT_EQ(c.daemon.statustext, d.statustext);
  EXPECT_EQ(c.daemon.file_clock, d.file_clock);
  const daemon::LoggingParams l;
  EXPECT_EQ(c.logging.level, l.level);
  for (std::size_t i = 0; i < l.category.size(); ++i) EXPECT_EQ(c.logging.category[i], l.category[i]) << i;
  const daemon::RecorderParams r;
  EXPECT_EQ(c.recorder.enabled, r.enabled);
  EXPECT_EQ(c.recorder.directory, r.directory);
  EXPECT_DOUBLE_EQ(c.recorder.split_mb, r.split_mb);
  EXPECT_DOUBLE_EQ(c.recorder.min_free_mb, r.min_free_mb);
  EXPECT_EQ(c.recorder.queue_frames, r.queue_frames);
}

TEST(DaemonSections, ErrorsNameFileLineAndKey) {
  EXPECT_EQ(error_of("[daemon]\ntelemetry_wait_ms = 5000\n"),
            "t.toml:2: [daemon] telemetry_wait_ms: expected a number in [0, 1000], got 5000");
  EXPECT_EQ(error_of("[daemon]\nfile_clock = \"gps\"\n"),
            "t.toml:2: [daemon] file_clock: expected one of \"start\" \"fc\", got \"gps\"");
  EXPECT_EQ(error_of("[logging]\n\nfc = \"loud\"\n"),
            "t.toml:3: [logging] fc: expected one of \"\" \"debug\" \"info\" \"notice\" \"warning\" \"error\", got \"loud\"");
  EXPECT_EQ(error_of("[recording]\nenabled = true\ndirectory = \"\"\n"),
            "t.toml:3: [recording] directory: must name a directory when enabled = true");
  EXPECT_EQ(error_of("[recording]\nqueue_frames = 0\n"),
            "t.toml:2: [recording] queue_frames: expected an integer in [1, 64], got 0");
  EXPECT_EQ(error_of("", {Override::parse("recording.split_mb=0")}),
            "--set recording.split_mb=0: [recording] split_mb: expected a number in [1, 1e+06], got 0");
  EXPECT_NE(error_of("[recording]\nsize_mb = 1\n").find("t.toml:2: [recording] size_mb: unknown key"), std::string::npos);
}

TEST(DaemonSections, LevelsPerCategoryAndRelativeDirectory) {
  const Config c = load_string("[logging]\nlevel = \"warning\"\nfc = \"debug\"\n[recording]\ndirectory = \"rec\"\n",
                               "t.toml", "/etc/tvp", {Override::parse("daemon.file_clock=fc")});
  EXPECT_EQ(c.logging.level_of(daemon::LogCategory::fc), daemon::LogLevel::debug);
  EXPECT_EQ(c.logging.level_of(daemon::LogCategory::capture), daemon::LogLevel::warning);
  EXPECT_EQ(c.logging.level_of(daemon::LogCategory::daemon), daemon::LogLevel::warning);
  EXPECT_EQ(c.recorder.directory, "/etc/tvp/rec");
  EXPECT_EQ(c.daemon.file_clock, daemon::FileClock::fc);
}

// The effective configuration (to_toml of every section: tvpd --check-config, a
// recording's config.toml) holds every documented section and key, with the file's and the
// overrides' values in place, and loads back to the same configuration.
TEST(EffectiveToml, EveryKeyWithTheFilesValuesAndLoadsBackTheSame) {
  const std::string text =
      "[smoothing]\nstep_h_m = 0.123456789012345\n[outputs.nmea]\nrate_hz = 10\n[detector]\nreach_tiles = [2, 4, 8]\n";
  const std::vector<Override> sets = {Override::parse("recording.enabled=true"), Override::parse("camera.k1=-0.1"),
                                      Override::parse("logging.fc=debug")};
  const Config a = load_string(text, "t.toml", "/base", sets);
  const std::string eff = to_toml(a, section_names());
  const toml::table e = toml::parse(eff);
  const toml::table d = toml::parse(shipped_text());
  // Every section and key of the documented file is there.
  for (auto&& [sec, node] : d) {
    ASSERT_TRUE(e.get(sec.str()) && e.get(sec.str())->is_table()) << sec.str();
    const toml::table& et = *e.get(sec.str())->as_table();
    for (auto&& [k, v] : *node.as_table()) {
      if (v.is_table()) {
        for (auto&& [k2, v2] : *v.as_table()) EXPECT_TRUE(et.get(k.str())->as_table()->get(k2.str())) << k2.str();
      } else {
        EXPECT_TRUE(et.get(k.str())) << "[" << sec.str() << "] " << k.str();
      }
    }
  }
  EXPECT_EQ(e["smoothing"]["step_h_m"].value<double>(), 0.123456789012345);
  EXPECT_EQ(e["outputs"]["nmea"]["rate_hz"].value<double>(), 10.0);
  EXPECT_EQ(e["recording"]["enabled"].value<bool>(), true);
  EXPECT_EQ(e["camera"]["k1"].value<double>(), -0.1);
  EXPECT_EQ(e["logging"]["fc"].value<std::string>(), "debug");
  EXPECT_EQ(e["logging"]["capture"].value<std::string>(), "") << "a category without its own level inherits";
  EXPECT_EQ(e["smoothing"]["step_v_m"].value<double>(), 0.4) << "a default fills what the file leaves out";

  const Config b = load_string(eff, "effective", "/base");
  EXPECT_EQ(b.smoothing.step_h_m, a.smoothing.step_h_m);
  EXPECT_EQ(b.outputs.nmea_config.rate_hz, a.outputs.nmea_config.rate_hz);
  EXPECT_EQ(b.detector.reach_tiles, a.detector.reach_tiles);
  EXPECT_EQ(b.camera.intrinsics.distortion.k1, a.camera.intrinsics.distortion.k1);
  EXPECT_EQ(b.recorder.enabled, a.recorder.enabled);
  EXPECT_EQ(b.logging.level_of(daemon::LogCategory::fc), daemon::LogLevel::debug);
  // Loading the effective text again changes nothing: it is a fixed point.
  EXPECT_EQ(to_toml(b, section_names()), eff);
  EXPECT_EQ(to_toml(load_string(eff, "t.toml", "/base", sets), section_names()), eff);
}

TEST(EffectiveToml, AFileThatDoesNotLoadIsAnErrorNamingItsOwnLine) {
  EXPECT_EQ(error_of("[smoothing]\n\nstep_h_m = -1\n"), "t.toml:3: [smoothing] step_h_m: expected a number > 0, got -1");
}

// The shipped file documents the defaults: it loads to exactly what the stages' own
// initialisers give, key by key (the built-in configuration of tvpd --check-config).
TEST(EffectiveToml, TheShippedFileIsTheDefaults) {
  const std::vector<std::string> all = section_names();
  const std::string shipped = shipped_text();
  for (const std::string& name : all) EXPECT_NE(shipped.find("\n[" + name + "]\n"), std::string::npos) << name;
  EXPECT_EQ(to_toml(load_file(TVP_SOURCE_DIR "/config/tvpd.toml"), all), to_toml(defaults(), all));
}

}  // namespace
}  // namespace tvp::config
