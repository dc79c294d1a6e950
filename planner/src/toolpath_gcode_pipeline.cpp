// The pipeline for a tool-vector G-code file (maam-plan --input FILE.gcode): the whole file as
// one chunk through the converter the plugin runs, then the report.
#include <cmath>
#include <fstream>
#include <iterator>
#include <numeric>
#include <nlohmann/json.hpp>
#include <sstream>

#include "maam/error.hpp"
#include "maam/gcode/controller_timing.hpp"
#include "maam/pipeline.hpp"
#include "maam/version.hpp"
#include "report/collision_report.hpp"

namespace maam {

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
  ToolpathGcodeRun run =
      convert_toolpath_gcode_file(text, profile, settings, options.input.string(), std::move(meshes), share, host);
  if (options.progress) options.progress("checking", 0.0);
  PipelineResult result;
  result.gcode = std::move(run.gcode);
  result.report_json = std::move(run.report_json);
  result.waypoints_read = run.report.waypoints;
  result.summary.toolpaths = run.report.toolpaths;
  result.summary.waypoints_planned = run.report.waypoints;
  result.summary.breaks = run.report.break_list;
  result.summary.collision = run.report.collision_summary;
  std::istringstream again(result.gcode);
  try {
    result.executed = execute_gcode(again, profile);
  } catch (const InputError&) {
    // pass-through lines the re-reader does not model (G91 end code): the report says so
  }
  return result;
}

ToolpathGcodeRun convert_toolpath_gcode_file(const std::string& text, const MachineProfile& profile,
                                             const PlannerSettings& settings, const std::string& source_name,
                                             std::optional<CollisionMeshes> collision,
                                             const std::function<void(double share)>& progress,
                                             const HostSettings& host) {
  ToolpathGcodeConverter converter(profile, settings, std::move(collision), host);
  if (progress && !text.empty())
    converter.set_progress([&](std::size_t done) { progress(double(done) / double(text.size())); });
  ToolpathGcodeRun run;
  run.gcode = converter.convert(text);
  run.report = converter.report();
  using json = nlohmann::ordered_json;
  json notes = json::array();
  for (const ConverterNote& n : run.report.notes) notes.push_back({{"line", n.line}, {"message", n.message}});
  json executed;
  try {
    std::istringstream in(run.gcode);
    ExecutionOptions keep;
    keep.keep_segments = true;
    keep.keep_moves = profile.controller == Controller::linuxcnc;
    const ExecutionStats e = execute_gcode(in, profile, keep);
    executed = {{"extruding_segments", e.extruding_segments},
                {"below_band", e.below_band},
                {"above_band", e.above_band},
                {"out_of_band_share", e.out_of_band_share()},
                {"print_time_s", e.print_time_s},
                {"filament_mm", e.filament_mm}};
    if (!e.segments.empty()) {
      // Where the material went, in the part frame: shows the host's coordinates were placed.
      Vec3 lo = e.segments.front().to_mm, hi = lo;
      for (const ExecutedSegment& g : e.segments) {
        lo = lo.cwiseMin(g.from_mm).cwiseMin(g.to_mm);
        hi = hi.cwiseMax(g.from_mm).cwiseMax(g.to_mm);
      }
      executed["extruded_extent_mm"] = {{"min", {lo.x(), lo.y(), lo.z()}}, {"max", {hi.x(), hi.y(), hi.z()}}};
      executed["lowest_above_platform_mm"] = lo.z() - profile.platform_top_part_z_mm();
    }
    if (keep.keep_moves) {
      const std::vector<double> times = linuxcnc_move_times(e.executed_moves, profile);
      executed["linuxcnc"] = {{"note", "LinuxCNC 2.9's trajectory planner modelled per 1 ms servo cycle (G64)"},
                              {"print_time_s", std::accumulate(times.begin(), times.end(), 0.0)}};
    }
  } catch (const InputError& e) {
    executed = {{"error", std::string("the output cannot be re-read: ") + e.what()}};
  }
  json report;
  report["program"] = {{"name", "maam-plan"}, {"version", version()}};
  report["input"] = {{"file", source_name}, {"dialect", "part-frame tool-vector G-code"}, {"lines", run.report.lines}};
  if (!host.empty()) {
    const Vec3 o = host_offset_mm(host, profile);
    report["input"]["host"] = {{"settings", describe_host_settings(host, profile)},
                               {"part_offset_mm", {o.x(), o.y(), o.z()}}};
  }
  report["machine"] = {{"name", profile.name}, {"dialect", to_string(profile.dialect)}};
  report["settings"] = {{"singular_angle_deg", std::round(rad_to_deg(settings.singular_angle_rad) * 1e9) / 1e9},
                        {"target_speed_mm_s", settings.target_speed_mm_s}};
  if (run.report.collision) {
    const ConverterReport& r = run.report;
    json unavoidable = json::array();
    for (const CollisionRecord& u : r.collision_summary.unavoidable)
      unavoidable.push_back({{"layer", u.layer}, {"line", u.waypoint_id}, {"penetration_mm", u.penetration_mm},
                             {"skipped", u.skipped}});
    const CollisionModelFacts facts{r.head_hull_vertices, profile.tip_clearance_mm, r.head_bounding_radius_mm,
                                    r.beads, r.platform_triangles, r.sweep_inflation_mm};
    report["collision"] = collision_json(r.collision_stats, r.collision_summary, facts, std::move(unavoidable),
                                         "each unit is checked against the platform and every bead printed before it");
  } else {
    report["collision"] = {{"enabled", false}, {"note", "collision checking was off"}};
  }
  report["units"] = run.report.units;
  report["toolpaths"] = run.report.toolpaths;
  report["waypoints"] = run.report.waypoints;
  report["segments"] = {{"printed", run.report.printed_segments}, {"not_printed", run.report.skipped_segments}};
  report["breaks"] = run.report.breaks;
  report["singular_waypoints"] = run.report.singular_waypoints;
  report["travels"] = run.report.travels;
  report["notes"] = notes;
  report["executed"] = executed;
  report["planned_print_time_s"] = run.report.planned_time_s;
  if (run.report.host_estimate_s) report["host_estimate_s"] = *run.report.host_estimate_s;
  report["timings_s"] = {{"collision_setup", run.report.collision_setup_s}, {"plan", run.report.plan_s}};
  run.report_json = report.dump(2);
  return run;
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
