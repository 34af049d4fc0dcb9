#include "report.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <map>
#include <sstream>

#include "plot.hpp"

namespace tvp::replay {
namespace {

using nlohmann::json;

json stats_json(const pipeline::ErrorStats& s) {
  return json{{"count", s.count}, {"rms", s.rms}, {"mean", s.mean}, {"p50", s.p50}, {"p95", s.p95}, {"max", s.max}};
}

json timing_json(const std::vector<FrameFacts>& facts, double FrameFacts::*field) {
  std::vector<double> v;
  v.reserve(facts.size());
  for (const FrameFacts& f : facts) v.push_back(f.*field);
  const pipeline::ErrorStats s = pipeline::error_stats(std::move(v));
  return json{{"mean", s.mean}, {"p50", s.p50}, {"p95", s.p95}, {"max", s.max}};
}

/// Invisible episodes (the target's centre outside the image): how long a valid fix was
/// still given after the target left, and how many frames after its return the first
/// fresh fix came, counted from the first frame showing the whole target again (the
/// detector looks for whole targets; while it is cut by the border it cannot be found).
json visibility_json(const std::vector<Fix>& fixes, const Visibility& vis, double hold_s) {
  json episodes = json::array();
  std::size_t visible_frames = 0, valid_visible = 0, valid_invisible_beyond_hold = 0;
  auto index_at = [&](std::int64_t t) -> std::optional<std::size_t> {
    auto it = std::lower_bound(vis.t_ns.begin(), vis.t_ns.end(), t);
    if (it == vis.t_ns.end() || *it != t) return std::nullopt;
    return static_cast<std::size_t>(it - vis.t_ns.begin());
  };
  bool in_gap = false;
  std::int64_t gap_start = 0;
  double max_valid_after_s = 0.0;
  int frames_since_return = -1;
  json current;
  int partial_frames = 0;
  for (const Fix& f : fixes) {
    const auto idx = index_at(f.t_ns);
    if (!idx) continue;
    const bool v = vis.visible[*idx];
    const bool whole = vis.fully_visible[*idx];
    if (v) {
      ++visible_frames;
      if (f.valid) ++valid_visible;
      if (in_gap) {
        in_gap = false;
        frames_since_return = 0;
        partial_frames = 0;
        current = json{{"start_s", gap_start * 1e-9}, {"end_s", f.t_ns * 1e-9},
                       {"duration_s", (f.t_ns - gap_start) * 1e-9}, {"valid_after_loss_max_s", max_valid_after_s}};
      }
      if (frames_since_return >= 0 && !whole && frames_since_return == 0) ++partial_frames;
      if (frames_since_return >= 0 && (whole || frames_since_return > 0)) {
        ++frames_since_return;
        current["cut_by_border_frames"] = partial_frames;
        const bool fresh = f.valid && f.target != TargetKind::none;
        if (fresh || frames_since_return > 1000) {
          current["reacquired_after_frames"] = fresh ? frames_since_return : -1;
          episodes.push_back(current);
          frames_since_return = -1;
        }
      }
    } else {
      if (!in_gap) {
        if (frames_since_return >= 0) {  // left again before re-acquisition
          current["reacquired_after_frames"] = -1;
          episodes.push_back(current);
          frames_since_return = -1;
        }
        in_gap = true;
        gap_start = f.t_ns;
        max_valid_after_s = 0.0;
      }
      if (f.valid) {
        const double after_s = (f.t_ns - gap_start) * 1e-9;
        max_valid_after_s = std::max(max_valid_after_s, after_s);
        if (after_s > hold_s) ++valid_invisible_beyond_hold;
      }
    }
  }
  if (in_gap) {
    episodes.push_back(json{{"start_s", gap_start * 1e-9}, {"end_s", nullptr}, {"valid_after_loss_max_s", max_valid_after_s},
                            {"reacquired_after_frames", -1}});
  } else if (frames_since_return >= 0) {
    current["reacquired_after_frames"] = -1;
    episodes.push_back(current);
  }
  return json{{"frames_target_visible", visible_frames},
              {"availability_target_visible",
               visible_frames == 0 ? 0.0 : static_cast<double>(valid_visible) / static_cast<double>(visible_frames)},
              {"valid_fixes_target_invisible_beyond_hold", valid_invisible_beyond_hold},
              {"invisible_episodes", episodes}};
}

std::string fmt(const char* f, double v) {
  char buf[64];
  std::snprintf(buf, sizeof buf, f, v);
  return buf;
}

}  // namespace

json make_summary(const RunInfo& info, const std::vector<Fix>& fixes, const std::vector<FrameFacts>& facts,
                  const std::optional<pipeline::Evaluation>& eval, const std::optional<Visibility>& vis,
                  const std::optional<pipeline::TelemetryFloor>& floor) {
  std::size_t detections = 0, valid = 0;
  std::map<std::string, std::size_t> modes{{"full", 0}, {"tracking", 0}, {"growing", 0}};
  std::map<std::string, std::size_t> targets{{"big", 0}, {"small", 0}};
  std::map<std::string, std::size_t> status, heights;
  for (std::size_t i = 0; i < fixes.size(); ++i) {
    const Fix& f = fixes[i];
    const FrameFacts& ff = facts[i];
    if (ff.detected) {
      ++detections;
      ++targets[std::string(to_string(ff.detected_target))];
    }
    if (f.valid) ++valid;
    ++modes[std::string(to_string(ff.mode))];
    ++status[std::string(to_string(f.status))];
    if (f.valid) ++heights[std::string(to_string(f.height_source))];
  }
  const double n = static_cast<double>(std::max<std::size_t>(fixes.size(), 1));
  double pipeline_ms_sum = 0.0;
  for (const FrameFacts& f : facts) pipeline_ms_sum += f.total_ms;

  json s;
  s["recording"] = info.recording;
  s["video"] = info.video;
  s["config"] = info.config;
  s["resolution"] = {info.width_px, info.height_px};
  s["frames"] = fixes.size();
  s["detections"] = detections;
  s["valid_fixes"] = valid;
  s["availability"] = static_cast<double>(valid) / n;
  s["detection_rate"] = static_cast<double>(detections) / n;
  s["modes"] = modes;
  s["targets"] = targets;
  s["status"] = status;
  s["height_source"] = heights;
  s["timing_ms"] = {
      {"decode", timing_json(facts, &FrameFacts::decode_ms)},
      {"detector", timing_json(facts, &FrameFacts::detect_ms)},
      {"detector_binarise", timing_json(facts, &FrameFacts::binarise_ms)},
      {"detector_segment", timing_json(facts, &FrameFacts::segment_ms)},
      {"detector_match", timing_json(facts, &FrameFacts::match_ms)},
      {"telemetry", timing_json(facts, &FrameFacts::telemetry_ms)},
      {"geometry", timing_json(facts, &FrameFacts::geometry_ms)},
      {"output", timing_json(facts, &FrameFacts::output_ms)},
      {"beyond_detector", timing_json(facts, &FrameFacts::beyond_detector_ms)},
      {"pipeline_total", timing_json(facts, &FrameFacts::total_ms)},
      {"telemetry_wait", timing_json(facts, &FrameFacts::wait_ms)},
  };
  s["telemetry_feed"] = info.telemetry_feed;
  s["inconsistent_frames"] = info.inconsistent_frames;
  s["unrecorded_frames"] = info.unrecorded_frames;
  s["decoder"] = info.decoder;
  s["wall_s"] = info.wall_s;
  s["throughput_fps"] = info.wall_s > 0 ? static_cast<double>(fixes.size()) / info.wall_s : 0.0;
  s["pipeline_fps"] = pipeline_ms_sum > 0 ? static_cast<double>(fixes.size()) / (pipeline_ms_sum * 1e-3) : 0.0;

  if (eval) {
    json r;
    r["file"] = info.reference;
    r["matched_fixes"] = eval->matched;
    r["horizontal_m"] = stats_json(eval->horizontal_m);
    r["vertical_m"] = stats_json(eval->vertical_m);
    r["heading_deg"] = stats_json(eval->heading_deg);
    r["within_3sigma"] = eval->within_3sigma;
    r["within_3sigma_v"] = eval->within_3sigma_v;
    r["within_3sigma_yaw"] = eval->within_3sigma_yaw;
    json bands = json::array();
    for (std::size_t i = 0; i < eval->bands.size(); ++i) {
      const pipeline::HeightBand& b = eval->bands[i];
      json jb{{"lo_m", b.lo_m},
              {"hi_m", std::isfinite(b.hi_m) ? json(b.hi_m) : json(nullptr)},
              {"horizontal_m", stats_json(b.horizontal_m)},
              {"vertical_m", stats_json(b.vertical_m)},
              {"heading_deg", stats_json(b.heading_deg)}};
      if (floor && i < floor->bands.size()) jb["horizontal_floor_m"] = stats_json(floor->bands[i].horizontal_m);
      bands.push_back(jb);
    }
    r["height_bands"] = bands;
    if (floor) {
      // The horizontal error a perfect detector would leave with this telemetry
      // (pipeline/telemetry_floor.hpp), over the frames showing the target.
      r["telemetry_floor"] = json{{"frames", floor->frames}, {"horizontal_m", stats_json(floor->horizontal_m)}};
    }
    s["reference"] = r;
  }
  if (vis) s["visibility"] = visibility_json(fixes, *vis, info.hold_s);
  return s;
}

std::string summary_table(const json& s) {
  std::ostringstream os;
  auto d = [](const json& j) { return j.is_number() ? j.get<double>() : 0.0; };
  os << "recording     " << s["recording"].get<std::string>() << "  (" << s["resolution"][0] << "x"
     << s["resolution"][1] << ")\n";
  os << "frames        " << s["frames"] << "   detections " << s["detections"] << "   valid fixes "
     << s["valid_fixes"] << "   availability " << fmt("%.1f %%", 100.0 * d(s["availability"])) << "\n";
  os << "modes         full " << s["modes"]["full"] << "  tracking " << s["modes"]["tracking"] << "  growing "
     << s["modes"]["growing"] << "    targets: big " << s["targets"]["big"] << "  small " << s["targets"]["small"]
     << "\n";
  os << "status       ";
  for (auto& [k, v] : s["status"].items()) os << " " << k << " " << v;
  os << "\n";
  os << "telemetry     " << s["telemetry_feed"].get<std::string>() << ": frames waited "
     << fmt("%.1f", d(s["timing_ms"]["telemetry_wait"]["p50"])) << " ms (p50), "
     << fmt("%.1f", d(s["timing_ms"]["telemetry_wait"]["max"])) << " ms (max) for their telemetry";
  if (d(s["inconsistent_frames"]) > 0) os << "; " << s["inconsistent_frames"] << " frames inconsistent with the recording";
  if (d(s["unrecorded_frames"]) > 0) os << "; " << s["unrecorded_frames"] << " frames processed live were not recorded";
  os << "\n";
  os << "timing (ms)   stage              mean     p95     max\n";
  for (const char* k : {"decode", "detector", "detector_binarise", "detector_segment", "detector_match", "telemetry",
                        "geometry", "output", "beyond_detector", "pipeline_total"}) {
    const json& t = s["timing_ms"][k];
    char line[128];
    std::snprintf(line, sizeof line, "              %-16s %7.3f %7.3f %7.3f\n", k, d(t["mean"]), d(t["p95"]), d(t["max"]));
    os << line;
  }
  if (s.contains("decoder")) os << "decoder       " << s["decoder"].get<std::string>() << " (decode = waiting for it)\n";
  os << "throughput    " << fmt("%.1f", d(s["throughput_fps"])) << " frames/s (decode included), pipeline alone "
     << fmt("%.1f", d(s["pipeline_fps"])) << " frames/s\n";
  if (s.contains("reference")) {
    const json& r = s["reference"];
    os << "accuracy vs   " << r["file"].get<std::string>() << "  (" << r["matched_fixes"] << " fixes)\n";
    os << "              error            RMS      p50      p95      max\n";
    auto row = [&](const char* name, const json& st) {
      char line[160];
      std::snprintf(line, sizeof line, "              %-14s %8.3f %8.3f %8.3f %8.3f\n", name, d(st["rms"]), d(st["p50"]),
                    d(st["p95"]), d(st["max"]));
      os << line;
    };
    row("horizontal m", r["horizontal_m"]);
    row("vertical m", r["vertical_m"]);
    row("heading deg", r["heading_deg"]);
    os << "              within 3 sigma  " << fmt("%.1f %%", 100.0 * d(r["within_3sigma"])) << " horizontal, "
       << fmt("%.1f %%", 100.0 * d(r["within_3sigma_v"])) << " vertical, "
       << fmt("%.1f %%", 100.0 * d(r["within_3sigma_yaw"])) << " heading\n";
    const bool has_floor = r.contains("telemetry_floor");
    if (has_floor) {
      os << "              telemetry-only floor (perfect detector): horizontal RMS "
         << fmt("%.3f", d(r["telemetry_floor"]["horizontal_m"]["rms"])) << ", p95 "
         << fmt("%.3f", d(r["telemetry_floor"]["horizontal_m"]["p95"])) << " m\n";
    }
    os << "  by height   band (m)        n      horiz RMS   vert RMS   heading RMS" << (has_floor ? "   horiz p95 / floor p95" : "")
       << "\n";
    for (const json& b : r["height_bands"]) {
      if (b["horizontal_m"]["count"].get<std::size_t>() == 0) continue;
      char band[40];
      if (b["hi_m"].is_null()) {
        std::snprintf(band, sizeof band, ">= %g", d(b["lo_m"]));
      } else {
        std::snprintf(band, sizeof band, "%g - %g", d(b["lo_m"]), d(b["hi_m"]));
      }
      char line[160];
      std::snprintf(line, sizeof line, "              %-12s %6zu %10.3f %10.3f %12.3f", band,
                    b["horizontal_m"]["count"].get<std::size_t>(), d(b["horizontal_m"]["rms"]),
                    d(b["vertical_m"]["rms"]), d(b["heading_deg"]["rms"]));
      os << line;
      if (b.contains("horizontal_floor_m")) {
        std::snprintf(line, sizeof line, "   %8.3f / %.3f", d(b["horizontal_m"]["p95"]), d(b["horizontal_floor_m"]["p95"]));
        os << line;
      }
      os << "\n";
    }
  }
  if (s.contains("visibility")) {
    const json& v = s["visibility"];
    os << "visibility    availability while the target is in view "
       << fmt("%.1f %%", 100.0 * d(v["availability_target_visible"])) << ", valid fixes beyond the hold time while out "
       << v["valid_fixes_target_invisible_beyond_hold"] << "\n";
    for (const json& e : v["invisible_episodes"]) {
      os << "              out of view at " << fmt("%.2f s", d(e["start_s"])) << ": last valid "
         << fmt("%.3f s", d(e["valid_after_loss_max_s"])) << " after; back in view "
         << (e.contains("cut_by_border_frames") ? e["cut_by_border_frames"] : json(0))
         << " frames cut by the border, then re-acquired after " << e["reacquired_after_frames"] << " frames\n";
    }
  }
  return os.str();
}

std::vector<std::string> write_plots(const std::string& dir, const std::vector<Fix>& fixes,
                                     const std::optional<pipeline::Evaluation>& eval,
                                     const pipeline::ReferenceTrack* reference) {
  std::vector<std::string> written;
  if (fixes.empty()) return written;
  const cv::Scalar kFixColour(40, 40, 220), kRefColour(160, 90, 20), kVertColour(40, 160, 40);
  const double t0 = static_cast<double>(fixes.front().t_ns);
  auto ts = [&](std::int64_t t) { return (static_cast<double>(t) - t0) * 1e-9; };

  // Fig. 12 of the paper: north and east offsets against time (+ height).
  {
    Series fn{"fix", {}, {}, kFixColour, Series::Style::points}, fe = fn, fh = fn;
    Series rn{"reference", {}, {}, kRefColour, Series::Style::line}, re = rn, rh = rn;
    for (const Fix& f : fixes) {
      if (reference != nullptr) {
        if (const auto r = reference->at(f.t_ns)) {
          rn.x.push_back(ts(f.t_ns));
          rn.y.push_back(r->uav_ned_m.x());
          re.x.push_back(ts(f.t_ns));
          re.y.push_back(r->uav_ned_m.y());
          rh.x.push_back(ts(f.t_ns));
          rh.y.push_back(-r->uav_ned_m.z());
        }
      }
      if (!f.valid) continue;
      fn.x.push_back(ts(f.t_ns));
      fn.y.push_back(f.uav_ned_m.x());
      fe.x.push_back(ts(f.t_ns));
      fe.y.push_back(f.uav_ned_m.y());
      fh.x.push_back(ts(f.t_ns));
      fh.y.push_back(-f.uav_ned_m.z());
    }
    cv::Mat canvas = make_canvas(1200, 1050);
    std::vector<Series> sn{fn}, se{fe}, sh{fh};
    if (reference != nullptr) {
      sn = {rn, fn};
      se = {re, fe};
      sh = {rh, fh};
    }
    draw_chart(canvas, {0, 0, 1200, 350}, {"UAV north offset from the target", "time (s)", "north (m)"}, sn);
    draw_chart(canvas, {0, 350, 1200, 350}, {"UAV east offset from the target", "time (s)", "east (m)"}, se);
    draw_chart(canvas, {0, 700, 1200, 350}, {"UAV height above the target", "time (s)", "height (m)"}, sh);
    write_png(dir + "/north_east.png", canvas);
    written.push_back("north_east.png");
  }
  if (!eval || eval->samples.empty()) return written;

  // Histogram of the horizontal error.
  {
    std::vector<double> e;
    for (const auto& s : eval->samples) e.push_back(s.horizontal_m);
    std::sort(e.begin(), e.end());
    const double top = std::max(e[std::min(e.size() - 1, static_cast<std::size_t>(0.99 * static_cast<double>(e.size())))],
                                1e-6);
    const int bins = 40;
    const double w = top / bins;
    Series h{"", {}, {}, kFixColour, Series::Style::bars, w};
    std::vector<double> count(bins + 1, 0.0);
    for (double v : e) count[std::min<std::size_t>(bins, static_cast<std::size_t>(v / w))] += 1.0;
    for (int i = 0; i <= bins; ++i) {
      h.x.push_back((i + 0.5) * w);
      h.y.push_back(100.0 * count[static_cast<std::size_t>(i)] / static_cast<double>(e.size()));
    }
    cv::Mat canvas = make_canvas(1000, 500);
    ChartSpec spec{"Horizontal error (last bin: beyond the 99th percentile)", "horizontal error (m)", "fixes (%)"};
    spec.y_from_zero = true;
    draw_chart(canvas, {0, 0, 1000, 500}, spec, {h});
    write_png(dir + "/error_histogram.png", canvas);
    written.push_back("error_histogram.png");
  }

  // Error against height.
  {
    Series hs{"horizontal", {}, {}, kFixColour, Series::Style::points};
    Series vs{"vertical", {}, {}, kVertColour, Series::Style::points};
    double hmin = 1e300, hmax = 0.0;
    for (const auto& s : eval->samples) {
      hs.x.push_back(s.height_m);
      hs.y.push_back(s.horizontal_m);
      vs.x.push_back(s.height_m);
      vs.y.push_back(s.vertical_m);
      hmin = std::min(hmin, s.height_m);
      hmax = std::max(hmax, s.height_m);
    }
    cv::Mat canvas = make_canvas(1000, 900);
    ChartSpec sh{"Horizontal error against height", "height above the target (m)", "horizontal error (m)"};
    ChartSpec sv{"Vertical error against height", "height above the target (m)", "vertical error (m)"};
    sh.x_log = sv.x_log = hmin > 0 && hmax / hmin > 20.0;
    sh.y_from_zero = sv.y_from_zero = true;
    draw_chart(canvas, {0, 0, 1000, 450}, sh, {hs});
    draw_chart(canvas, {0, 450, 1000, 450}, sv, {vs});
    write_png(dir + "/error_vs_height.png", canvas);
    written.push_back("error_vs_height.png");
  }
  return written;
}

}  // namespace tvp::replay
