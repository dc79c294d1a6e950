#include "maam/toolpath_gcode_converter.hpp"

#include <algorithm>
#include <charconv>
#include <chrono>
#include <cmath>
#include <thread>

#include <fmt/format.h>

#include "maam/collision/collision_fast.hpp"
#include "maam/error.hpp"
#include "maam/gcode/output_check.hpp"
#include "maam/machine/feed.hpp"
#include "maam/machine/travel_route.hpp"
#include "maam/plan/travel_check.hpp"
#include "maam/version.hpp"
#include "parallel_checkers.hpp"

namespace maam {
namespace {

MachineProfile with_host_settings(MachineProfile profile, const HostSettings& host) {
  apply_host_settings(host, profile);
  return profile;
}

}  // namespace

ToolpathGcodeConverter::ToolpathGcodeConverter(MachineProfile profile, PlannerSettings settings,
                                               std::optional<CollisionMeshes> collision, const HostSettings& host)
    : profile_(with_host_settings(std::move(profile), host)), settings_(settings), chain_(profile_.chain()),
      words_(profile_, true), reader_(host_offset_mm(host, profile_)),
      host_description_(describe_host_settings(host, profile_)), collision_(std::move(collision)) {
  report_.collision = collision_.has_value();
  // The machine may stand anywhere when the host's file starts: the first move states every axis.
  words_.forget_pose();
}

Vec3 ToolpathGcodeConverter::offset() const {
  if (profile_.tools.empty()) return Vec3::Zero();
  const std::size_t t = tool_ >= 0 && std::size_t(tool_) < profile_.tools.size() ? std::size_t(tool_) : 0;
  return profile_.tools[t].offset_mm;
}

WrittenPose ToolpathGcodeConverter::pose_of(const AxisConfig& q) const { return words_.pose(q, offset()); }

//! The IK solution nearest the current axes (continuous axes unwrapped near them), in range.
std::optional<AxisConfig> ToolpathGcodeConverter::nearest_ik(const Vec3& tip, const Vec3& n) const {
  const int sa = chain_.singular_axis();
  const std::array<double, 2>& now = words_.current().axes.rotary_rad;
  const OrientationSolutions s = chain_.inverse_orientation(n, now[std::size_t(sa)]);
  std::optional<AxisConfig> best;
  double best_turn = 0.0;
  for (int k = 0; k < s.count; ++k) {
    std::array<std::vector<double>, 2> values;
    for (std::size_t a = 0; a < 2; ++a) {
      const RotaryAxis& axis = profile_.rotary[a];
      const double v = s.rotary_rad[std::size_t(k)][a];
      if (axis.continuous) {
        values[a].push_back(unwrap_near(v, now[a]));
        continue;
      }
      for (int turn = -2; turn <= 2; ++turn) {
        const double x = v + 2.0 * kPi * turn;
        if (x >= axis.min_rad - 1e-9 && x <= axis.max_rad + 1e-9) values[a].push_back(std::clamp(x, axis.min_rad, axis.max_rad));
      }
    }
    for (double r0 : values[0])
      for (double r1 : values[1]) {
        AxisConfig q;
        q.rotary_rad = {r0, r1};
        q.linear_mm = chain_.linear_for(tip, q.rotary_rad, offset());
        if (!profile_.linear_in_range(q.linear_mm)) continue;
        const double turn = std::abs(r0 - now[0]) + std::abs(r1 - now[1]);
        if (!best || turn < best_turn - 1e-12) {
          best = q;
          best_turn = turn;
        }
      }
  }
  return best;
}

void ToolpathGcodeConverter::note(std::string& out, std::size_t line, const std::string& message) {
  // Where: the layer, not the line number, which depends on where the host put its header.
  out += "; maam: ";
  out += layer_ < 0 ? std::string("before the first layer: ") : fmt::format("layer {}: ", layer_);
  for (char c : message) out += (c == '\n' || c == '\r') ? ' ' : c;
  out += '\n';
  report_.notes.push_back({line, message});
}

void ToolpathGcodeConverter::preamble(std::string& out, bool relative_e) {
  if (preamble_done_) return;
  preamble_done_ = true;
  out += fmt::format("; maam {}: machine axes for profile {} (dialect {}), singular angle {:.3f} deg, collision checking {}\n",
                     version(), profile_.name, to_string(profile_.dialect), rad_to_deg(settings_.singular_angle_rad),
                     collision_ ? "on (head and platform against the material printed before)" : "off");
  if (!host_description_.empty()) out += "; maam: " + host_description_ + "\n";
  out += "G90\n";
  // Marlin and the firmwares that follow it make E absolute again on G90: the host's mode is
  // restated (an extruder axis is absolute anyway).
  if (!profile_.extruder_is_axis()) out += relative_e ? "M83\n" : "M82\n";
  if (profile_.dialect == Dialect::inverse_time) out += "G93\n";
  else if (profile_.dialect != Dialect::marlin) out += "G94\n";
}

void ToolpathGcodeConverter::forget_pose() { words_.forget_pose(); }

void ToolpathGcodeConverter::write_move(std::string& out, const char* g, const WrittenPose& to, std::string_view e_text,
                                        double time_s) {
  const WrittenPose& cur = words_.current();
  std::optional<double> feed;
  // RS274 controllers run G0 as a rapid at the axis limits: an F there would only change the modal feed.
  if (g[1] != '0' || (profile_.dialect != Dialect::rs274 && profile_.dialect != Dialect::tcp)) {
    const double tip_len = profile_.dialect == Dialect::tcp ? (to.tip_mm - cur.tip_mm).norm() : 0.0;
    feed = feed_word(cur.axes, to.axes, tip_len, time_s, profile_);
  }
  words_.move(out, g, to, e_text, feed);
  out += '\n';
  report_.planned_time_s += time_s;
}

void ToolpathGcodeConverter::straight_travel(std::string& out, const AxisConfig& target) {
  const WrittenPose to = pose_of(target);
  const WrittenPose& cur = words_.current();
  if (words_.pose_known() && to.same_words(cur)) return;
  const double t = segment_time_s(cur.axes, to.axes, (to.tip_mm - cur.tip_mm).norm(),
                                  profile_.travel.travel_speed_mm_s, profile_);
  write_move(out, profile_.dialect == Dialect::inverse_time ? "G1" : "G0", to, {}, t);
}

//! Like the writer's travels: a large reorientation lifts along the nozzle and goes over the
//! part at the safe height; a small one moves straight. With collision checking, a known pose's
//! travel is checked against everything printed so far and re-routed as the planner re-routes.
void ToolpathGcodeConverter::travel(std::string& out, const AxisConfig& target) {
  ++report_.travels;
  const WrittenPose to = pose_of(target);
  const WrittenPose cur = words_.current();
  const bool known = words_.pose_known();
  if (known && to.same_words(cur)) return;
  const double safe_z = profile_.travel.safe_z_mm;
  if (known) {
    for (const AxisConfig& q : checked_travel(cur, to, target)) straight_travel(out, q);
    return;
  }
  AxisConfig above = to.axes;
  above.linear_mm = chain_.linear_for(to.tip_mm + profile_.travel.lift_mm * to.axis, to.axes.rotary_rad, offset());
  if (safe_z > 0.0) {  // only Z is trusted: lift it alone before anything turns
    AxisConfig up = above;
    up.linear_mm.z() = std::max(above.linear_mm.z(), safe_z);
    words_.lift_only(out, 2, safe_z, pose_of(up));
    out += '\n';
    AxisConfig over = above;
    over.linear_mm.z() = up.linear_mm.z();
    straight_travel(out, over);  // X/Y/rotaries still unknown: every word
  } else {
    straight_travel(out, above);
  }
  straight_travel(out, above);
  straight_travel(out, target);
}

std::vector<AxisConfig> ToolpathGcodeConverter::host_travel(const WrittenPose& cur, const WrittenPose& to,
                                                           const AxisConfig& target) const {
  std::vector<AxisConfig> poses;
  if (rotary_turn_rad(cur.axes, to.axes) > profile_.travel.reorient_threshold_rad) {
    AxisConfig lifted = cur.axes;
    lifted.linear_mm = chain_.linear_for(cur.tip_mm + profile_.travel.lift_mm * cur.axis, cur.axes.rotary_rad, offset());
    poses.push_back(lifted);
    AxisConfig above = to.axes;
    above.linear_mm = chain_.linear_for(to.tip_mm + profile_.travel.lift_mm * to.axis, to.axes.rotary_rad, offset());
    if (profile_.travel.safe_z_mm > 0.0) {
      AxisConfig up = pose_of(lifted).axes;  // from where the lift is written to end
      up.linear_mm.z() = std::max(up.linear_mm.z(), profile_.travel.safe_z_mm);
      poses.push_back(up);
      AxisConfig over = above;
      over.linear_mm.z() = std::max(up.linear_mm.z(), above.linear_mm.z());
      poses.push_back(over);
    }
    poses.push_back(above);
  }
  poses.push_back(target);
  return poses;
}

std::vector<AxisConfig> ToolpathGcodeConverter::checked_travel(const WrittenPose& cur, const WrittenPose& to,
                                                              const AxisConfig& target) {
  std::vector<AxisConfig> host = host_travel(cur, to, target);
  if (!collision_checker_) return host;
  CollisionSummary& summary = report_.collision_summary;
  ++summary.travels_checked;
  // What is printed so far: the model holds the current unit whole, the limit cuts it.
  Waypoint printed;
  printed.id = printed_id_;
  std::vector<TravelPose> host_poses;
  for (const AxisConfig& q : host) host_poses.push_back({q, tool_, std::nullopt});
  if (travel_free(*collision_checker_, printed, cur.axes, tool_, host_poses)) return host;
  ++summary.travels_colliding;
  // From or into a colliding pose (reported as such) no route is free.
  if (!collision_checker_->is_valid({&printed, cur.axes, printed_tool_}) ||
      !collision_checker_->is_valid({&printed, target, tool_})) {
    ++summary.travels_at_colliding_poses;
    return host;
  }
  // After the host's tool change the route rises with the nozzle that printed last, as the
  // planner's travels do, and the nozzle now selected comes into play at the height.
  if (const auto route = free_reroute(*collision_checker_, printed, chain_, profile_, cur.axes, printed_tool_, target, tool_)) {
    ++summary.travels_rerouted;
    std::vector<AxisConfig> axes;
    for (const TravelPose& p : travel_poses(chain_, profile_, cur.axes, printed_tool_, target, tool_, *route))
      axes.push_back(p.axes);
    return axes;
  }
  summary.travels_unavoidable.push_back({std::size_t(std::max(0L, layer_)), printed_line_});
  return host;
}

void ToolpathGcodeConverter::extrude_only(std::string& out, std::string_view e_text, double amount_mm, double speed_mm_s) {
  if (!(speed_mm_s > 0.0) || amount_mm == 0.0) return;
  const double t = std::abs(amount_mm) / speed_mm_s;
  words_.extrude(out, e_out(e_text, amount_mm), profile_.dialect == Dialect::inverse_time ? 60.0 / t : speed_mm_s * 60.0);
  out += '\n';
  report_.planned_time_s += t;
}

std::string ToolpathGcodeConverter::e_out(std::string_view e_text, double amount_mm) {
  if (!profile_.extruder_is_axis()) return std::string(e_text);
  return words_.extrusion(GcodeMoveWriter::units(amount_mm, kEDecimals, "extrusion"), kEDecimals);
}

std::string ToolpathGcodeConverter::e_word(double e_mm) const {
  std::string s;
  words_.append_number(s, GcodeMoveWriter::units(e_mm, kEDecimals, "extrusion"), kEDecimals);
  return s;
}

std::string ToolpathGcodeConverter::convert(std::string_view chunk, Deadline deadline) {
  std::string out;
  out.reserve(chunk.size() + chunk.size() / 2 + 256);
  std::size_t pos = 0;
  try {
    while (pos < chunk.size()) {
      std::size_t eol = chunk.find('\n', pos);
      const bool newline = eol != std::string_view::npos;
      if (!newline) eol = chunk.size();
      ToolpathLine l = reader_.read(chunk.substr(pos, eol - pos));
      pos = eol + 1;
      if (l.kind == ToolpathLineKind::layer && !unit_.empty()) {
        flush_unit(out, deadline);
        if (progress_) progress_(pos);
      }
      unit_.push_back({std::move(l), newline});
    }
    if (!unit_.empty()) flush_unit(out, deadline);
  } catch (const BudgetExceeded&) {
    ++report_.budget_exceeded;
    abandon(chunk, pos);
    throw;
  } catch (...) {
    abandon(chunk, pos);
    throw;
  }
  if (progress_) progress_(chunk.size());
  return out;
}

void ToolpathGcodeConverter::abandon(std::string_view chunk, std::size_t pos) {
  // The host sends the chunk as it came: its lines are read on, so the modal state (E count,
  // position, layer) is what the machine will have run.
  for (const UnitLine& u : unit_)
    if (u.line.kind == ToolpathLineKind::layer) layer_ = u.line.layer;
  unit_.clear();
  while (pos < chunk.size()) {
    std::size_t eol = chunk.find('\n', pos);
    if (eol == std::string_view::npos) eol = chunk.size();
    const ToolpathLine l = reader_.read(chunk.substr(pos, eol - pos));
    if (l.kind == ToolpathLineKind::layer) layer_ = l.layer;
    pos = eol + 1;
  }
  forget_pose();
}

void ToolpathGcodeConverter::flush_unit(std::string& out, Deadline deadline) {
  check_deadline(deadline, "a layer");
  ++report_.units;
  report_.lines += unit_.size();
  UnitWaypoints waypoints = collect_waypoints();
  report_.toolpaths += waypoints.job.layers.size();
  report_.waypoints += waypoints.line.size();
  next_id_ += waypoints.line.size();
  const UnitPlan unit_plan = plan_unit(waypoints, deadline);
  write_unit(out, waypoints, unit_plan);
  unit_.clear();
}

namespace {

//! Lines that move the tip (or try to): they end a travel or an extruding run.
bool moves_tip(const ToolpathLine& l) {
  return (l.kind == ToolpathLineKind::move && l.moves) || l.kind == ToolpathLineKind::relative_move ||
         l.kind == ToolpathLineKind::malformed;
}

}  // namespace

std::size_t ToolpathGcodeConverter::UnitWaypoints::local(std::size_t id) const {
  return id >= base && id - base < line.size() ? id - base : kNone;
}

double ToolpathGcodeConverter::bead_thickness(const ToolpathLine& l) const {
  // The dialect carries no thickness: the beads the collision checks see take the profile's
  // default width and the thickness the host's material amount gives over it (E times the
  // filament's cross-section is the bead's volume), kept within the profile's thickness range.
  const double filament_area = 0.25 * kPi * profile_.filament_diameter_mm * profile_.filament_diameter_mm;
  const double length = (l.to_mm - l.from_mm).norm();
  const double volume = l.e_amount_mm * filament_area / profile_.extrusion_multiplier;
  const double t = length > 0.0 ? volume / (profile_.default_width_mm * length) : profile_.thickness_min_mm;
  return std::clamp(t, profile_.thickness_min_mm, profile_.thickness_max_mm);
}

ToolpathGcodeConverter::UnitWaypoints ToolpathGcodeConverter::collect_waypoints() const {
  // Extruding runs: consecutive extruding moves; lines that do not move the tip stay inside a run.
  const std::size_t n = unit_.size();
  UnitWaypoints u;
  u.base = next_id_;
  u.target.assign(n, kNone);
  u.start.assign(n, kNone);
  Toolpath* run = nullptr;
  auto add_waypoint = [&](const Vec3& position, const Vec3& orientation, std::size_t line, double thickness) {
    Waypoint w;
    w.position_mm = position;
    w.orientation = orientation;
    w.id = u.base + u.line.size();
    w.source_line = std::uint32_t(line);
    w.thickness_mm = thickness;
    w.width_mm = profile_.default_width_mm;
    run->waypoints.push_back(w);
    u.line.push_back(line);
    return u.line.size() - 1;
  };
  for (std::size_t i = 0; i < n; ++i) {
    const ToolpathLine& l = unit_[i].line;
    if (!moves_tip(l)) continue;
    if (!l.extruding()) {
      run = nullptr;
      continue;
    }
    if (!run) {
      Layer layer;
      layer.support = l.tool != 0 && l.tool == profile_.support_tool;
      u.job.layers.push_back(std::move(layer));
      run = &u.job.layers.back().toolpaths.emplace_back();
      u.start[i] = add_waypoint(l.from_mm, l.from_orientation, l.line, bead_thickness(l));
    }
    u.target[i] = add_waypoint(l.to_mm, l.orientation, l.line, bead_thickness(l));
  }
  return u;
}

void ToolpathGcodeConverter::attach_collision(const PrintJob& job, PlannerSettings& settings,
                                              std::vector<FastCollisionChecker>& siblings) {
  // Obstacles: the platform and every bead printed so far, this unit's included (the checker
  // leaves out what is printed after the pose it tests). The model grows by one layer per unit;
  // the checker builds the new layer's scenes only.
  Layer printed;
  for (const Layer& run_layer : job.layers) printed.toolpaths.push_back(run_layer.toolpaths.front());
  if (!collision_model_) {
    collision_model_.emplace(profile_, *collision_, PrintJob{});
    collision_checker_.emplace(*collision_model_);
  }
  collision_model_->append_layer(printed);
  collision_checker_->add_layers();
  attach_checkers(*collision_checker_, std::max(1u, std::thread::hardware_concurrency()), siblings, settings);
}

ToolpathGcodeConverter::UnitPlan ToolpathGcodeConverter::plan_unit(const UnitWaypoints& waypoints, Deadline deadline) {
  UnitPlan unit_plan;
  unit_plan.configs.resize(waypoints.line.size());
  unit_plan.unreachable.resize(waypoints.line.size());
  if (waypoints.job.layers.empty()) return unit_plan;
  // The unit starts where the machine is (winding included), so a layer change does not unwind.
  PlannerSettings unit_settings = settings_;
  unit_settings.start_rotary_rad = words_.current().axes.rotary_rad;
  unit_settings.deadline = deadline;
  // The host's own travels are written, not the planner's.
  unit_settings.check_travels = false;
  using Clock = std::chrono::steady_clock;
  auto t = Clock::now();
  std::vector<FastCollisionChecker> siblings;  // one per further core: the plan does not depend on them
  if (collision_) attach_collision(waypoints.job, unit_settings, siblings);
  report_.collision_setup_s += std::chrono::duration<double>(Clock::now() - t).count();
  t = Clock::now();
  const PlanResult plan_result = plan(waypoints.job, profile_, unit_settings);
  report_.plan_s += std::chrono::duration<double>(Clock::now() - t).count();
  record_plan(waypoints, plan_result, siblings);
  for (const SkippedWaypoint& s : plan_result.summary.not_printed)
    if (waypoints.local(s.id) != kNone) unit_plan.unreachable[waypoints.local(s.id)] = s.reason;
  // Every occurrence of each waypoint in the trajectory: the first is the arrival, a second one
  // the resume after a break.
  for (const TrajectoryPath& p : plan_result.trajectory.paths)
    for (const TrajectoryPoint& pt : p.points)
      if (waypoints.local(pt.waypoint.id) != kNone) unit_plan.configs[waypoints.local(pt.waypoint.id)].push_back(pt.axes);
  return unit_plan;
}

void ToolpathGcodeConverter::record_plan(const UnitWaypoints& waypoints, const PlanResult& plan_result,
                                         const std::vector<FastCollisionChecker>& siblings) {
  report_.breaks += plan_result.summary.breaks.size();
  // The unit's layer: its first line when that is the marker, else the one before it.
  const long unit_layer = unit_.front().line.kind == ToolpathLineKind::layer ? unit_.front().line.layer : layer_;
  const std::size_t layer = std::size_t(std::max(0L, unit_layer));
  auto line_of = [&](std::size_t id) { return waypoints.local(id) != kNone ? waypoints.line[waypoints.local(id)] : 0; };
  for (const BreakRecord& b : plan_result.summary.breaks)
    report_.break_list.push_back({layer, line_of(b.waypoint_id), b.tip_speed_mm_s});
  report_.singular_waypoints += plan_result.summary.singular_waypoints;
  report_.rate_shaped_waypoints += plan_result.summary.rate_shaped_waypoints;
  for (const SingularRunRecord& r : plan_result.summary.singular_runs)
    report_.singular_runs.push_back({layer, line_of(r.first_id), line_of(r.last_id), r.kind});
  if (!collision_checker_) return;
  for (const FastCollisionChecker& s : siblings) sibling_stats_ += s.stats();
  report_.collision_stats = collision_checker_->stats();
  report_.collision_stats += sibling_stats_;
  const CollisionSummary& c = plan_result.summary.collision;
  CollisionSummary& r = report_.collision_summary;
  r.enabled = true;
  r.waypoints_colliding += c.waypoints_colliding;
  for (const WaypointPlace& v : c.needing_variants) r.needing_variants.push_back({layer, line_of(v.waypoint_id)});
  r.waypoints_freed += c.waypoints_freed;
  r.variants_drawn += c.variants_drawn;
  r.variant_rounds += c.variant_rounds;
  r.waypoints_widened_for_moves += c.waypoints_widened_for_moves;
  r.edge_fallbacks += c.edge_fallbacks;
  r.breaks_for_collision += c.breaks_for_collision;
  r.resumes_moved += c.resumes_moved;
  r.speed_resumes_moved += c.speed_resumes_moved;
  r.colliding_edges_printed += c.colliding_edges_printed;
  for (const WaypointPlace& e : c.colliding_edges) r.colliding_edges.push_back({layer, line_of(e.waypoint_id)});
  for (const CollisionRecord& u : c.unavoidable)
    r.unavoidable.push_back({layer, line_of(u.waypoint_id), u.penetration_mm, u.skipped});
  report_.beads = collision_model_->beads().size();
  report_.platform_triangles = collision_model_->platform().size();
  report_.head_hull_vertices = collision_model_->head().hull.vertices.size();
  report_.head_bounding_radius_mm = collision_model_->head().bounding_radius_mm;
  report_.sweep_inflation_mm = collision_model_->settings().sweep_inflation_mm;
}

void ToolpathGcodeConverter::write_unit(std::string& out, const UnitWaypoints& waypoints, const UnitPlan& unit_plan) {
  std::size_t previous_id = kNone;  // waypoint the current run is at
  for (std::size_t i = 0; i < unit_.size(); ++i) {
    const ToolpathLine& l = unit_[i].line;
    // A tool the machine lacks is not selected: its T line is not passed on (raw()).
    if (l.tool != tool_ && (profile_.tools.empty() || std::size_t(l.tool) < profile_.tools.size())) {
      tool_ = l.tool;
      words_.change_tool(offset());
    }
    if (l.kind != ToolpathLineKind::move) {
      pass_through(out, unit_[i]);
      if (l.kind != ToolpathLineKind::other && l.kind != ToolpathLineKind::layer) previous_id = kNone;
      continue;
    }
    if (!l.moves) {
      non_moving_line(out, unit_[i]);
      continue;
    }
    preamble(out, l.relative_e);
    if (!l.extruding()) {
      previous_id = kNone;
      travel_line(out, l, waypoints.start_of_run_after(unit_, i), unit_plan);
      continue;
    }
    const std::size_t a = waypoints.start[i] != kNone ? waypoints.start[i] : previous_id;
    const std::size_t b = waypoints.target[i];
    previous_id = b;
    extruding_line(out, l, a, b, b == kNone ? kNone : waypoints.base + b, unit_plan);
  }
}

bool ToolpathGcodeConverter::raw(std::string& out, const UnitLine& u) {
  // A host line the output's last check refuses (a word without a number, an unclosed comment, a
  // tool the machine lacks) would fail the whole chunk as a planner bug (fuzzing found it): it is
  // not passed on, like the dialect lines that cannot be used.
  const std::string_view text = u.line.text;
  const OutputCheck check = u.line.kind == ToolpathLineKind::relative_move
                                ? check_output_gcode("G91\n" + std::string(text), profile_)
                                : check_output_gcode(text, profile_);
  if (!check.ok()) {
    note(out, u.line.line, fmt::format("not passed on ({}): {}", check.problems.front().what, text));
    return false;
  }
  out += text;
  if (u.newline) out += '\n';
  return true;
}

void ToolpathGcodeConverter::pass_through(std::string& out, const UnitLine& u) {
  const ToolpathLine& l = u.line;
  switch (l.kind) {
    case ToolpathLineKind::other:
    case ToolpathLineKind::layer:
      if (l.kind == ToolpathLineKind::layer) layer_ = l.layer;
      // An extruder axis is written from our own count: the host's E mode and count have no use.
      if (profile_.extruder_is_axis() && l.sets_host_e) {
        if (!extrusion_mode_note_done_) {
          extrusion_mode_note_done_ = true;
          note(out, l.line, fmt::format("M82/M83/G92 E left out: the controller's extruder is axis {}, written absolute",
                                        profile_.extruder_letter));
        }
        return;
      }
      if (!raw(out, u)) return;
      // A host command with its own F changes the firmware's modal feed (a comment does not: the
      // engine's header, full of them, may arrive late).
      if (l.text.substr(0, l.text.find(';')).find('F') != std::string_view::npos) words_.forget_feed();
      host_comment(out, l.text);
      return;
    case ToolpathLineKind::malformed:
      note(out, l.line, fmt::format("not used ({}): {}", l.message, l.text));
      return;
    case ToolpathLineKind::relative_move:
      if (!relative_note_done_) {
        relative_note_done_ = true;
        note(out, l.line, "G91 relative moves pass through unchanged: they move machine axes, not the part frame");
      }
      raw(out, u);
      words_.forget_pose();
      words_.forget_feed();
      return;
    case ToolpathLineKind::move:
      return;
  }
}

void ToolpathGcodeConverter::host_comment(std::string& out, std::string_view text) {
  if (text.starts_with(";TIME:")) {
    double t = 0.0;
    const std::string_view v = text.substr(6);
    const auto r = std::from_chars(v.data(), v.data() + v.size(), t);
    if (r.ec == std::errc() && t >= 0.0) report_.host_estimate_s = t;
  } else if (text.starts_with(";LAYER_COUNT:")) {
    long n = 0;
    const std::string_view v = text.substr(13);
    const auto r = std::from_chars(v.data(), v.data() + v.size(), n);
    if (r.ec == std::errc() && n >= 0) report_.host_layer_count = n;
  } else if (text.starts_with(";End of Gcode")) {
    // Cura's last line: everything has been planned by now.
    host_end_seen_ = true;
    out += fmt::format("; maam: planned print time {:.0f} s", report_.planned_time_s);
    if (report_.host_estimate_s) out += fmt::format(" (the host's estimate for its own motion: {:.0f} s)", *report_.host_estimate_s);
    out += '\n';
  }
}

void ToolpathGcodeConverter::non_moving_line(std::string& out, const UnitLine& u) {
  const ToolpathLine& l = u.line;
  if (l.has_e && l.e_amount_mm != 0.0) {
    preamble(out, l.relative_e);
    // Retractions and primes: only the extruder moves, at the host's feed.
    const double speed = l.feed_mm_min > 0.0 ? l.feed_mm_min / 60.0 : profile_.travel.retract_speed_mm_s;
    extrude_only(out, l.e_text, l.e_amount_mm, speed);
  } else if (!l.has_e) {
    // Feed-only or no-op lines pass through: an answer is never emptier than its chunk
    // needs to be, and the firmware's modal F is tracked again from here.
    raw(out, u);
    words_.forget_feed();
  }
}

std::size_t ToolpathGcodeConverter::UnitWaypoints::start_of_run_after(const std::vector<UnitLine>& unit,
                                                                      std::size_t i) const {
  for (std::size_t k = i + 1; k < unit.size(); ++k) {
    const ToolpathLine& l = unit[k].line;
    if (l.kind == ToolpathLineKind::move && !l.moves) continue;
    if (l.kind == ToolpathLineKind::move || l.kind == ToolpathLineKind::relative_move ||
        l.kind == ToolpathLineKind::malformed)
      return start[k];
    if (l.kind == ToolpathLineKind::layer) return kNone;
  }
  return kNone;
}

void ToolpathGcodeConverter::travel_line(std::string& out, const ToolpathLine& l, std::size_t next,
                                         const UnitPlan& unit_plan) {
  // To where the next run starts when it is planned, else the nearest IK solution of the target.
  std::optional<AxisConfig> target;
  if (next != kNone && !unit_plan.configs[next].empty()) target = unit_plan.configs[next].front();
  if (!target) target = nearest_ik(l.to_mm, l.orientation);
  if (!target) {
    note(out, l.line, "travel target unreachable on this machine (no IK solution in the axis ranges); skipped");
    return;
  }
  travel(out, *target);
}

void ToolpathGcodeConverter::extruding_line(std::string& out, const ToolpathLine& l, std::size_t a, std::size_t b,
                                            std::size_t b_id, const UnitPlan& unit_plan) {
  if (!vertical_note_done_ && !reader_.saw_orientation()) {
    vertical_note_done_ = true;
    note(out, l.line, "no I J K nozzle vectors so far: printing with a vertical nozzle (a 3-axis print on this 5-axis machine)");
  }
  const auto& configs = unit_plan.configs;
  if (a == kNone || configs[a].empty() || configs[b].empty()) {
    ++report_.skipped_segments;
    const std::size_t bad = (a == kNone || configs[a].empty()) ? a : b;
    const std::string why =
        bad != kNone && !unit_plan.unreachable[bad].empty() ? unit_plan.unreachable[bad] : "waypoint not reachable";
    note(out, l.line, fmt::format("segment not printed: {}", why));
    report_.not_printed.push_back({std::string(), std::uint32_t(l.line), 0, why, l.to_mm});
    // The host's absolute E went on without this segment: the firmware's E follows it (an
    // extruder axis is written from our own count and needs nothing).
    if (!l.relative_e && !profile_.extruder_is_axis()) out += "G92 E" + e_word(l.e_absolute_mm) + "\n";
    return;
  }
  if (!words_.pose_known() || !pose_of(configs[a].back()).same_words(words_.current())) travel(out, configs[a].back());
  const WrittenPose to = pose_of(configs[b].front());
  const WrittenPose& cur = words_.current();
  double length = (l.to_mm - l.from_mm).norm();
  length = std::max(length, (to.tip_mm - cur.tip_mm).norm());
  const double v_host = l.feed_mm_min > 0.0 ? l.feed_mm_min / 60.0 : settings_.target_speed_mm_s;
  const double v = std::clamp(v_host, profile_.tip_speed_min_mm_s, profile_.tip_speed_max_mm_s);
  const double t = segment_time_s(cur.axes, to.axes, length, v, profile_);
  write_move(out, "G1", to, e_out(l.e_text, l.e_amount_mm), t);
  // The bead is down: a travel from here (a break's, the next one) has it under the nozzle.
  printed_id_ = b_id, printed_line_ = l.line, printed_tool_ = tool_;
  ++report_.printed_segments;
  if (keep_printed_ends_) report_.printed_ends.push_back({l.line, to.tip_mm});
  if (configs[b].size() > 1) {
    // A break: the tip stops here, retracts, lifts, turns and comes back to the same point.
    const double r = profile_.travel.retract_mm;
    const double e_back = l.relative_e ? -r : l.e_absolute_mm - r;
    const double e_fwd = l.relative_e ? r : l.e_absolute_mm;
    extrude_only(out, e_word(e_back), -r, profile_.travel.retract_speed_mm_s);
    travel(out, configs[b].back());
    extrude_only(out, e_word(e_fwd), r, profile_.travel.retract_speed_mm_s);
  }
}

}  // namespace maam
