#include "maam/pipeline.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <future>
#include <memory>
#include <nlohmann/json.hpp>
#include <optional>
#include <sstream>
#include <thread>

#include <fmt/format.h>

#include "maam/collision/collision_fast.hpp"
#include "maam/collision/collision_model.hpp"
#include "maam/error.hpp"
#include "maam/gcode/controller_timing.hpp"
#include "maam/gcode/gcode_writer.hpp"
#include "maam/gcode/output_check.hpp"
#include "maam/io/layer_thickness.hpp"
#include "maam/io/memory_streams.hpp"
#include "maam/plan/collision_count.hpp"
#include "maam/report/pose_check.hpp"
#include "maam/toolpath_gcode_converter.hpp"
#include "maam/version.hpp"
#include "parallel_checkers.hpp"
#include "report/collision_report.hpp"
#include "report/execution_report.hpp"
#include "report/plan_page.hpp"
#include "report/singular_report.hpp"
#include "report/pose_check_report.hpp"
#include "report/resident_memory.hpp"

namespace maam {
namespace {

using Clock = std::chrono::steady_clock;
using json = nlohmann::ordered_json;

//! Above this share of waypoints below the platform the input is refused instead.
constexpr double kBelowPlatformLimit = 0.1;

//! Waypoints below the platform top cannot be printed (the nozzle would be inside the platform):
//! they are listed as not printed and their toolpaths split around them. Returns the lowest z.
std::optional<double> drop_below_platform(PrintJob& job, double top_z_mm) {
  constexpr double kTolerance_mm = 1e-3;
  std::optional<double> lowest;
  for (Layer& layer : job.layers) {
    std::vector<Toolpath> kept;
    for (Toolpath& path : layer.toolpaths) {
      Toolpath piece;
      for (Waypoint& w : path.waypoints) {
        if (w.position_mm.z() >= top_z_mm - kTolerance_mm) {
          piece.waypoints.push_back(w);
          continue;
        }
        lowest = std::min(lowest.value_or(w.position_mm.z()), w.position_mm.z());
        job.skipped.push_back({layer.source.string(), w.source_line, w.id,
                               fmt::format("below the platform top (z {:.3f} mm < {:.3f} mm): the nozzle would be "
                                           "inside the platform",
                                           w.position_mm.z(), top_z_mm),
                               w.position_mm});
        if (!piece.waypoints.empty()) kept.push_back(std::move(piece)), piece = {};
      }
      if (!piece.waypoints.empty()) kept.push_back(std::move(piece));
    }
    layer.toolpaths = std::move(kept);
  }
  return lowest;
}

double seconds_since(Clock::time_point t0) {
  return std::chrono::duration<double>(Clock::now() - t0).count();
}

//! Resident memory after a stage [MiB], or nothing where the system does not tell.
std::optional<double> resident_mib() {
  const auto memory = resident_memory();
  return memory ? std::optional<double>(memory->now_mib) : std::nullopt;
}

struct StrategyOutput {
  PlanResult plan;                        //!< its trajectory only when the page needs it
  std::string gcode;                      //!< when kept as text (StrategyRun::keep_text)
  WriteStats written;
  ExecutionStats executed;
  std::optional<double> linuxcnc_time_s;  //!< LinuxCNC profiles: its trajectory planner's time, modelled
  std::size_t extruding_segments_planned = 0;
  std::optional<PoseCheck> poses;         //!< the written strategy: its poses against the plan
  std::optional<OutputCheck> output_check;  //!< and its last check
  double plan_s = 0, write_s = 0, verify_s = 0;
  std::optional<double> plan_mib;         //!< resident when planned (and written, and re-read)
  std::optional<CollisionCount> collisions;  //!< its poses and sweeps checked (the comparison, when asked)
};

//! What becomes of a strategy's G-code as it is planned. Each toolpath's paths are written when
//! planned, and the written lines are executed (and checked) as they go out, so the print is
//! never held as a trajectory or as text unless asked for.
struct StrategyRun {
  std::ostream* out = nullptr;            //!< the text goes there; null: kept or dropped
  bool keep_text = false;                 //!< without `out`: kept in StrategyOutput::gcode
  bool checks = false;                    //!< the pose check and the output check (the written strategy)
  bool keep_segments = false;             //!< the page's figures: segments and the trajectory kept
  TrajectoryCollisionCounter* collisions = nullptr;  //!< set: every path's poses and sweeps counted
};

using Progress = std::function<void(const char* stage, double share)>;

void report_progress(const Progress& progress, const char* stage, double share) {
  if (progress) progress(stage, share);
}

StrategyOutput plan_write_verify(const PrintJob& job, const MachineProfile& profile, PlannerSettings settings,
                                 const std::vector<std::string>& header, const StrategyRun& run) {
  StrategyOutput out;
  const auto t_start = Clock::now();
  std::optional<PoseChecker> poses;
  std::optional<OutputChecker> output;
  if (run.checks) poses.emplace(profile), output.emplace(profile);
  ExecutionOptions keep;
  keep.keep_segments = run.keep_segments;
  keep.keep_moves = profile.controller == Controller::linuxcnc;
  if (poses) keep.on_move_end = [&poses](const MoveEnd& m) { poses->add_move(m); };
  LineExecutor executor(profile, std::move(keep));

  StringSink kept_text(out.gcode);
  if (!run.out && run.keep_text) out.gcode.reserve(72 * (job.waypoint_count() + 8) + 4096);  // a line is about 70 bytes
  std::streambuf* downstream = run.out ? run.out->rdbuf() : run.keep_text ? &kept_text : nullptr;
  double verify_s = 0.0;
  LineSink lines(
      [&](std::string_view block) {
        const auto t = Clock::now();
        for_each_line(block, [&](std::string_view line) {
          executor.line(line);
          if (output) output->line(line);
        });
        verify_s += seconds_since(t);
      },
      downstream);
  std::ostream text(&lines);
  std::vector<std::string> layer_names;
  for (const Layer& layer : job.layers) layer_names.push_back(layer.name);
  GcodeWriter writer(text, profile, std::move(layer_names), header);

  std::vector<TrajectoryPath> kept_paths;
  double handed_s = 0.0;  // writing and re-reading, inside the planner's hand-over
  settings.paths_planned = [&](std::vector<TrajectoryPath>& paths) {
    const auto t = Clock::now();
    for (TrajectoryPath& path : paths) {
      if (path.points.size() > 1) out.extruding_segments_planned += path.points.size() - 1;
      if (poses) poses->add_path(path);
      if (run.collisions) run.collisions->path(path);
      writer.path(path);
      if (run.keep_segments) kept_paths.push_back(std::move(path));
    }
    handed_s += seconds_since(t);
  };
  out.plan = plan(job, profile, settings);
  const double planned_s = seconds_since(t_start);
  const auto t_finish = Clock::now();
  out.written = writer.finish();
  text.flush();
  lines.finish();
  if (!lines.passed_on()) throw std::runtime_error("the G-code could not be written out whole (disk full?)");
  out.executed = executor.finish();
  out.linuxcnc_time_s = take_linuxcnc_time_s(out.executed, profile);
  if (poses) out.poses = poses->finish();
  if (output) out.output_check = output->finish();
  out.plan.trajectory.paths = std::move(kept_paths);
  const double finish_s = seconds_since(t_finish);
  out.verify_s = verify_s;
  out.write_s = handed_s + finish_s - verify_s;
  out.plan_s = planned_s - handed_s;
  out.plan_mib = resident_mib();
  if (run.collisions) out.collisions = run.collisions->count();
  return out;
}

//! The machine profile the options name, read once.
struct LoadedMachine {
  std::filesystem::path file;
  MachineProfile profile;
};

//! The waypoint folder as a job; waypoints below the platform top are listed as not printed, and
//! too many of them refuse the input.
PrintJob read_job(const PipelineOptions& options, const MachineProfile& profile, std::vector<std::string>& warnings) {
  WaypointReaderOptions reader;
  reader.up_axis = options.up_axis;
  reader.default_width_mm = profile.default_width_mm;
  PrintJob job = read_waypoint_folder(options.input, reader);
  if (!job.files_not_read.empty())
    warnings.push_back(fmt::format("{} .txt file(s) in {} are not named as layer files and were not read (first: {}); "
                                   "name a layer N.txt, or NS.txt for support, N its place in print order",
                                   job.files_not_read.size(), options.input.string(), job.files_not_read.front()));
  const std::size_t kept_on_reading = job.waypoint_count(), skipped_on_reading = job.skipped.size();
  const auto lowest = drop_below_platform(job, profile.platform_top_part_z_mm());
  if (!lowest) return job;
  const std::size_t below = job.skipped.size() - skipped_on_reading;
  const std::string lowest_z = fmt::format("lowest z {:.3f} mm in the part frame", *lowest);
  const std::string hint = options.up_axis == UpAxis::z ? "if the model's up axis is y, plan with --up-axis y" : "";
  // Many below: the model is on its side or off the platform, and planning it would only list
  // collisions. A few: they are left out and listed.
  if (double(below) > kBelowPlatformLimit * double(kept_on_reading))
    throw InputError(options.input.string(),
                     fmt::format("{} of {} waypoints ({:.0f}%) lie below the platform top ({}): {}", below,
                                 kept_on_reading, 100.0 * double(below) / double(kept_on_reading), lowest_z,
                                 hint.empty() ? "move the model onto the platform" : hint + ", or move the model onto the platform"));
  const std::string where = fmt::format("{} waypoints lie below the platform top ({})", below, lowest_z);
  warnings.push_back(where + " and are not printed" + (hint.empty() ? "" : "; " + hint));
  return job;
}

//! Layer thickness per waypoint, measured to the layer surfaces beside the waypoint folder
//! (<model>/waypoint and <model>/layer) when they exist.
ThicknessStats derive_thickness(PrintJob& job, const PipelineOptions& options, const MachineProfile& profile) {
  ThicknessOptions thickness;
  std::filesystem::path folder = std::filesystem::absolute(options.input).lexically_normal();
  if (folder.filename().empty()) folder = folder.parent_path();  // "dir/" names dir
  const std::filesystem::path layers_beside = folder.parent_path() / "layer";
  if (std::filesystem::is_directory(layers_beside)) thickness.layer_folder = layers_beside;
  thickness.platform_z_mm = profile.platform_top_part_z_mm();
  thickness.min_mm = profile.thickness_min_mm;
  thickness.max_mm = profile.thickness_max_mm;
  thickness.threads = options.threads;
  return assign_layer_thickness(job, thickness, options.up_axis == UpAxis::y);
}

std::vector<std::string> gcode_header(const PipelineOptions& options, const LoadedMachine& machine,
                                      const PlannerSettings& settings) {
  const MachineProfile& profile = machine.profile;
  std::vector<std::string> header{
      fmt::format("generated by maam-plan {}", version()),
      fmt::format("machine profile: {} ({})", profile.name, machine.file.filename().string()),
      fmt::format("dialect: {}", to_string(profile.dialect)),
      fmt::format("strategy: {}", options.baseline_output ? "baseline" : "singularity-aware"),
      fmt::format("singular angle: {:.3f} deg, target tip speed: {:.3f} mm/s, band: [{:.3f}, {:.3f}] mm/s",
                  rad_to_deg(settings.singular_angle_rad), settings.target_speed_mm_s,
                  profile.tip_speed_min_mm_s, profile.tip_speed_max_mm_s),
      options.collision ? "collision checking: on (Embree distance and ray queries, FCL exact)" : "collision checking: off",
  };
  if (!options.command_line.empty()) header.push_back("command: " + options.command_line);
  return header;
}

//! The collision stage of the written strategy: the model of everything printed, its checker and
//! one sibling per further core sharing the checker's scenes.
struct CollisionStage {
  std::unique_ptr<CollisionModel> model;
  std::unique_ptr<FastCollisionChecker> checker;
  std::vector<FastCollisionChecker> siblings;  //!< filled by attach_checkers

