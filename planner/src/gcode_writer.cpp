#include "maam/gcode_writer.hpp"

#include <array>
#include <charconv>
#include <cmath>
#include <cstdint>
#include <limits>

#include "maam/error.hpp"
#include "maam/feed.hpp"

namespace maam {
namespace {

constexpr int kFeedDecimals = 3;

double pow10(int decimals) {
  double p = 1.0;
  for (int i = 0; i < decimals; ++i) p *= 10.0;
  return p;
}

//! `value` as an integer count of 10^-decimals units. Every word is written from this integer and
//! every later computation uses k / 10^decimals, the same double a reader's from_chars yields, so
//! the writer plans with exactly the numbers the firmware will read.
std::int64_t to_units(double value, double scale, const char* what) {
  const double scaled = value * scale;
  // 2^53: integers beyond it are no longer exact doubles.
  if (!std::isfinite(scaled) || std::abs(scaled) > 9.0e15)
    throw InputError("G-code writer", std::string("cannot write ") + what + " value " +
                                          std::to_string(value) + ": not finite or too large");
  return std::llround(scaled);
}

//! Appends k / 10^decimals in fixed notation. Zero has no sign, so "-0.0000" cannot appear.
void append_fixed(std::string& out, std::int64_t k, int decimals) {
  if (k < 0) out.push_back('-');
  std::uint64_t u = k < 0 ? std::uint64_t(0) - std::uint64_t(k) : std::uint64_t(k);
  std::array<char, 32> digits{};
  int n = 0;
  do {
    digits[n++] = char('0' + u % 10);
    u /= 10;
  } while (u != 0 || n <= decimals);
  for (int i = n - 1; i >= 0; --i) {
    out.push_back(digits[i]);
    if (i == decimals && decimals > 0) out.push_back('.');
  }
}

void append_int(std::string& out, std::size_t v) {
  std::array<char, 24> tmp{};
  auto r = std::to_chars(tmp.data(), tmp.data() + tmp.size(), v);
  out.append(tmp.data(), r.ptr);
}

//! A machine pose as it is written: the integer words and the values they stand for.
struct WrittenPose {
  std::array<std::int64_t, 5> words{};   //!< X, Y, Z (machine or, for tcp, tip) and the rotaries
  AxisConfig axes;                       //!< machine axes the firmware ends up at
  Vec3 tip_mm = Vec3::Zero();            //!< tcp: the written tip; otherwise unused
  bool same_words(const WrittenPose& o) const { return words == o.words; }
};

class Writer {
 public:
  Writer(std::ostream& out, const MachineProfile& profile)
      : out_(out),
        profile_(profile),
        chain_(profile.chain()),
        tcp_(profile.dialect == Dialect::tcp),
        g93_(profile.dialect == Dialect::inverse_time),
        rapid_g0_(profile.dialect == Dialect::rs274 || profile.dialect == Dialect::tcp),
        scale_linear_(pow10(profile.precision_linear)),
        scale_rotary_(pow10(profile.precision_rotary)),
        scale_e_(pow10(profile.precision_extrusion)),
        scale_f_(pow10(kFeedDecimals)),
        tiny_segment_mm_(1000.0 / scale_linear_) {
    buf_.reserve(1 << 20);
    // The machine is taken to start at the zero pose with tool 0, as the re-reader assumes.
    const Vec3 tip = chain_.forward(AxisConfig{}, offset(0)).tip_mm;
    cur_ = written(AxisConfig{}, tip, 0);
    cur_.axes = AxisConfig{};
    cur_.tip_mm = tip;
  }

