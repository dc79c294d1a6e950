#include "maam/gcode/gcode_writer.hpp"

#include <array>
#include <charconv>
#include <cmath>
#include <cstdint>
#include <cctype>
#include <limits>
#include <string_view>

#include "maam/error.hpp"
#include "maam/gcode/gcode_move_writer.hpp"
#include "maam/gcode/line_interpolation.hpp"
#include "maam/machine/travel_route.hpp"
#include "maam/machine/feed.hpp"

namespace maam {
namespace {

void append_int(std::string& out, std::size_t v) {
  std::array<char, 24> tmp{};
  auto r = std::to_chars(tmp.data(), tmp.data() + tmp.size(), v);
  out.append(tmp.data(), r.ptr);
}

class Writer {
 public:
  Writer(std::ostream& out, const MachineProfile& profile)
      : out_(out),
        profile_(profile),
        chain_(profile.chain()),
        words_(profile, false),
        tcp_(profile.dialect == Dialect::tcp),
        g93_(profile.dialect == Dialect::inverse_time),
        rapid_g0_(profile.dialect == Dialect::rs274 || profile.dialect == Dialect::tcp),
        merge_lines_(profile.controller == Controller::linuxcnc),
        extruder_is_rotary_slot_(profile.extruder_is_axis() &&
                                 std::string_view("ABCUVW").find(char(std::toupper(profile.extruder_letter))) !=
                                     std::string_view::npos),
        tiny_segment_mm_(GcodeMoveWriter::value_of(1000, profile.precision_linear)) {
    buf_.reserve(1 << 20);
  }

  void begin(const std::vector<std::string>& header) {
    for (const auto& c : header) comment(c);
    for (const auto& g : profile_.start_gcode) line_text(g);
    line_text("G90");
    // An extruder axis is written absolute, as every axis under G90.
    if (!profile_.extruder_is_axis()) line_text("M83");
    // Marlin has neither G93 nor G94 and always reads F per minute.
    if (g93_) line_text("G93");
    else if (profile_.dialect != Dialect::marlin) line_text("G94");
    // The floors the feeds were planned with, so the firmware runs them, whatever it held before.
    if (profile_.dialect == Dialect::marlin) {
      buf_ += "M205 S";
      words_.append_number(buf_, GcodeMoveWriter::units(profile_.min_feedrate_mm_s, kFeedDecimals, "feed"), kFeedDecimals);
      buf_ += " T";
      words_.append_number(buf_, GcodeMoveWriter::units(profile_.min_travel_feedrate_mm_s, kFeedDecimals, "feed"),
                           kFeedDecimals);
      end_line();
    }
  }

  void path(const TrajectoryPath& path, const std::vector<std::string>& layer_names) {
    if (path.points.empty()) return;
    check_tool(path.tool);
    if (first_ || path.layer != layer_) {
      layer_ = path.layer;
      buf_ += ";LAYER:";
      append_int(buf_, path.layer);
      end_line();
      if (path.layer < layer_names.size() && !layer_names[path.layer].empty())
        line_text(";LAYER_NAME:" + layer_names[path.layer]);
    }
    if (!first_) leave(path.arrival);
    // The first path selects its tool explicitly: the machine may hold any tool before.
    if (first_) change_tool(path.tool, false);
    arrive(path.points.front(), path.tool, path.arrival);
    print(path);
    first_ = false;
  }

  WriteStats finish() {
    if (!first_) leave(TravelRoute{});
    for (const auto& g : profile_.end_gcode) line_text(g);
    flush();
    return stats_;
  }

 private:
  Vec3 offset(int tool) const {
    return profile_.tools.empty() ? Vec3::Zero() : profile_.tools[std::size_t(tool)].offset_mm;
  }

  void check_tool(int tool) const {
    const bool ok = profile_.tools.empty() ? tool == 0 : tool >= 0 && std::size_t(tool) < profile_.tools.size();
    if (!ok)
      throw InputError("trajectory", "a path uses tool " + std::to_string(tool) + " but the profile defines " +
                                         std::to_string(profile_.tools.size()) + " tools");
  }

  WrittenPose written(const AxisConfig& q, const Vec3& tip, int tool) const {
    return words_.pose(q, tip, offset(tool));
  }

  WrittenPose written(const TrajectoryPoint& p, int tool) const {
    return written(p.axes, p.waypoint.position_mm, tool);
  }

  //! Machine axes `q` as written, the tip taken from FK (travels, where only machine axes matter).
  WrittenPose written_machine(const AxisConfig& q) const { return words_.pose(q, offset(tool_)); }

