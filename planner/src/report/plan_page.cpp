#include "report/plan_page.hpp"

#include <algorithm>
#include <cmath>
#include <fmt/format.h>
#include <string_view>
#include <unordered_map>

#include "maam/machine/kinematics.hpp"
#include "maam/machine/profile_tools.hpp"
#include "report/page_figures.hpp"

namespace maam {
namespace {

using json = nlohmann::ordered_json;

//! Rows of a list shown on the page; the rest stay in the JSON report.
constexpr std::size_t kListRows = 100;

std::string esc(std::string_view text) {
  std::string out;
  out.reserve(text.size());
  for (const char c : text) {
    switch (c) {
      case '<': out += "&lt;"; break;
      case '>': out += "&gt;"; break;
      case '&': out += "&amp;"; break;
      case '"': out += "&quot;"; break;
      default: out += c;
    }
  }
  return out;
}

const json* find(const json& report, const std::string& pointer) {
  const json::json_pointer p(pointer);
  return report.contains(p) ? &report.at(p) : nullptr;
}

//! A scalar as the page shows it: integers in full, other numbers to six significant digits.
std::string scalar_text(const json& v, double scale) {
  if (v.is_boolean()) return v.get<bool>() ? "yes" : "no";
  if (v.is_number_integer() && scale == 1.0) return v.dump();
  if (v.is_number()) return fmt::format("{:.6g}", v.get<double>() * scale);
  if (v.is_string()) return esc(v.get<std::string>());
  return esc(v.dump());
}

//! A value of the report, tagged with where it is in the JSON (the browser test and the unit
//! test compare every tagged value with the report). Missing: a dash.
class Values {
 public:
  explicit Values(const json& report) : report_(report) {}

  bool has(const std::string& pointer) const { return find(report_, pointer) != nullptr; }

  std::string operator()(const std::string& pointer, double scale = 1.0, std::string_view unit = "") const {
    const json* v = find(report_, pointer);
    if (!v || v->is_null() || v->is_structured()) return "&ndash;";
    const std::string scale_attribute = scale != 1.0 ? fmt::format(" data-scale=\"{:g}\"", scale) : std::string();
    return fmt::format("<span data-json=\"{}\"{}>{}</span>{}", esc(pointer), scale_attribute, scalar_text(*v, scale), unit);
  }

  const json& report() const { return report_; }