  WriteStats run(const MachineTrajectory& trajectory, const std::vector<std::string>& header) {
    for (const auto& c : header) line_text("; " + c);
    for (const auto& g : profile_.start_gcode) line_text(g);
    line_text("G90");
    line_text("M83");
    // Marlin has neither G93 nor G94 and always reads F per minute.
    if (g93_) line_text("G93");
    else if (profile_.dialect != Dialect::marlin) line_text("G94");
    // The floors the feeds were planned with, so the firmware runs them, whatever it held before.
    if (profile_.dialect == Dialect::marlin) {
      buf_ += "M205 S";
      append_fixed(buf_, to_units(profile_.min_feedrate_mm_s, scale_f_, "feed"), kFeedDecimals);
      buf_ += " T";
      append_fixed(buf_, to_units(profile_.min_travel_feedrate_mm_s, scale_f_, "feed"), kFeedDecimals);
      end_line();
    }

    bool first = true;
    for (const auto& path : trajectory.paths) {
      if (path.points.empty()) continue;
      check_tool(path.tool);
      if (first || path.layer != layer_) {
        layer_ = path.layer;
        buf_ += ";LAYER:";
        append_int(buf_, path.layer);
        end_line();
        if (path.layer < trajectory.layer_names.size() && !trajectory.layer_names[path.layer].empty())
          line_text(";LAYER_NAME:" + trajectory.layer_names[path.layer]);
      }
      if (!first) leave();
      // The first path selects its tool explicitly: the machine may hold any tool before.
      if (first || path.tool != tool_) change_tool(path.tool, !first);
      arrive(path.points.front());
      print(path);
      first = false;
    }
    if (!first) leave();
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

  //! The written form of machine axes `q` (tcp: of tip `tip` with q's rotaries) for `tool`.
  WrittenPose written(const AxisConfig& q, const Vec3& tip, int tool) const {
    WrittenPose w;
    for (int i = 0; i < 2; ++i) {
      w.words[3 + i] = to_units(rad_to_deg(q.rotary_rad[i]), scale_rotary_, "rotary");
      w.axes.rotary_rad[i] = deg_to_rad(double(w.words[3 + i]) / scale_rotary_);
    }
    const Vec3& lin = tcp_ ? tip : q.linear_mm;
    Vec3 values;
    for (int i = 0; i < 3; ++i) {
      w.words[i] = to_units(lin[i], scale_linear_, "linear");
      values[i] = double(w.words[i]) / scale_linear_;
    }
    if (tcp_) {
      w.tip_mm = values;
      w.axes.linear_mm = chain_.linear_for(values, w.axes.rotary_rad, offset(tool));
    } else {
      w.axes.linear_mm = values;
    }
    return w;
  }

  WrittenPose written(const TrajectoryPoint& p, int tool) const {
    return written(p.axes, p.waypoint.position_mm, tool);
  }

  //! Machine axes `q` as written, the tip taken from FK (travels, where only machine axes matter).
  WrittenPose written_machine(const AxisConfig& q) const {
    return written(q, tcp_ ? chain_.forward(q, offset(tool_)).tip_mm : Vec3::Zero(), tool_);
  }

  //! Part-frame tip path between two written poses, as the firmware will move it.
  double written_tip_length(const WrittenPose& a, const WrittenPose& b) const {
    if (tcp_) return (b.tip_mm - a.tip_mm).norm();
    return (chain_.forward(b.axes, offset(tool_)).tip_mm - chain_.forward(a.axes, offset(tool_)).tip_mm).norm();
  }

  //! Tip path length between two written poses as the dialect's F sees it (tcp only).
  double feed_tip_length(const WrittenPose& a, const WrittenPose& b) const {
    return tcp_ ? (b.tip_mm - a.tip_mm).norm() : 0.0;
  }

  void append_pose(const WrittenPose& w) {
    for (int i = 0; i < 3; ++i) {
      buf_ += ' ';
      buf_ += profile_.linear[i].letter;
      append_fixed(buf_, w.words[i], profile_.precision_linear);
    }
    for (int i = 0; i < 2; ++i) {
      buf_ += ' ';
      buf_ += profile_.rotary[i].letter;
      append_fixed(buf_, w.words[3 + i], profile_.precision_rotary);
    }
  }

  //! A feed too small to write would read as F0, which firmwares refuse: one unit at least.
  std::int64_t feed_units(double feed) const { return std::max<std::int64_t>(1, to_units(feed, scale_f_, "feed")); }

  void append_feed(double feed) {
    buf_ += " F";
    append_fixed(buf_, feed_units(feed), kFeedDecimals);
  }

  //! Marlin runs feeds below its floor at the floor: the time it takes for the F as written.
  //! Other dialects take `planned_s` as planned.
  double marlin_time_s(const WrittenPose& to, double feed, double floor_mm_s, double planned_s) const {
    if (profile_.dialect != Dialect::marlin) return planned_s;
    const double written = double(feed_units(feed)) / scale_f_;
    return firmware_time_s(cur_.axes, to.axes, 0.0, written, profile_, floor_mm_s);
  }

  void print(const TrajectoryPath& path) {
    const auto& pts = path.points;
    for (std::size_t i = 1; i < pts.size(); ++i) {
      const WrittenPose to = written(pts[i], tool_);
      const double filament = segment_filament_mm(pts[i - 1].waypoint, pts[i].waypoint, profile_);
      // Filament of segments too short to write, and rounding remainders, go to the next move.
      e_carry_mm_ += filament;
      if (to.same_words(cur_)) continue;
      double length_mm = (pts[i].waypoint.position_mm - pts[i - 1].waypoint.position_mm).norm();
      // On very short segments the rounding of the written words changes the tip path the firmware
      // sees by a sizeable fraction: plan with the longer of the two, so neither the tip speed nor
      // the flow exceeds what the waypoints ask for.
      if (length_mm < tiny_segment_mm_) length_mm = std::max(length_mm, written_tip_length(cur_, to));
      const double t = segment_time_s(cur_.axes, to.axes, length_mm, profile_.target_speed_mm_s, profile_);
      const double feed = feed_word(cur_.axes, to.axes, feed_tip_length(cur_, to), t, profile_);
      const double t_run = marlin_time_s(to, feed, profile_.min_feedrate_mm_s, t);
      const std::int64_t e_units = to_units(e_carry_mm_, scale_e_, "extrusion");
      const double e_mm = double(e_units) / scale_e_;
      e_carry_mm_ -= e_mm;
      buf_ += "G1";
      append_pose(to);
      buf_ += " E";
      append_fixed(buf_, e_units, profile_.precision_extrusion);
      append_feed(feed);
      end_line();
      if (e_units > 0) {
        ++stats_.extruding_segments;
        stats_.filament_mm += e_mm;
      }
      stats_.planned_time_s += t_run;
      cur_ = to;
    }
  }

  void travel(const WrittenPose& to) {
    if (to.same_words(cur_)) return;
    const double tip_mm = tcp_ ? (to.tip_mm - cur_.tip_mm).norm()
                               : (chain_.forward(to.axes, offset(tool_)).tip_mm -
                                  chain_.forward(cur_.axes, offset(tool_)).tip_mm).norm();
    const double t = segment_time_s(cur_.axes, to.axes, tip_mm, profile_.travel.travel_speed_mm_s, profile_);
    const double feed = feed_word(cur_.axes, to.axes, feed_tip_length(cur_, to), t, profile_);
    // G93 needs F on every move, and a G0 there would be a rapid anyway: travel with G1 and no E.
    buf_ += g93_ ? "G1" : "G0";
    append_pose(to);
    append_feed(feed);
    end_line();
    // RS274 controllers (LinuxCNC) run G0 as a rapid at the axis limits whatever F says.
    stats_.planned_time_s += rapid_g0_ ? axis_limited_time_s(cur_.axes, to.axes, profile_)
                                       : marlin_time_s(to, feed, profile_.min_travel_feedrate_mm_s, t);
    cur_ = to;
  }

  void extrude_only(double e_mm) {
    const double speed = profile_.travel.retract_speed_mm_s;
    const std::int64_t e_units = to_units(e_mm, scale_e_, "retraction");
    if (e_units == 0 || !(speed > 0.0)) return;
    const double t = std::abs(double(e_units) / scale_e_) / speed;
    buf_ += "G1 E";
    append_fixed(buf_, e_units, profile_.precision_extrusion);
    append_feed(g93_ ? 60.0 / t : speed * 60.0);
    end_line();
    stats_.planned_time_s += t;
  }

  //! End of a path: retract, then lift the tip along its nozzle axis.
  void leave() {
    if (!retracted_) {
      extrude_only(-profile_.travel.retract_mm);
      retracted_ = true;
    }
    const ToolPose pose = chain_.forward(cur_.axes, offset(tool_));
    const Vec3 lifted = pose.tip_mm + profile_.travel.lift_mm * pose.axis;
    AxisConfig q = cur_.axes;
    q.linear_mm = chain_.linear_for(lifted, q.rotary_rad, offset(tool_));
    travel(written(q, lifted, tool_));
  }

  void change_tool(int tool, bool counts) {
    buf_ += 'T';
    append_int(buf_, std::size_t(tool));
    // LinuxCNC only prepares the tool on T; M6 changes it.
    if (profile_.dialect != Dialect::marlin && profile_.dialect != Dialect::rrf_combined) buf_ += " M6";
    end_line();
    tool_ = tool;
    if (tcp_) cur_.tip_mm = chain_.forward(cur_.axes, offset(tool_)).tip_mm;
    if (counts) ++stats_.tool_changes;
  }

  //! From wherever the head is (lifted) to `start`: over it at a safe height when the rotaries
  //! turn far, to the start lifted along its axis, down onto it, unretract.
  void arrive(const TrajectoryPoint& start) {
    ++stats_.travels;
    const WrittenPose target = written(start, tool_);
    const ToolPose pose = chain_.forward(target.axes, offset(tool_));
    const Vec3 lifted_tip = pose.tip_mm + profile_.travel.lift_mm * pose.axis;
    AxisConfig above = target.axes;
    above.linear_mm = chain_.linear_for(lifted_tip, above.rotary_rad, offset(tool_));

    const double turn_rad = std::max(std::abs(target.axes.rotary_rad[0] - cur_.axes.rotary_rad[0]),
                                     std::abs(target.axes.rotary_rad[1] - cur_.axes.rotary_rad[1]));
    const double safe_z = profile_.travel.safe_z_mm;
    if (safe_z > 0.0 && turn_rad > profile_.travel.reorient_threshold_rad) {
      AxisConfig up = cur_.axes;
      up.linear_mm.z() = std::max(up.linear_mm.z(), safe_z);
      const double z_up = up.linear_mm.z();
      travel(written_machine(up));
      AxisConfig over = above;
      over.linear_mm.z() = z_up;
      travel(written_machine(over));
    }
    travel(written(above, lifted_tip, tool_));
    travel(target);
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
  bool tcp_;
  bool g93_;
  bool rapid_g0_;
  double scale_linear_, scale_rotary_, scale_e_, scale_f_;
  double tiny_segment_mm_;  //!< below this, word rounding is a noticeable share of a segment
  std::string buf_;
  WriteStats stats_;
  WrittenPose cur_;
  int tool_ = 0;
  std::size_t layer_ = 0;
  bool retracted_ = false;
  double e_carry_mm_ = 0.0;
};

}  // namespace

double segment_filament_mm(const Waypoint& a, const Waypoint& b, const MachineProfile& profile) {
  const double volume_mm3 = profile.extrusion_multiplier / 4.0 * (a.thickness_mm + b.thickness_mm) *
                            (a.width_mm + b.width_mm) * (b.position_mm - a.position_mm).norm();
  const double d = profile.filament_diameter_mm;
  return volume_mm3 / (kPi * d * d / 4.0);
}

WriteStats write_gcode(std::ostream& out, const MachineTrajectory& trajectory,
                       const MachineProfile& profile, const std::vector<std::string>& header_comments) {
  if (!(profile.filament_diameter_mm > 0.0))
    throw InputError("filament_diameter_mm", "must be positive to turn bead volume into filament length");
  Writer writer(out, profile);
  return writer.run(trajectory, header_comments);
}

}  // namespace maam
