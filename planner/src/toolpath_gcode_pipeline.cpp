// The pipeline for a tool-vector G-code file (maam-plan --input FILE.gcode): the whole file as
// one chunk through the converter the plugin runs, then the report.
#include <cmath>
#include <fstream>
#include <functional>
#include <optional>
#include <iterator>
#include <nlohmann/json.hpp>
#include <sstream>

#include "maam/error.hpp"
#include "maam/gcode/controller_timing.hpp"
#include "maam/pipeline.hpp"
#include "maam/version.hpp"
#include "report/collision_report.hpp"
#include "report/execution_report.hpp"
#include "report/plan_page.hpp"
#include "report/singular_report.hpp"

namespace maam {
namespace {

using json = nlohmann::ordered_json;

//! One strategy's run of the converter over the whole file, and its output re-read.
struct Conversion {
  ToolpathGcodeRun run;                   //!< report_json not yet filled
  ExecutionStats executed;                //!< with the extruding segments kept
  std::optional<double> linuxcnc_time_s;  //!< LinuxCNC profiles: its trajectory planner's time, modelled
  std::optional<std::string> reread_error;
};

//! The written G-code re-read as the firmware runs it, with the profile the converter wrote for.
void reread(Conversion& c, const MachineProfile& profile) {
  try {
    std::istringstream in(c.run.gcode);
    ExecutionOptions keep;
    keep.keep_segments = true;
    keep.keep_moves = profile.controller == Controller::linuxcnc;
    c.executed = execute_gcode(in, profile, keep);
    c.linuxcnc_time_s = take_linuxcnc_time_s(c.executed, profile);
  } catch (const InputError& e) {
    // pass-through lines the re-reader does not model (G91 end code): the report says so
    c.reread_error = e.what();
  }
}

Conversion convert(const std::string& text, const MachineProfile& profile, const PlannerSettings& settings,
                   std::optional<CollisionMeshes> collision, const std::function<void(double share)>& progress,
                   const HostSettings& host, bool keep_printed_ends) {
  ToolpathGcodeConverter converter(profile, settings, std::move(collision), host);
  converter.keep_printed_ends(keep_printed_ends);
  if (progress && !text.empty())
    converter.set_progress([&](std::size_t done) { progress(double(done) / double(text.size())); });
  Conversion c;
  c.run.gcode = converter.convert(text);
  c.run.report = converter.report();
  reread(c, converter.profile());
  return c;
}

json executed_json(const Conversion& c, const MachineProfile& profile) {
  if (c.reread_error) return {{"error", "the output cannot be re-read: " + *c.reread_error}};
  json executed = execution_json(c.executed, profile, c.linuxcnc_time_s);
  const std::vector<ExecutedSegment>& segments = c.executed.segments;
  if (!segments.empty()) {
    // Where the material went, in the part frame: shows the host's coordinates were placed.
    Vec3 lo = segments.front().to_mm, hi = lo;
    for (const ExecutedSegment& g : segments) {
      lo = lo.cwiseMin(g.from_mm).cwiseMin(g.to_mm);
      hi = hi.cwiseMax(g.from_mm).cwiseMax(g.to_mm);
    }
    executed["extruded_extent_mm"] = {{"min", {lo.x(), lo.y(), lo.z()}}, {"max", {hi.x(), hi.y(), hi.z()}}};
    executed["lowest_above_platform_mm"] = lo.z() - profile.platform_top_part_z_mm();
  }
  return executed;
}

json report_of(const Conversion& c, const ToolpathGcodeReportContext& context) {
  const MachineProfile& profile = *context.profile;
  const PlannerSettings& settings = context.settings;
  const HostSettings& host = context.host;
  const ConverterReport& r = c.run.report;
  json notes = json::array();
  for (const ConverterNote& n : r.notes) notes.push_back({{"line", n.line}, {"message", n.message}});
  json report;
  report["program"] = {{"name", context.program}, {"version", version()}};
  if (!context.command_line.empty()) report["program"]["command_line"] = context.command_line;
  report["input"] = {{context.source_is_slice ? "slice" : "file", context.source_name},
                     {"dialect", "part-frame tool-vector G-code"},
                     {"lines", r.lines}};
  if (!host.empty()) {
    const Vec3 o = host_offset_mm(host, profile);
    report["input"]["host"] = {{"settings", describe_host_settings(host, profile)},
                               {"part_offset_mm", {o.x(), o.y(), o.z()}}};
  }
  report["machine"] = {{"name", profile.name}, {"dialect", to_string(profile.dialect)}};
  report["settings"] = {{"strategy", settings.strategy == Strategy::baseline ? "baseline" : "singularity_aware"},
                        {"singular_angle_deg", std::round(rad_to_deg(settings.singular_angle_rad) * 1e9) / 1e9},
                        {"target_speed_mm_s", settings.target_speed_mm_s}};
  // Places are input lines; layers the ';LAYER:' numbers.
  if (r.collision) {
    json unavoidable = json::array();
    for (const CollisionRecord& u : r.collision_summary.unavoidable)
      unavoidable.push_back({{"layer", u.layer}, {"line", u.waypoint_id}, {"penetration_mm", u.penetration_mm},
                             {"skipped", u.skipped}});
    const auto layer_index = [](std::size_t layer) { return json(layer); };
    const CollisionModelFacts facts{r.head_hull_vertices, profile.tip_clearance_mm, r.head_bounding_radius_mm,
                                    r.beads, r.platform_triangles, r.sweep_inflation_mm};
    report["collision"] = collision_json(r.collision_stats, r.collision_summary, facts, std::move(unavoidable),
                                         layer_index, "line", "each unit is checked against the platform and every bead printed before it");
  } else {
    report["collision"] = {{"enabled", false}, {"note", "collision checking was off"}};
  }
  report["units"] = r.units;
  report["toolpaths"] = r.toolpaths;
  report["waypoints"] = r.waypoints;
  report["segments"] = {{"printed", r.printed_segments}, {"not_printed", r.skipped_segments}};
  json not_printed = json::array();
  for (const SkippedWaypoint& s : r.not_printed) {
    json e = {{"line", s.line}, {"reason", s.reason}};
    if (s.position_mm) e["position_mm"] = {s.position_mm->x(), s.position_mm->y(), s.position_mm->z()};
    not_printed.push_back(std::move(e));
  }
  report["not_printed_list"] = std::move(not_printed);
  report["breaks"] = r.breaks;
  json breaks = json::array();
  for (const BreakRecord& b : r.break_list)
    breaks.push_back({{"layer", b.layer}, {"line", b.waypoint_id}, {"tip_speed_mm_s", b.tip_speed_mm_s}});
  report["break_list"] = std::move(breaks);
  report["singular_waypoints"] = r.singular_waypoints;
  report["singular"] = singular_json(r.singular_waypoints, r.rate_shaped_waypoints, r.singular_runs,
                                     [](std::size_t layer) { return json(layer); }, "first_line", "last_line");
  report["travels"] = r.travels;
  report["notes"] = notes;
  report["executed"] = executed_json(c, profile);
  report["planned_print_time_s"] = r.planned_time_s;
  if (r.host_estimate_s) report["host_estimate_s"] = *r.host_estimate_s;
  report["timings_s"] = {{"collision_setup", r.collision_setup_s}, {"plan", r.plan_s}};
  return report;
}

//! The report's before/after block, when both strategies' outputs could be re-read.
void compare(json& report, const Conversion& planned, const Conversion* base, const MachineProfile& profile) {
  if (!base || planned.reread_error || base->reread_error) return;
  report["before_after"] = {{"baseline", execution_json(base->executed, profile, base->linuxcnc_time_s)},
                            {"planned", execution_json(planned.executed, profile, planned.linuxcnc_time_s)},
                            {"baseline_breaks", base->run.report.breaks}};
}

//! The HTML page; takes the runs' segments.
std::string page_of(const json& report, Conversion& planned, Conversion* base, const MachineProfile& profile) {
  PlanPageInput page;
  page.report = &report;
  page.profile = &profile;
  page.planned.segments = std::move(planned.executed.segments);
  for (const PrintedEnd& e : planned.run.report.printed_ends) page.planned.ends.push_back({e.tip_mm, e.line});
  if (base) page.baseline = PrintTrace{std::move(base->executed.segments), {}};
  return plan_page_html(page);
}

}  // namespace

PipelineResult run_toolpath_gcode_pipeline(const PipelineOptions& options) {
  const std::filesystem::path profile_file = resolve_machine_profile(options.machine);
  const MachineProfile profile = load_machine_profile(profile_file);
  PlannerSettings settings = planner_settings(options, profile);
  if (options.baseline_output) settings.strategy = Strategy::baseline;
  settings.variants.skip_unavoidable = options.skip_unavoidable_collisions;
  std::ifstream in(options.input, std::ios::binary);
  if (!in) throw InputError(options.input.string(), "cannot open the G-code file; check the path");
  std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  // As for a waypoint folder: collision checking serves the planned strategy, not the baseline.
  std::optional<CollisionMeshes> meshes;
  if (options.collision && !options.baseline_output) meshes = load_collision_meshes(profile);
  std::function<void(double)> share;
  if (options.progress) {
    options.progress("planning", 0.0);
    share = [&](double s) { options.progress("planning", s); };
  }
  HostSettings host;
  if (!options.host_settings.empty()) {
    host = read_host_settings(load_host_settings_file(options.host_settings));
    for (const std::string& p : host.problems) throw InputError(options.host_settings.string(), p);
  }
  Conversion main = convert(text, profile, settings, std::move(meshes), share, host, options.report_html);
  if (options.progress) options.progress("checking", 0.0);
  // The comparison strategy, as for a waypoint folder: planned without collision checking.
  std::optional<Conversion> other;
  if (options.compare_baseline) {
    PlannerSettings other_settings = planner_settings(options, profile);
    other_settings.strategy = options.baseline_output ? Strategy::singularity_aware : Strategy::baseline;
    other = convert(text, profile, other_settings, std::nullopt, {}, host, options.report_html && options.baseline_output);
  }
  const OutputCheck output_check = require_valid_output(main.run.gcode, profile);
  ToolpathGcodeReportContext context;
  context.profile = &profile;
  context.settings = settings;
  context.host = host;
  context.source_name = options.input.string();
  context.command_line = options.command_line;
  json report = report_of(main, context);
  report["output_check"] = output_check_json(output_check);
  Conversion* planned = &main;
  Conversion* base = other ? &*other : nullptr;
  if (options.baseline_output) std::swap(planned, base);
  if (!planned) std::swap(planned, base);  // the baseline written alone
  compare(report, *planned, base, profile);

  PipelineResult result;
  result.report_json = report.dump(2);
  if (options.report_html) result.report_html = page_of(report, *planned, base, profile);
  main.executed.segments.clear();
  result.gcode = std::move(main.run.gcode);
  result.waypoints_read = main.run.report.waypoints;
  result.summary.toolpaths = main.run.report.toolpaths;
  result.summary.waypoints_planned = main.run.report.waypoints;
  result.summary.breaks = main.run.report.break_list;
  result.summary.collision = main.run.report.collision_summary;
  result.executed = std::move(main.executed);
  return result;
}

ToolpathGcodeRun convert_toolpath_gcode_file(const std::string& text, const MachineProfile& profile,
                                             const PlannerSettings& settings, const std::string& source_name,
                                             std::optional<CollisionMeshes> collision,
                                             const std::function<void(double share)>& progress,
                                             const HostSettings& host) {
  Conversion c = convert(text, profile, settings, std::move(collision), progress, host, false);
  ToolpathGcodeReportContext context;
  context.profile = &profile;
  context.settings = settings;
  context.host = host;
  context.source_name = source_name;
  c.run.report_json = report_of(c, context).dump(2);
  return std::move(c.run);
}

ToolpathGcodeReport report_toolpath_gcode(ConvertedGcode planned, std::optional<ConvertedGcode> baseline,
                                          const ToolpathGcodeReportContext& context) {
  const MachineProfile& profile = *context.profile;
  Conversion main;
  main.run.gcode = std::move(planned.gcode);
  main.run.report = std::move(planned.report);
  reread(main, profile);
  std::optional<Conversion> other;
  if (baseline) {
    other.emplace();
    other->run.gcode = std::move(baseline->gcode);
    other->run.report = std::move(baseline->report);
    reread(*other, profile);
  }
  json report = report_of(main, context);
  compare(report, main, other ? &*other : nullptr, profile);
  ToolpathGcodeReport result;
  result.json = report.dump(2);
  if (context.html) result.html = page_of(report, main, other ? &*other : nullptr, profile);
  return result;
}

std::map<std::string, std::string> load_host_settings_file(const std::filesystem::path& file) {
  std::ifstream in(file, std::ios::binary);
  if (!in) throw InputError(file.string(), "cannot open the host settings file; check the path");
  nlohmann::json j;
  try {
    in >> j;
  } catch (const nlohmann::json::exception& e) {
    throw InputError(file.string(), std::string("not JSON: ") + e.what());
  }
  if (!j.is_object()) throw InputError(file.string(), "must be a JSON object of setting names and values");
  std::map<std::string, std::string> values;
  for (const auto& [key, v] : j.items()) {
    // As the slicer writes them: "True"/"False", numbers as text.
    if (v.is_string()) values[key] = v.get<std::string>();
    else if (v.is_boolean()) values[key] = v.get<bool>() ? "True" : "False";
    else if (v.is_number()) values[key] = v.dump();
    else throw InputError(file.string() + ": " + key, "must be text, a number or true/false");
  }
  return values;
}

}  // namespace maam