  CollisionStats stats() const {
    CollisionStats total = checker->stats();
    for (const FastCollisionChecker& s : siblings) total += s.stats();
    return total;
  }
};

CollisionStage set_up_collision(const MachineProfile& profile, const PrintJob& job) {
  CollisionStage stage;
  const CollisionMeshes meshes = load_collision_meshes(profile);
  stage.model = std::make_unique<CollisionModel>(profile, meshes, job);
  stage.checker = std::make_unique<FastCollisionChecker>(*stage.model);
  return stage;
}

//! Both strategies planned, written and re-read.
struct StrategyOutputs {
  StrategyOutput main;
  std::optional<StrategyOutput> other;    //!< the comparison strategy, when asked for
};

StrategyOutputs plan_strategies(const PipelineOptions& options, const PrintJob& job, const MachineProfile& profile,
                                const PlannerSettings& main_settings, const PlannerSettings& other_settings,
                                const std::vector<std::string>& header, unsigned threads,
                                const std::optional<CollisionStage>& collision) {
  // The comparison runs beside the main plan; both only read the job. Its text is measured as it
  // is written and not kept. Its collisions are counted on the plan's scenes, which hold one layer's
  // view at a time: then it runs after the plan.
  const bool count = options.compare_baseline && options.compare_collisions && collision;
  const auto policy = threads > 1 && !count ? std::launch::async : std::launch::deferred;
  std::vector<FastCollisionChecker> counters;
  std::optional<TrajectoryCollisionCounter> counter;
  if (count) {
    std::vector<std::pair<const ValidityChecker*, const MotionValidator*>> pairs;
    for (unsigned k = 0; k < threads; ++k) counters.push_back(collision->checker->sibling());
    for (const FastCollisionChecker& c : counters) pairs.push_back({&c, &c});
    counter.emplace(std::move(pairs));
  }
  std::future<StrategyOutput> other;
  const StrategyRun other_run{.keep_segments = options.report_html, .collisions = counter ? &*counter : nullptr};
  if (options.compare_baseline)
    other = std::async(policy, [&] { return plan_write_verify(job, profile, other_settings, header, other_run); });
  StrategyOutputs out;
  report_progress(options.progress, "planning", 0.0);
  const StrategyRun main_run{.out = options.gcode_out, .keep_text = true, .checks = true,
                             .keep_segments = options.report_html};
  out.main = plan_write_verify(job, profile, main_settings, header, main_run);
  if (options.compare_baseline) out.other = other.get();
  return out;
}

//! Stage timings for the report.
struct StageTimes {
  double profile_s = 0, read_s = 0, thickness_s = 0, collision_setup_s = 0;
  std::optional<double> read_mib, thickness_mib, collision_setup_mib;  //!< resident after each stage
};

//! Resident memory after each stage of the written strategy and the peak so far: the process's,
//! so a stage's figure includes what the comparison strategy holds beside it at that moment.
json memory_json(const StageTimes& times, const StrategyOutput& main_out) {
  json memory = json::object();
  double seen = 0.0;
  const auto add = [&](const char* stage, const std::optional<double>& mib) {
    if (!mib) return;
    memory[stage] = std::round(*mib * 10.0) / 10.0;
    seen = std::max(seen, *mib);
  };
  add("after_read", times.read_mib);
  add("after_thickness", times.thickness_mib);
  add("after_collision_setup", times.collision_setup_mib);
  add("after_plan_write_verify", main_out.plan_mib);
  // The kernel's resident count is approximate and its high-water mark is only brought up to date
  // at some events, so a figure read earlier can exceed the mark read now: the peak is at least
  // every figure read.
  if (const auto now = resident_memory()) memory["peak"] = std::round(std::max(now->peak_mib, seen) * 10.0) / 10.0;
  return memory;
}

//! Accounting: every waypoint read is printed or listed with its reason.
json waypoints_json(const PrintJob& job, const PlanSummary& summary) {
  json not_printed = json::array();
  auto with_position = [](json entry, const SkippedWaypoint& s) {
    if (s.position_mm) entry["position_mm"] = {s.position_mm->x(), s.position_mm->y(), s.position_mm->z()};
    return entry;
  };
  for (const SkippedWaypoint& s : job.skipped)
    not_printed.push_back(with_position({{"file", s.file}, {"line", s.line}, {"reason", s.reason}}, s));
  for (const SkippedWaypoint& s : summary.not_printed)
    not_printed.push_back(with_position({{"id", s.id}, {"line", s.line}, {"reason", s.reason}}, s));
  return {{"read", job.waypoints_read},
          {"kept", job.waypoint_count()},
          {"printed", summary.waypoints_planned},
          {"not_printed", job.skipped.size() + summary.not_printed.size()},
          {"duplicates_merged", job.duplicates_merged},
          {"not_printed_list", not_printed}};
}

json singular_section(const PrintJob& job, const PlanSummary& summary) {
  return singular_json(summary.singular_waypoints, summary.rate_shaped_waypoints, summary.singular_runs,
                       [&](std::size_t layer) { return json(job.layers[layer].name); }, "first_id", "last_id");
}

json breaks_json(const PrintJob& job, const PlanSummary& summary) {
  json breaks = json::array();
  for (const BreakRecord& b : summary.breaks)
    breaks.push_back({{"layer", job.layers[b.layer].name}, {"waypoint_id", b.waypoint_id},
                      {"tip_speed_mm_s", b.tip_speed_mm_s}});
  const std::size_t kept = job.waypoint_count();
  return {{"count", summary.breaks.size()},
          {"per_1000_waypoints", kept ? 1000.0 * double(summary.breaks.size()) / double(kept) : 0.0},
          {"list", breaks}};
}

json collision_section(const PipelineOptions& options, const PrintJob& job, const MachineProfile& profile,
                       const std::optional<CollisionStage>& collision, const PlanSummary& summary) {
  if (!collision) {
    if (options.collision)
      return {{"enabled", false}, {"note", "the written baseline strategy is planned without collision checking"}};
    return {{"enabled", false}, {"note", "collision checking was off (--no-collision)"}};
  }
  json unavoidable = json::array();
  for (const CollisionRecord& u : summary.collision.unavoidable)
    unavoidable.push_back({{"layer", job.layers[u.layer].name}, {"waypoint_id", u.waypoint_id},
                           {"penetration_mm", u.penetration_mm}, {"skipped", u.skipped}});
  const auto layer_name = [&](std::size_t layer) { return json(job.layers[layer].name); };
  const CollisionModel& model = *collision->model;
  const CollisionModelFacts facts{model.head().hull.vertices.size(), profile.tip_clearance_mm,
                                  model.head().bounding_radius_mm,   model.beads().size(),
                                  model.platform().size(),           model.settings().sweep_inflation_mm};
  return collision_json(collision->stats(), summary.collision, facts, std::move(unavoidable), layer_name, "waypoint_id",
                        "the comparison strategy is planned without collision checking");
}

json thickness_json(const ThicknessStats& stats, const MachineProfile& profile) {
  return {{"source", stats.source},
          {"rays", stats.rays},
          {"to_platform", stats.platform},
          {"clamped_low", stats.clamped_low},
          {"clamped_high", stats.clamped_high},
          {"range_mm", {profile.thickness_min_mm, profile.thickness_max_mm}},
          {"surfaces_loaded", stats.surfaces_loaded},
          {"triangles", stats.triangles}};
}

json gcode_json(const StrategyOutput& out) {
  return {{"lines", out.written.lines},
          {"extruding_segments_planned", out.extruding_segments_planned},
          {"travels", out.written.travels},
          {"tool_changes", out.written.tool_changes},
          {"planned_time_s", out.written.planned_time_s}};
}

json settings_json(const PipelineOptions& options, const PlannerSettings& settings) {
  return {{"strategy", options.baseline_output ? "baseline" : "singularity_aware"},
          {"singular_angle_deg", std::round(rad_to_deg(settings.singular_angle_rad) * 1e9) / 1e9},
          {"target_speed_mm_s", settings.target_speed_mm_s},
          {"smoothing", {{"weight", settings.smoothing.weight}, {"iterations", settings.smoothing.iterations}}},
          {"baseline_break_angle_deg", std::round(rad_to_deg(settings.baseline_break_angle_rad) * 1e9) / 1e9}};
}

//! Colliding poses and sweeps of both strategies, against the same checkers: the comparison's
//! counted over its whole print, the plan's as it printed them (unavoidable and colliding edges).
json before_after_collisions(const std::optional<CollisionStage>& collision,
                             const StrategyOutput& base, const PlanSummary& planned) {
  if (!collision) return {{"counted", false}, {"note", "collision checking was off"}};
  if (!base.collisions)
    return {{"counted", false}, {"note", "the comparison strategy's collisions are counted with --compare-collisions"}};
  const CollisionCount& c = *base.collisions;
  const std::size_t printed_colliding = std::size_t(std::count_if(
      planned.collision.unavoidable.begin(), planned.collision.unavoidable.end(),
      [](const CollisionRecord& u) { return !u.skipped; }));
  return {{"counted", true},
          {"baseline", {{"poses", c.poses}, {"colliding_poses", c.colliding_poses},
                        {"edges", c.edges}, {"colliding_edges", c.colliding_edges}}},
          {"planned", {{"colliding_poses", printed_colliding},
                       {"colliding_edges", planned.collision.colliding_edges_printed},
                       {"travels_unavoidable", planned.collision.travels_unavoidable.size()}}}};
}

//! The report of a waypoint-folder run, section by section in the order readers find them.
json build_report(const PipelineOptions& options, const LoadedMachine& machine, const PlannerSettings& settings,
                  const PrintJob& job, const std::vector<std::string>& warnings, const ThicknessStats& thickness,
                  const std::optional<CollisionStage>& collision, const StrategyOutputs& outputs,
                  const StageTimes& times, Clock::time_point t_start) {
  const MachineProfile& profile = machine.profile;
  const StrategyOutput& main_out = outputs.main;
  const PlanSummary& summary = main_out.plan.summary;
  json report;
  report["program"] = {{"name", "maam-plan"}, {"version", version()}};
  if (!options.command_line.empty()) report["program"]["command_line"] = options.command_line;
  report["input"] = {{"folder", options.input.string()},
                     {"up_axis", options.up_axis == UpAxis::y ? "y" : "z"},
                     {"layers", job.layers.size()},
                     {"support_layers", std::count_if(job.layers.begin(), job.layers.end(),
                                                      [](const Layer& l) { return l.support; })},
                     {"layers_flipped", job.layers_flipped},
                     {"files_not_read", job.files_not_read}};
  report["machine"] = {{"name", profile.name}, {"profile", machine.file.string()},
                       {"dialect", to_string(profile.dialect)}};
  report["settings"] = settings_json(options, settings);
  report["collision"] = collision_section(options, job, profile, collision, summary);
  report["waypoints"] = waypoints_json(job, summary);
  report["warnings"] = warnings;
  report["toolpaths"] = summary.toolpaths;
  report["thickness"] = thickness_json(thickness, profile);
  report["singular"] = singular_section(job, summary);
  report["breaks"] = breaks_json(job, summary);
  report["gcode"] = gcode_json(main_out);
  report["executed"] = execution_json(main_out.executed, profile, main_out.linuxcnc_time_s);
  if (outputs.other) {
    const StrategyOutput& base = options.baseline_output ? main_out : *outputs.other;
    const StrategyOutput& planned = options.baseline_output ? *outputs.other : main_out;
    report["before_after"] = {{"baseline", execution_json(base.executed, profile, base.linuxcnc_time_s)},
                              {"planned", execution_json(planned.executed, profile, planned.linuxcnc_time_s)},
                              {"baseline_breaks", base.plan.summary.breaks.size()},
                              {"collisions", before_after_collisions(collision, base, summary)}};
  }
  report["timings_s"] = {{"profile", times.profile_s},
                         {"read", times.read_s},
                         {"thickness", times.thickness_s},
                         {"collision_setup", times.collision_setup_s},
                         {"plan", main_out.plan_s},
                         {"write", main_out.write_s},
                         {"verify", main_out.verify_s},
                         {"total", seconds_since(t_start)}};
  report["memory_mib"] = memory_json(times, main_out);
  report["pose_check"] = pose_check_json(*main_out.poses);  // the written poses against the plan (FK)
  return report;
}

//! The HTML report from the report as written and the segments its counts came from.
std::string report_page(const json& report, const MachineProfile& profile, StrategyOutputs& outputs, bool baseline_written) {
  StrategyOutput* planned = &outputs.main;
  StrategyOutput* base = outputs.other ? &*outputs.other : nullptr;
  if (baseline_written) std::swap(planned, base);
  if (!planned) std::swap(planned, base);  // the baseline written alone: the page's one strategy
  PlanPageInput page;
  page.report = &report;
  page.profile = &profile;
  if (planned) {
    page.planned.segments = std::move(planned->executed.segments);
    page.planned.ends = trajectory_ends(planned->plan.trajectory);
  }
  if (base) page.baseline = PrintTrace{std::move(base->executed.segments), {}};
  return plan_page_html(page);
}

}  // namespace

PlannerSettings planner_settings(const PipelineOptions& options, const MachineProfile& profile) {
  PlannerSettings settings = PlannerSettings::from_profile(profile);
  if (options.singular_angle_deg) {
    const double a = *options.singular_angle_deg;
    if (!(a > 0.0 && a < 45.0))
      throw InputError("--singular-angle", fmt::format("{} deg is outside (0, 45); use a few degrees, e.g. 6", a));
    settings.singular_angle_rad = deg_to_rad(a);
  }
  if (options.target_speed_mm_s) {
    const double v = *options.target_speed_mm_s;
    if (!(v >= profile.tip_speed_min_mm_s && v <= profile.tip_speed_max_mm_s))
      throw InputError("--target-speed", fmt::format("{} mm/s is outside the profile's tip-speed band [{}, {}] mm/s",
                                                     v, profile.tip_speed_min_mm_s, profile.tip_speed_max_mm_s));
    settings.target_speed_mm_s = v;
    settings.singular_axis_rate = singular_axis_rate_settings(profile, v);
  }
  return settings;
}

PipelineResult run_pipeline(const PipelineOptions& options) {
  const auto t_start = Clock::now();
  if (is_toolpath_gcode_file(options.input)) {
    PipelineResult result = run_toolpath_gcode_pipeline(options);
    if (options.gcode_out) {
      options.gcode_out->write(result.gcode.data(), std::streamsize(result.gcode.size()));
      result.gcode.clear();
    }
    return result;
  }
  if (!options.host_settings.empty())
    throw InputError("--host-settings", "applies to G-code input only: a waypoint folder is in the part frame already");
  StageTimes times;

  report_progress(options.progress, "reading", 0.0);
  auto t = Clock::now();
  LoadedMachine machine;
  machine.file = resolve_machine_profile(options.machine);
  machine.profile = load_machine_profile(machine.file);
  const MachineProfile& profile = machine.profile;
  times.profile_s = seconds_since(t);
  const PlannerSettings settings = planner_settings(options, profile);

  t = Clock::now();
  std::vector<std::string> warnings;
  PrintJob job = read_job(options, profile, warnings);
  times.read_s = seconds_since(t);
  times.read_mib = resident_mib();

  report_progress(options.progress, "thickness", 0.0);
  t = Clock::now();
  const ThicknessStats thickness = derive_thickness(job, options, profile);
  times.thickness_s = seconds_since(t);
  times.thickness_mib = resident_mib();

  const std::vector<std::string> header = gcode_header(options, machine, settings);
  PlannerSettings main_settings = settings;
  main_settings.strategy = options.baseline_output ? Strategy::baseline : Strategy::singularity_aware;
  main_settings.variants.skip_unavoidable = options.skip_unavoidable_collisions;
  main_settings.check_travels = options.check_travels;
  if (options.progress) {
    const double total = double(std::max<std::size_t>(1, job.waypoint_count()));
    main_settings.progress = [&options, total](std::size_t done) { options.progress("planning", double(done) / total); };
  }
  PlannerSettings other_settings = settings;
  other_settings.strategy = options.baseline_output ? Strategy::singularity_aware : Strategy::baseline;

  // The collision stage serves the planned strategy; the comparison strategy stays as the paper
  // describes it, without collision checking.
  report_progress(options.progress, "collision set-up", 0.0);
  t = Clock::now();
  const unsigned threads = options.threads ? options.threads : std::max(1u, std::thread::hardware_concurrency());
  std::optional<CollisionStage> collision;
  if (options.collision && !options.baseline_output) {
    collision = set_up_collision(profile, job);
    attach_checkers(*collision->checker, threads, collision->siblings, main_settings);
  }
  times.collision_setup_s = seconds_since(t);
  times.collision_setup_mib = resident_mib();

  StrategyOutputs outputs =
      plan_strategies(options, job, profile, main_settings, other_settings, header, threads, collision);

  PipelineResult result;
  result.waypoints_read = job.waypoints_read;
  result.warnings = warnings;
  if (outputs.other) result.baseline = (options.baseline_output ? outputs.main : *outputs.other).executed;
  const OutputCheck& output_check = *outputs.main.output_check;
  if (!output_check.ok()) throw OutputRejected(output_check);
  json report = build_report(options, machine, settings, job, warnings, thickness, collision, outputs, times, t_start);
  report["output_check"] = output_check_json(output_check);
  result.report_json = report.dump(2);
  if (options.report_html) result.report_html = report_page(report, profile, outputs, options.baseline_output);
  result.gcode = std::move(outputs.main.gcode);
  result.executed = outputs.main.executed;
  result.summary = outputs.main.plan.summary;
  return result;
}

}  // namespace maam