 private:
  const json& report_;
};

struct Table {
  std::string html;
  void row(std::string_view label, const std::string& cell) {
    html += "<tr><th>" + std::string(label) + "</th><td>" + cell + "</td></tr>\n";
  }
  //! A row only when the report has the value.
  void row_if(const Values& v, std::string_view label, const std::string& pointer, double scale = 1.0,
              std::string_view unit = "") {
    if (v.has(pointer)) row(label, v(pointer, scale, unit));
  }
  std::string done(std::string_view title) const {
    return "<table><caption>" + std::string(title) + "</caption>\n" + html + "</table>\n";
  }
};

//! The report's section for each strategy drawn: the comparison's pair, or the written one alone.
struct StrategyPointers {
  std::string planned = "/executed";
  std::string baseline;  //!< empty: no comparison
};

StrategyPointers strategy_pointers(const Values& v) {
  StrategyPointers p;
  if (v.has("/before_after/planned")) {
    p.planned = "/before_after/planned";
    p.baseline = "/before_after/baseline";
  }
  return p;
}

std::string summary_section(const Values& v) {
  const json& r = v.report();
  std::string html = "<section id=\"summary\">\n<h2>Summary</h2>\n<div class=\"grid\">\n";
  const bool folder = r.contains("waypoints") && r["waypoints"].is_object();

  Table run;
  run.row_if(v, "program", "/program/name");
  run.row_if(v, "version", "/program/version");
  run.row_if(v, "machine", "/machine/name");
  run.row_if(v, "profile", "/machine/profile");
  run.row_if(v, "dialect", "/machine/dialect");
  run.row_if(v, "strategy written", "/settings/strategy");
  run.row_if(v, "singular angle", "/settings/singular_angle_deg", 1.0, "&deg;");
  run.row_if(v, "target tip speed", "/settings/target_speed_mm_s", 1.0, "&nbsp;mm/s");
  html += run.done("Machine and run");

  Table input;
  input.row_if(v, "waypoint folder", "/input/folder");
  input.row_if(v, "G-code file", "/input/file");
  input.row_if(v, "slice (engine uuid)", "/input/slice");
  input.row_if(v, "dialect", "/input/dialect");
  input.row_if(v, "lines", "/input/lines");
  input.row_if(v, "up axis", "/input/up_axis");
  input.row_if(v, "layers", "/input/layers");
  input.row_if(v, "support layers", "/input/support_layers");
  input.row_if(v, "layers flipped", "/input/layers_flipped");
  input.row_if(v, "planning units", "/units");
  html += input.done("Input");

  Table wp;
  if (folder) {
    wp.row_if(v, "read", "/waypoints/read");
    wp.row_if(v, "kept", "/waypoints/kept");
    wp.row_if(v, "printed", "/waypoints/printed");
    wp.row_if(v, "not printed", "/waypoints/not_printed");
    wp.row_if(v, "duplicates merged", "/waypoints/duplicates_merged");
  } else {
    wp.row_if(v, "read (extruding moves' ends)", "/waypoints");
    wp.row_if(v, "segments printed", "/segments/printed");
    wp.row_if(v, "segments not printed", "/segments/not_printed");
  }
  wp.row_if(v, "toolpaths", "/toolpaths");
  wp.row_if(v, "travels", folder ? "/gcode/travels" : "/travels");
  html += wp.done("Waypoints");

  Table plan;
  plan.row_if(v, "singular waypoints", "/singular/waypoints");
  plan.row_if(v, "singular runs", "/singular/runs");
  if (const json* kinds = find(r, "/singular/by_kind"))
    for (const auto& [kind, n] : kinds->items()) plan.row_if(v, "&nbsp;&nbsp;" + esc(kind), "/singular/by_kind/" + kind);
  plan.row_if(v, "breaks", folder ? "/breaks/count" : "/breaks");
  plan.row_if(v, "breaks per 1000 waypoints", "/breaks/per_1000_waypoints");
  plan.row_if(v, "baseline breaks", "/before_after/baseline_breaks");
  html += plan.done("What the planner did");

  // Tip speed for each strategy side by side.
  const StrategyPointers sp = strategy_pointers(v);
  std::string speed = "<table><caption>Tip speed, re-read from the written G-code</caption>\n<tr><th></th><th>";
  speed += sp.baseline.empty() ? "written" : "planned";
  speed += "</th>";
  if (!sp.baseline.empty()) speed += "<th>baseline</th>";
  speed += "</tr>\n";
  auto speed_row = [&](std::string_view label, const std::string& key, double scale = 1.0, std::string_view unit = "") {
    if (!v.has(sp.planned + key)) return;
    speed += "<tr><th>" + std::string(label) + "</th><td>" + v(sp.planned + key, scale, unit) + "</td>";
    if (!sp.baseline.empty()) speed += "<td>" + v(sp.baseline + key, scale, unit) + "</td>";
    speed += "</tr>\n";
  };
  speed_row("extruding segments", "/extruding_segments");
  speed_row("below the band", "/below_band");
  speed_row("above the band", "/above_band");
  speed_row("outside the band", "/out_of_band_share", 100.0, "&#8239;%");
  speed_row("print time", "/print_time_s", 1.0, "&nbsp;s");
  speed_row("extruding time", "/extruding_time_s", 1.0, "&nbsp;s");
  speed_row("print time, rest to rest", "/with_acceleration/print_time_s", 1.0, "&nbsp;s");
  speed_row("below the band, rest to rest", "/with_acceleration/below_band");
  speed_row("filament", "/filament_mm", 1.0, "&nbsp;mm");
  if (v.has(sp.planned + "/band_mm_s/0"))
    speed += "<tr><th>band</th><td colspan=\"2\">" + v(sp.planned + "/band_mm_s/0") + " to " + v(sp.planned + "/band_mm_s/1") +
             " mm/s</td></tr>\n";
  speed += "</table>\n";
  html += speed;

  Table col;
  col.row_if(v, "checking", "/collision/enabled");
  col.row_if(v, "poses checked", "/collision/pose_checks");
  col.row_if(v, "edges checked", "/collision/edge_checks");
  col.row_if(v, "poses decided early (Embree)", "/collision/poses_decided_early_share", 100.0, "&#8239;%");
  col.row_if(v, "poses passed to FCL", "/collision/poses_passed_to_fcl");
  col.row_if(v, "rays cast", "/collision/rays_cast");
  col.row_if(v, "waypoints needing variants", "/collision/waypoints_needing_variants");
  col.row_if(v, "freed by variants", "/collision/waypoints_freed_by_variants");
  col.row_if(v, "unavoidable", "/collision/unavoidable");
  col.row_if(v, "breaks for collision", "/collision/breaks_for_collision");
  col.row_if(v, "edge fallbacks", "/collision/edge_fallbacks");
  col.row_if(v, "note", "/collision/note");
  html += col.done("Collision");

  Table times;
  if (const json* t = find(r, "/timings_s"))
    for (const auto& [stage, s] : t->items()) times.row(esc(stage), v("/timings_s/" + stage, 1.0, "&nbsp;s"));
  html += times.done("Stage timings");

  Table pose;
  pose.row_if(v, "within limits", "/pose_check/within_limits");
  pose.row_if(v, "waypoints matched", "/pose_check/matched");
  pose.row_if(v, "largest position error", "/pose_check/max_position_error_um", 1.0, "&nbsp;&micro;m");
  pose.row_if(v, "largest orientation error", "/pose_check/max_orientation_error_deg", 1.0, "&deg;");
  if (!pose.html.empty()) html += pose.done("Written poses against the plan");
  html += "</div>\n";

  if (v.has("/program/command_line"))
    html += "<p class=\"command\"><b>Command line:</b> <code>" + v("/program/command_line") + "</code></p>\n";
  if (const json* w = find(r, "/warnings"); w && !w->empty()) {
    html += "<h3>Warnings</h3>\n<ul>\n";
    for (std::size_t i = 0; i < w->size(); ++i) html += "<li>" + v(fmt::format("/warnings/{}", i)) + "</li>\n";
    html += "</ul>\n";
  }
  html += "</section>\n";
  return html;
}

//! The report's lists, each entry's fields in a row, the first kListRows of them.
std::string lists_section(const Values& v) {
  const json& r = v.report();
  const bool folder = r.contains("waypoints") && r["waypoints"].is_object();
  std::string html = "<section id=\"lists\">\n<h2>Lists</h2>\n";
  auto list = [&](const char* title, const std::string& pointer, const std::vector<std::pair<const char*, const char*>>& fields) {
    const json* l = find(r, pointer);
    if (!l || !l->is_array() || l->empty()) return;
    // The columns some entry has (a waypoint folder names places by id, G-code input by line).
    std::vector<std::pair<const char*, const char*>> shown;
    for (const auto& f : fields)
      if (std::any_of(l->begin(), l->end(), [&](const json& e) { return e.is_object() && e.contains(f.first); }))
        shown.push_back(f);
    html += fmt::format("<h3>{} ({})</h3>\n<table class=\"list\"><tr>", title, l->size());
    for (const auto& f : shown) html += std::string("<th>") + f.second + "</th>";
    html += "</tr>\n";
    for (std::size_t i = 0; i < std::min(l->size(), kListRows); ++i) {
      html += "<tr>";
      for (const auto& f : shown) html += "<td>" + v(fmt::format("{}/{}/{}", pointer, i, f.first)) + "</td>";
      html += "</tr>\n";
    }
    html += "</table>\n";
    if (l->size() > kListRows)
      html += fmt::format("<p class=\"more\">and {} more in the JSON report's <code>{}</code>.</p>\n", l->size() - kListRows,
                          esc(pointer));
  };
  list("Waypoints not printed", folder ? "/waypoints/not_printed_list" : "/not_printed_list",
       {{"file", "file"}, {"id", "waypoint"}, {"line", "line"}, {"reason", "reason"}});
  list("Breaks", folder ? "/breaks/list" : "/break_list",
       {{"layer", "layer"}, {"waypoint_id", "waypoint"}, {"line", "line"}, {"tip_speed_mm_s", "tip speed [mm/s]"}});
  list("Unavoidable collisions", "/collision/unavoidable_list",
       {{"layer", "layer"}, {"waypoint_id", "waypoint"}, {"line", "line"}, {"penetration_mm", "penetration [mm]"},
        {"skipped", "skipped"}});
  list("Notes on the input", "/notes", {{"line", "line"}, {"message", "note"}});
  if (html.find("<table") == std::string::npos) html += "<p>Nothing to list: every waypoint printed, no break, no unavoidable collision.</p>\n";
  html += "</section>\n";
  return html;
}

//! The place a report entry names: its waypoint id, or its input line for G-code input.
std::optional<std::size_t> place_of(const json& entry) {
  for (const char* key : {"waypoint_id", "line"})
    if (entry.contains(key) && entry[key].is_number_unsigned()) return entry[key].get<std::size_t>();
  return std::nullopt;
}

//! The marks for the planned segments from the report's lists, through the segments' places.
SegmentMarks segment_marks(const json& report, const std::vector<std::size_t>& places) {
  SegmentMarks marks;
  const std::size_t n = places.size();
  std::unordered_map<std::size_t, std::size_t> segment_at;  // place -> segment ending there
  for (std::size_t i = 0; i < n; ++i)
    if (places[i] != kNoPlace) segment_at.emplace(places[i], i);
  // Singular runs [first, last] by place, sorted, then each segment looked up by its end.
  struct Run {
    std::size_t first, last;
    bool flip;
  };
  std::vector<Run> runs;
  if (const json* list = find(report, "/singular/list"))
    for (const json& row : *list)
      if (row.is_array() && row.size() == 4 && row[1].is_number_unsigned() && row[2].is_number_unsigned())
        runs.push_back({row[1].get<std::size_t>(), row[2].get<std::size_t>(), row[3] == "flip"});
  std::sort(runs.begin(), runs.end(), [](const Run& a, const Run& b) { return a.first < b.first; });
  marks.singular.assign(n, SegmentMarks::none);
  for (std::size_t i = 0; i < n && !runs.empty(); ++i) {
    if (places[i] == kNoPlace) continue;
    auto it = std::upper_bound(runs.begin(), runs.end(), places[i], [](std::size_t p, const Run& r) { return p < r.first; });
    if (it == runs.begin()) continue;
    --it;
    if (places[i] <= it->last) marks.singular[i] = it->flip ? SegmentMarks::flip : SegmentMarks::run;
  }
  auto collect = [&](const char* pointer, std::vector<std::size_t>& out) {
    if (const json* list = find(report, pointer))
      for (const json& e : *list)
        if (const auto p = place_of(e))
          if (const auto it = segment_at.find(*p); it != segment_at.end()) out.push_back(it->second);
  };
  collect(report.contains("break_list") ? "/break_list" : "/breaks/list", marks.breaks_after);
  collect("/collision/needing_variants_list", marks.variants);
  collect("/collision/unavoidable_list", marks.unavoidable);
  return marks;
}

std::vector<Vec3> not_printed_positions(const json& report) {
  std::vector<Vec3> out;
  for (const char* pointer : {"/waypoints/not_printed_list", "/not_printed_list"})
    if (const json* list = find(report, pointer))
      for (const json& e : *list)
        if (e.contains("position_mm") && e["position_mm"].size() == 3)
          out.emplace_back(e["position_mm"][0].get<double>(), e["position_mm"][1].get<double>(),
                           e["position_mm"][2].get<double>());
  return out;
}

StrategySeries series_of(const PrintTrace& trace, std::string id, const char* colour) {
  StrategySeries s;
  s.id = std::move(id);
  s.colour = colour;
  s.tip_speed_mm_s.reserve(trace.segments.size());
  for (const ExecutedSegment& g : trace.segments) {
    s.tip_speed_mm_s.push_back(g.tip_speed_mm_s);
    s.sides.push_back(g.below_band ? BandSide::below : g.above_band ? BandSide::above : BandSide::inside);
    s.rotary_deg.push_back({rad_to_deg(g.axes_to.rotary_rad[0]), rad_to_deg(g.axes_to.rotary_rad[1])});
  }
  return s;
}

//! The print as polylines for the machine picture: broken at travels, thinned to about
//! `points` points so the picture stays light.
std::vector<std::vector<Vec3>> print_polylines(const std::vector<ExecutedSegment>& segments, std::size_t points) {
  double length = 0.0;
  for (const ExecutedSegment& s : segments) length += (s.to_mm - s.from_mm).norm();
  const double step = length / double(std::max<std::size_t>(points, 1));
  std::vector<std::vector<Vec3>> lines;
  double since = 0.0;
  for (std::size_t i = 0; i < segments.size(); ++i) {
    const ExecutedSegment& s = segments[i];
    const bool joined = i > 0 && (segments[i - 1].to_mm - s.from_mm).norm() < 1e-6;
    if (!joined) lines.push_back({s.from_mm}), since = 0.0;
    since += (s.to_mm - s.from_mm).norm();
    const bool last_of_line = i + 1 == segments.size() || (segments[i + 1].from_mm - s.to_mm).norm() >= 1e-6;
    if (since >= step || last_of_line) lines.back().push_back(s.to_mm), since = 0.0;
  }
  return lines;
}

const char* kStyle = R"css(
*{-webkit-print-color-adjust:exact;print-color-adjust:exact;box-sizing:border-box}
body{font-family:system-ui,"Segoe UI",Roboto,Helvetica,Arial,sans-serif;margin:24px auto;max-width:1000px;padding:0 12px;color:#222;line-height:1.4;background:#fff}
h1{font-size:22px;margin:0 0 4px}
h2{font-size:17px;margin:32px 0 8px;padding-bottom:2px;border-bottom:1px solid #ddd}
h3{font-size:14px;margin:18px 0 6px}
p.sub{margin:0;color:#555}
footer{margin-top:28px;font-size:12px}
p.command{font-size:13px}
nav{margin:10px 0;font-size:13px} nav a{margin-right:12px;color:#1f5fbf}
table{border-collapse:collapse;font-size:12.5px;margin:0 0 8px}
caption{text-align:left;font-weight:600;padding:4px 0}
th,td{padding:2px 8px 2px 0;border-bottom:1px solid #eee;text-align:left;vertical-align:top;overflow-wrap:break-word}
th{font-weight:normal;color:#555}
table.list td{font-variant-numeric:tabular-nums}
.grid table{width:100%;table-layout:fixed}
.grid tr>th:first-child{width:40%}
.grid{display:grid;grid-template-columns:repeat(auto-fit,minmax(290px,1fr));gap:8px 28px;align-items:start}
figure{margin:28px 0 0;break-inside:avoid}
figcaption{font-size:13px;color:#333;margin-top:4px}
svg{max-width:100%;height:auto;display:block}
.sw{display:inline-block;width:12px;height:12px;vertical-align:-2px;margin:0 4px 0 10px;border:1px solid #0003}
.warning{background:#fde8e8;border:1px solid #d62728;padding:6px 10px}
.machine{display:grid;grid-template-columns:1fr;gap:8px}
code{font-size:12px;word-break:break-all}
@media print{body{margin:0;max-width:none} nav{display:none} h2{break-after:avoid}}
)css";

std::string swatch(const char* colour) { return fmt::format("<span class=\"sw\" style=\"background:{}\"></span>", colour); }

}  // namespace

std::vector<PlacedEnd> trajectory_ends(const MachineTrajectory& trajectory) {
  std::vector<PlacedEnd> ends;
  for (const TrajectoryPath& path : trajectory.paths)
    for (std::size_t k = 1; k < path.points.size(); ++k)
      ends.push_back({path.points[k].waypoint.position_mm, path.points[k].waypoint.id});
  return ends;
}

std::vector<std::size_t> segment_places(const std::vector<ExecutedSegment>& segments, const std::vector<PlacedEnd>& ends,
                                        double match_radius_mm) {
  // Segments the writer left out (shorter than the written words resolve) have no move: look a
  // few ends ahead, never back.
  constexpr std::size_t kLookAhead = 64;
  std::vector<std::size_t> places(segments.size(), kNoPlace);
  std::size_t next = 0;
  for (std::size_t i = 0; i < segments.size(); ++i)
    for (std::size_t j = next; j < std::min(ends.size(), next + kLookAhead); ++j)
      if ((ends[j].tip_mm - segments[i].to_mm).norm() <= match_radius_mm) {
        places[i] = ends[j].place;
        next = j + 1;
        break;
      }
  return places;
}

std::string plan_page_html(const PlanPageInput& in) {
  const json& r = *in.report;
  const MachineProfile& profile = *in.profile;
  const Values v(r);
  const StrategyPointers sp = strategy_pointers(v);

  StrategySeries planned = series_of(in.planned, "planned", "#1f5fbf");
  std::optional<StrategySeries> baseline;
  if (in.baseline) baseline = series_of(*in.baseline, "baseline", "#e67e22");
  std::vector<const StrategySeries*> both{&planned};
  if (baseline) both.push_back(&*baseline);
  const SegmentMarks marks = segment_marks(r, segment_places(in.planned.segments, in.planned.ends));
  const bool folder = r.contains("waypoints") && r["waypoints"].is_object();
  const std::string breaks_count = folder ? "/breaks/count" : "/breaks";
  const TipSpeedBand band{profile.tip_speed_min_mm_s, profile.tip_speed_max_mm_s};

  // The figures draw the segments the report counted: say so loudly if they ever disagree.
  std::string consistency;
  auto check = [&](const StrategySeries& s, const std::string& pointer) {
    std::size_t below = 0, above = 0;
    for (BandSide side : s.sides) below += side == BandSide::below, above += side == BandSide::above;
    const json* seg = find(r, pointer + "/extruding_segments");
    const json* b = find(r, pointer + "/below_band");
    const json* a = find(r, pointer + "/above_band");
    if (!seg || !b || !a || seg->get<std::size_t>() != s.sides.size() || b->get<std::size_t>() != below ||
        a->get<std::size_t>() != above)
      consistency += fmt::format("<p class=\"warning\" id=\"consistency\">The {} segments drawn ({}, {} below and {} above "
                                 "the band) are not the report's <code>{}</code>.</p>\n",
                                 s.id, s.sides.size(), below, above, esc(pointer));
  };
  if (const json* error = find(r, "/executed/error"))
    consistency = fmt::format("<p class=\"warning\" id=\"reread-error\">{}: the figures are empty.</p>\n", scalar_text(*error, 1.0));
  else {
    check(planned, sp.planned);
    if (baseline && !sp.baseline.empty()) check(*baseline, sp.baseline);
  }

  const std::string title = r.contains("input") && r["input"].contains("folder") ? r["input"]["folder"].get<std::string>()
                            : r.contains("input") && r["input"].contains("file") ? r["input"]["file"].get<std::string>()
                            : r.contains("input") && r["input"].contains("slice")
                                ? "slice " + r["input"]["slice"].get<std::string>()
                                : std::string("plan");
  std::string html = "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n"
                     "<meta name=\"viewport\" content=\"width=device-width, initial-scale=1\">\n";
  html += "<title>maam plan report: " + esc(title) + "</title>\n<style>" + kStyle + "</style>\n</head>\n<body>\n";
  html += "<header><h1>Plan report</h1><p class=\"sub\">" + esc(title) + " on " + v("/machine/name") + " &middot; " +
          v("/program/name") + " " + v("/program/version") + "</p></header>\n";
  html += "<nav><a href=\"#summary\">Summary</a><a href=\"#fig-tip-speed\">Tip speed</a><a href=\"#fig-rotary-axes\">Rotary "
          "axes</a><a href=\"#fig-toolpaths\">Toolpaths</a><a href=\"#fig-speed-histogram\">Histogram</a><a "
          "href=\"#fig-machine\">Machine</a><a href=\"#lists\">Lists</a></nav>\n";
  html += consistency;
  html += summary_section(v);

  // 2. Tip speed along the print.
  auto strategy_text = [&](const StrategySeries& s, const std::string& pointer, const char* name) {
    return swatch(s.colour) + fmt::format("{}: {} extruding segments, {} below and {} above the band", name,
                                          v(pointer + "/extruding_segments"), v(pointer + "/below_band"),
                                          v(pointer + "/above_band"));
  };
  html += "<figure id=\"fig-tip-speed\">\n<h2>Tip speed along the print</h2>\n" + tip_speed_svg(both, band) +
          "<figcaption>" + strategy_text(planned, sp.planned, "planned");
  if (baseline && !sp.baseline.empty()) html += ";" + strategy_text(*baseline, sp.baseline, "baseline");
  html += ";" + swatch(kBandFill) + "the profile's band, " + v(sp.planned + "/band_mm_s/0") + " to " +
          v(sp.planned + "/band_mm_s/1") + " mm/s. The tip speed of every extruding segment as the profile's firmware runs "
          "the written G-code; each pixel column shows the lowest and highest speed of the segments in it. " +
          swatch("#d62728") + "Under the plot, per strategy, a mark for every column holding a segment outside the band."
          "</figcaption>\n</figure>\n";

  // 3. The rotary axes.
  const std::array<char, 2> letters{profile.rotary[0].letter, profile.rotary[1].letter};
  html += "<figure id=\"fig-rotary-axes\">\n<h2>Rotary axes along the print</h2>\n" +
          rotary_axes_svg(letters, planned, baseline ? &*baseline : nullptr, marks) + "<figcaption>" +
          swatch(planned.colour) + "planned" + (baseline ? swatch("#a8a8a8") + "baseline" : std::string()) +
          fmt::format(" {} and {} at the end of each extruding segment, as written;", letters[0], letters[1]) +
          swatch(kSingularFill) + "singular runs (" + v("/singular/runs") + "), each pixel column shaded deeper the larger "
          "its share of singular segments;" + swatch(kFlipFill) + "of them flips through the pole (" + v("/singular/by_kind/flip") +
          "), in the strip along each panel's top;" + swatch(kBreakColour) + "breaks (" + v(breaks_count) + ")." +
          "</figcaption>\n</figure>\n";

  // 4. The toolpaths in two views.
  const std::vector<Vec3> not_printed = not_printed_positions(r);
  std::string tilt_legend;
  for (std::size_t b = 0; b < kTiltColours.size(); ++b)
    tilt_legend += swatch(kTiltColours[b]) + (b + 1 < kTiltColours.size()
                                                  ? fmt::format("{:g}&ndash;{:g}&deg;", kTiltEdgesDeg[b], kTiltEdgesDeg[b + 1])
                                                  : fmt::format("&ge;{:g}&deg;", kTiltEdgesDeg[b]));
  html += "<figure id=\"fig-toolpaths\">\n<h2>Toolpaths</h2>\n" + toolpath_views_svg(in.planned.segments, marks, not_printed) +
          "<figcaption>The planned extruding segments in the part frame, coloured by the nozzle's tilt from the part's +Z:" +
          tilt_legend + ".<br>Marked: " + swatch("#d0208a") + "singular waypoints (" + v("/singular/waypoints") + ")" +
          "<span class=\"sw\" style=\"border:2px solid " + kBreakColour + ";border-radius:6px\"></span>breaks (" +
          v(breaks_count) + ")" +
          "<span class=\"sw\" style=\"border:2px solid #e67e22;transform:rotate(45deg)\"></span>waypoints that needed "
          "collision variants (" + v("/collision/waypoints_needing_variants") + ")" + swatch("#000") + "unavoidable collisions (" +
          v("/collision/unavoidable") + ") &times; waypoints not printed (" +
          v(folder ? "/waypoints/not_printed" : "/segments/not_printed") +
          "). One mark per few pixels.</figcaption>\n</figure>\n";

  // 5. Histogram.
  html += "<figure id=\"fig-speed-histogram\">\n<h2>Tip speeds</h2>\n" + speed_histogram_svg(both, band) + "<figcaption>" +
          swatch(planned.colour) + "planned" + (baseline ? swatch(baseline->colour) + "baseline" : std::string()) + swatch(kBandFill) +
          "the band. Extruding segments per tip-speed bin (twelve bins a decade, counts on a log scale).</figcaption>\n</figure>\n";

  // 6. The machine at its zero pose and at the planned pose tilted furthest.
  html += "<figure id=\"fig-machine\">\n<h2>The machine</h2>\n<div class=\"machine\">\n";
  MachinePictureOptions zero;
  zero.id = "svg-machine-zero";
  zero.caption = profile.name + ": zero pose (every axis at 0)";
  html += render_profile_svg(profile, AxisConfig{}, zero);
  if (!in.planned.segments.empty()) {
    const int tilt_axis = 1 - profile.chain().singular_axis();
    std::size_t most = 0;
    for (std::size_t i = 0; i < in.planned.segments.size(); ++i)
      if (std::abs(in.planned.segments[i].axes_to.rotary_rad[std::size_t(tilt_axis)]) >
          std::abs(in.planned.segments[most].axes_to.rotary_rad[std::size_t(tilt_axis)]))
        most = i;
    const ExecutedSegment& s = in.planned.segments[most];
    MachinePictureOptions pose;
    pose.id = "svg-machine-planned";
    pose.caption = fmt::format("the planned pose furthest tilted in {}: G-code line {}, ", profile.rotary[std::size_t(tilt_axis)].letter, s.line);
    for (int i = 0; i < 3; ++i) pose.caption += fmt::format("{}={:.3f} ", profile.linear[i].letter, s.axes_to.linear_mm[i]);
    for (int i = 0; i < 2; ++i) pose.caption += fmt::format("{}={:.3f} ", profile.rotary[std::size_t(i)].letter, rad_to_deg(s.axes_to.rotary_rad[std::size_t(i)]));
    pose.caption += "(mm, deg)";
    pose.part_polylines_mm = print_polylines(in.planned.segments, 3000);
    html += render_profile_svg(profile, s.axes_to, pose);
  }
  html += "</div>\n<figcaption>What <code>maam-profile render</code> draws: front and side views of the machine frame, "
          "platform (blue-grey), head (orange), further machine parts (grey), the rotary axes (red dashes), the part frame's "
          "axes (X orange, Y green, Z blue) and the tip (red dot); in the planned pose the print (blue) rides with the "
          "part.</figcaption>\n</figure>\n";
  html += lists_section(v);
  html += "<footer><p class=\"sub\">Every number on this page is read from the JSON report written with it; the figures draw "
          "the re-read segments those numbers were counted from.</p></footer>\n</body>\n</html>\n";
  return html;
}

}  // namespace maam