  //! Tip path length between two written poses as the dialect's F sees it (tcp only).
  double feed_tip_length(const WrittenPose& a, const WrittenPose& b) const {
    return tcp_ ? (b.tip_mm - a.tip_mm).norm() : 0.0;
  }

  const WrittenPose& cur() const { return words_.current(); }

  std::string e_text(std::int64_t e_units) { return words_.extrusion(e_units, profile_.precision_extrusion); }

  //! `; text`, cut into lines the controller can read.
  void comment(const std::string& text) {
    const std::size_t limit = profile_.line_limit();
    if (limit == 0 || text.size() + 2 <= limit) return line_text("; " + text);
    for (std::size_t pos = 0; pos < text.size(); pos += limit - 4)
      line_text((pos == 0 ? "; " : "; + ") + text.substr(pos, limit - 4));
  }

  //! Marlin runs feeds below its floor at the floor: the time it takes for the F as written.
  //! Other dialects take `planned_s` as planned.
  double marlin_time_s(const WrittenPose& to, double feed, double floor_mm_s, double planned_s) const {
    if (profile_.dialect != Dialect::marlin) return planned_s;
    return firmware_time_s(cur().axes, to.axes, 0.0, GcodeMoveWriter::written_feed(feed), profile_, floor_mm_s);
  }

  void print(const TrajectoryPath& path) {
    const auto& pts = path.points;
    for (std::size_t i = 1; i < pts.size(); ++i) {
      const double t_first = planned_time_s(pts[i - 1], pts[i]);
      // Where the controller would stop at every line, consecutive segments become one line.
      std::size_t last = i;
      // (Only from a point the machine stands at: a skipped segment's start is not.)
      if (merge_lines_ && stop_time_s(pts[i - 1].axes, pts[i].axes) > t_first &&
          written(pts[i - 1], tool_).same_words(cur()))
        while (last + 1 < pts.size() && last + 1 - i < kMaxMergedSegments &&
               stop_time_s(pts[last].axes, pts[last + 1].axes) > planned_time_s(pts[last], pts[last + 1]) &&
               stays_on_path(pts, i - 1, last + 1))
          ++last;
      double filament = 0.0, merged_s = 0.0;
      for (std::size_t j = i; j <= last; ++j) {
        filament += segment_filament_mm(pts[j - 1].waypoint, pts[j].waypoint, profile_);
        merged_s += j == i ? t_first : planned_time_s(pts[j - 1], pts[j]);
      }
      const std::size_t first = i;
      stats_.merged_segments += last - i;
      i = last;
      const WrittenPose to = written(pts[i], tool_);
      // Filament of segments too short to write, and rounding remainders, go to the next move.
      e_carry_mm_ += filament;
      if (to.same_words(cur())) continue;
      double t = merged_s;
      if (last == first) {
        double length_mm = (pts[i].waypoint.position_mm - pts[i - 1].waypoint.position_mm).norm();
        // On very short segments the rounding of the written words changes the tip path the
        // firmware sees by a sizeable fraction: plan with the longer of the two, so neither the tip
        // speed nor the flow exceeds what the waypoints ask for.
        if (length_mm < tiny_segment_mm_) length_mm = std::max(length_mm, (to.tip_mm - cur().tip_mm).norm());
        t = segment_time_s(cur().axes, to.axes, length_mm, profile_.target_speed_mm_s, profile_);
      }
      // A feed the controller can hold: the planned time is then the machine's.
      if (merge_lines_) t = std::max(t, hold_time_s(cur(), to, filament > 0.0));
      const double feed = feed_word(cur().axes, to.axes, feed_tip_length(cur(), to), t, profile_);
      const double t_run = marlin_time_s(to, feed, profile_.min_feedrate_mm_s, t);
      const std::int64_t e_units = GcodeMoveWriter::units(e_carry_mm_, profile_.precision_extrusion, "extrusion");
      const double e_mm = GcodeMoveWriter::value_of(e_units, profile_.precision_extrusion);
      e_carry_mm_ -= e_mm;
      words_.move(buf_, "G1", to, e_text(e_units), feed);
      end_line();
      if (e_units > 0) {
        ++stats_.extruding_segments;
        stats_.filament_mm += e_mm;
      }
      stats_.planned_time_s += t_run;
    }
  }

  //! The segment at the planned tip speed, within the axes' speeds.
  double planned_time_s(const TrajectoryPoint& a, const TrajectoryPoint& b) const {
    const double length_mm = (b.waypoint.position_mm - a.waypoint.position_mm).norm();
    return segment_time_s(a.axes, b.axes, length_mm, profile_.target_speed_mm_s, profile_);
  }

  //! LinuxCNC plans a line that turns a rotary axis to stop at its end (no look-ahead there), so
  //! it takes at least sqrt(2 max(axis step / axis acceleration)), whatever its feed; 0 for others.
  double stop_time_s(const AxisConfig& a, const AxisConfig& b) const {
    return turns(a, b) ? blended_stop_s(b.linear_mm - a.linear_mm, a, b) : 0.0;
  }

  //! The same for a written line, with the axes as its words give them (the tip's for tcp); a line
  //! that moves an extruder axis lettered A-C or U-W stops too. The feed the controller can hold.
  double hold_time_s(const WrittenPose& a, const WrittenPose& b, bool extrudes) const {
    if (!turns(a.axes, b.axes) && !(extrudes && extruder_is_rotary_slot_)) return 0.0;
    return blended_stop_s(tcp_ ? Vec3(b.tip_mm - a.tip_mm) : Vec3(b.axes.linear_mm - a.axes.linear_mm), a.axes, b.axes);
  }

  static bool turns(const AxisConfig& a, const AxisConfig& b) {
    return a.rotary_rad[0] != b.rotary_rad[0] || a.rotary_rad[1] != b.rotary_rad[1];
  }

  //! A line planned to stop at its end at half its acceleration, the next starting as it slows (G64).
  double blended_stop_s(const Vec3& linear_mm, const AxisConfig& a, const AxisConfig& b) const {
    double worst = 0.0;
    for (std::size_t k = 0; k < 3; ++k)
      worst = std::max(worst, std::abs(linear_mm[int(k)]) / profile_.linear[k].max_accel_mm_s2);
    for (std::size_t r = 0; r < 2; ++r)
      worst = std::max(worst, std::abs(b.rotary_rad[r] - a.rotary_rad[r]) / profile_.rotary[r].max_accel_rad_s2);
    return std::sqrt(2.0 * worst);
  }

  //! One line from point `a` to `b` passes every point between within the joined-line tolerances
  //! (the tip as the controller interpolates the line, and the nozzle axis there).
  bool stays_on_path(const std::vector<TrajectoryPoint>& pts, std::size_t a, std::size_t b) const {
    // A margin within the tolerances: the written words round the line's ends.
    constexpr double kMargin = 0.8;
    const LineEnds line{pts[a].axes, pts[b].axes, pts[a].waypoint.position_mm, pts[b].waypoint.position_mm};
    const double cos_tolerance = std::cos(deg_to_rad(kMargin * kJoinedLineToleranceDeg));
    for (std::size_t j = a + 1; j < b; ++j) {
      const LinePoint q = nearest_along(chain_, line, pts[j].waypoint.position_mm, tcp_, offset(tool_));
      if ((q.tip_mm - pts[j].waypoint.position_mm).norm() > kMargin * kJoinedLineToleranceMm) return false;
      if (q.axis.dot(pts[j].waypoint.orientation.normalized()) < cos_tolerance) return false;
    }
    return true;
  }

  static constexpr std::size_t kMaxMergedSegments = 16;

  void travel(const WrittenPose& to) {
    if (to.same_words(cur())) return;
    const double tip_mm = (to.tip_mm - cur().tip_mm).norm();
    double t = segment_time_s(cur().axes, to.axes, tip_mm, profile_.travel.travel_speed_mm_s, profile_);
    if (merge_lines_ && !rapid_g0_) t = std::max(t, hold_time_s(cur(), to, false));
    const double feed = feed_word(cur().axes, to.axes, feed_tip_length(cur(), to), t, profile_);
    // RS274 controllers (LinuxCNC) run G0 as a rapid at the axis limits whatever F says.
    const double t_run = rapid_g0_ ? axis_limited_time_s(cur().axes, to.axes, profile_)
                                   : marlin_time_s(to, feed, profile_.min_travel_feedrate_mm_s, t);
    // G93 needs F on every move, and a G0 there would be a rapid anyway: travel with G1 and no E.
    words_.move(buf_, g93_ ? "G1" : "G0", to, {}, feed);
    end_line();
    stats_.planned_time_s += t_run;
  }

  void extrude_only(double e_mm) {
    const double speed = profile_.travel.retract_speed_mm_s;
    const std::int64_t e_units = GcodeMoveWriter::units(e_mm, profile_.precision_extrusion, "retraction");
    if (e_units == 0 || !(speed > 0.0)) return;
    const double t = std::abs(GcodeMoveWriter::value_of(e_units, profile_.precision_extrusion)) / speed;
    words_.extrude(buf_, e_text(e_units), g93_ ? 60.0 / t : speed * 60.0);
    end_line();
    stats_.planned_time_s += t;
  }

  //! End of a path: retract, then lift the tip along its nozzle axis.
  void leave(const TravelRoute& route) {
    if (!retracted_) {
      extrude_only(-profile_.travel.retract_mm);
      retracted_ = true;
    }
    const TravelPose lifted = lifted_pose(chain_, profile_, cur().axes, tool_, route);
    travel(written(lifted.axes, *lifted.tip_mm, tool_));
  }

  void change_tool(int tool, bool counts) {
    buf_ += 'T';
    append_int(buf_, std::size_t(tool));
    // LinuxCNC only prepares the tool on T; M6 changes it.
    if (profile_.dialect != Dialect::marlin && profile_.dialect != Dialect::rrf_combined) buf_ += " M6";
    end_line();
    tool_ = tool;
    words_.change_tool(offset(tool_));
    if (counts) ++stats_.tool_changes;
  }

  //! From wherever the head is (lifted) to `start` by the route the planner chose, the tool changed
  //! where the route says, then unretract.
  void arrive(const TrajectoryPoint& start, int tool, const TravelRoute& route) {
    ++stats_.travels;
    const WrittenPose target = written(start, tool);
    const std::vector<TravelPose> poses = arrival_poses(chain_, profile_, cur().axes, tool_, target.axes, tool, route);
    for (std::size_t k = 0; k < poses.size(); ++k) {
      const TravelPose& p = poses[k];
      if (p.tool != tool_) change_tool(p.tool, true);
      if (k + 1 == poses.size()) travel(target);
      else travel(p.tip_mm ? written(p.axes, *p.tip_mm, tool_) : written_machine(p.axes));
    }
    if (retracted_) {
      extrude_only(profile_.travel.retract_mm);
      retracted_ = false;
    }
  }

  void line_text(const std::string& s) {
    buf_ += s;
    end_line();
  }

  void end_line() {
    buf_ += '\n';
    ++stats_.lines;
    if (buf_.size() > (1u << 20) - 256) flush();
  }

  void flush() {
    out_.write(buf_.data(), std::streamsize(buf_.size()));
    buf_.clear();
  }

  std::ostream& out_;
  const MachineProfile& profile_;
  KinematicChain chain_;
  GcodeMoveWriter words_;                 //!< full form: every word, fixed digits
  bool tcp_;
  bool g93_;
  bool rapid_g0_;
  bool merge_lines_;                      //!< LinuxCNC: stop-bound rotary segments become one line
  bool extruder_is_rotary_slot_;          //!< LinuxCNC's extruder axis is one of A B C U V W
  double tiny_segment_mm_;  //!< below this, word rounding is a noticeable share of a segment
  std::string buf_;
  WriteStats stats_;
  int tool_ = 0;
  std::size_t layer_ = 0;
  bool first_ = true;                     // no path written yet
  bool retracted_ = false;
  double e_carry_mm_ = 0.0;
};

void require_filament_diameter(const MachineProfile& profile) {
  if (!(profile.filament_diameter_mm > 0.0))
    throw InputError("filament_diameter_mm", "must be positive to turn bead volume into filament length");
}

}  // namespace

double segment_filament_mm(const Waypoint& a, const Waypoint& b, const MachineProfile& profile) {
  const double volume_mm3 = profile.extrusion_multiplier / 4.0 * (a.thickness_mm + b.thickness_mm) *
                            (a.width_mm + b.width_mm) * (b.position_mm - a.position_mm).norm();
  const double d = profile.filament_diameter_mm;
  return volume_mm3 / (kPi * d * d / 4.0);
}

WriteStats write_gcode(std::ostream& out, const MachineTrajectory& trajectory,
                       const MachineProfile& profile, const std::vector<std::string>& header_comments) {
  GcodeWriter writer(out, profile, trajectory.layer_names, header_comments);
  for (const TrajectoryPath& path : trajectory.paths) writer.path(path);
  return writer.finish();
}

struct GcodeWriter::Impl {
  Impl(std::ostream& out, const MachineProfile& profile, std::vector<std::string> names)
      : writer(out, profile), layer_names(std::move(names)) {}
  Writer writer;
  std::vector<std::string> layer_names;
};

GcodeWriter::GcodeWriter(std::ostream& out, const MachineProfile& profile, std::vector<std::string> layer_names,
                         const std::vector<std::string>& header_comments) {
  require_filament_diameter(profile);
  impl_ = std::make_unique<Impl>(out, profile, std::move(layer_names));
  impl_->writer.begin(header_comments);
}

GcodeWriter::~GcodeWriter() = default;
void GcodeWriter::path(const TrajectoryPath& path) { impl_->writer.path(path, impl_->layer_names); }
WriteStats GcodeWriter::finish() { return impl_->writer.finish(); }

}  // namespace maam
