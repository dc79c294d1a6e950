#include "maam/gcode/controller_timing.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <numeric>
#include <optional>

namespace maam {
namespace {

// The controller's constants: an axis moving less than this does not move (CART_FUZZ), a line
// shorter than this is dropped (TP_POS_EPSILON), speeds closer than this are equal (TP_VEL_EPSILON).
constexpr double kAxisFuzz = 1e-8;
constexpr double kZeroLength = 1e-12;
constexpr double kVelEpsilon = 1e-8;

enum Slot { kX, kY, kZ, kA, kB, kC, kU, kV, kW, kSlots };

std::optional<int> slot_of(char letter) {
  switch (letter) {
    case 'X': return kX;
    case 'Y': return kY;
    case 'Z': return kZ;
    case 'A': return kA;
    case 'B': return kB;
    case 'C': return kC;
    case 'U': return kU;
    case 'V': return kV;
    case 'W': return kW;
    default: return std::nullopt;
  }
}

//! One line as the trajectory planner holds it, and its state while it runs.
struct Segment {
  double length = 0.0;                    //!< XYZ length, else UVW, else ABC (mm or deg)
  double accel = 0.0;                     //!< path acceleration no axis exceeds
  double reqvel = 0.0;                    //!< programmed path speed, within the axis speeds
  double maxvel = 0.0;
  bool stop = false;                      //!< ends at rest (a G0/G1 change follows), else parabolic
  bool pure_rotary = false;
  bool finalized = true;                  //!< false for the program's last line
  double progress = 0.0, v = 0.0, blend_vel = 0.0;
  bool active = false, blending_next = false, on_final_decel = false, splitting = false, remove = false;

  double a_t() const { return stop ? accel : 0.5 * accel; }  // a parabolic line runs at half
};

struct Limits {
  std::array<double, kSlots> velocity;
  std::array<double, kSlots> acceleration;
  std::array<bool, kSlots> present;
};

Limits axis_limits(const MachineProfile& profile, const ControllerTimingOptions& options) {
  Limits l{};
  l.velocity.fill(std::numeric_limits<double>::infinity());
  l.acceleration.fill(std::numeric_limits<double>::infinity());
  for (const LinearAxis& a : profile.linear)
    if (const auto s = slot_of(char(std::toupper(a.letter)))) {
      l.velocity[std::size_t(*s)] = a.max_speed_mm_s;
      l.acceleration[std::size_t(*s)] = a.max_accel_mm_s2;
    }
  for (const RotaryAxis& a : profile.rotary)
    if (const auto s = slot_of(char(std::toupper(a.letter)))) {
      l.velocity[std::size_t(*s)] = rad_to_deg(a.max_speed_rad_s);
      l.acceleration[std::size_t(*s)] = rad_to_deg(a.max_accel_rad_s2);
    }
  if (profile.extruder_is_axis())
    if (const auto s = slot_of(char(std::toupper(profile.extruder_letter)))) {
      l.velocity[std::size_t(*s)] = options.extruder_max_velocity;
      l.acceleration[std::size_t(*s)] = options.extruder_max_acceleration;
    }
  return l;
}

//! The canonical layer's line: length, and the path speed and acceleration at which every axis
//! stays within its own limits when all move in proportion.
Segment make_segment(const ExecutedMove& m, const MachineProfile& profile, const Limits& limits, double period) {
  std::array<double, kSlots> d{};
  for (int i = 0; i < 3; ++i)
    if (const auto s = slot_of(char(std::toupper(profile.linear[std::size_t(i)].letter))))
      d[std::size_t(*s)] += std::abs(m.words_to_mm[i] - m.words_from_mm[i]);
  for (std::size_t a = 0; a < 2; ++a)
    if (const auto s = slot_of(char(std::toupper(profile.rotary[a].letter))))
      d[std::size_t(*s)] += rad_to_deg(std::abs(m.to.rotary_rad[a] - m.from.rotary_rad[a]));
  if (profile.extruder_is_axis())
    if (const auto s = slot_of(char(std::toupper(profile.extruder_letter)))) d[std::size_t(*s)] += std::abs(m.extruder_mm);
  for (double& x : d)
    if (x < kAxisFuzz) x = 0.0;
  auto norm = [&](int first) {
    return std::sqrt(d[std::size_t(first)] * d[std::size_t(first)] + d[std::size_t(first + 1)] * d[std::size_t(first + 1)] +
                     d[std::size_t(first + 2)] * d[std::size_t(first + 2)]);
  };
  const double xyz = norm(kX), abc = norm(kA), uvw = norm(kU);
  Segment s;
  s.length = xyz > 0.0 ? xyz : uvw > 0.0 ? uvw : abc;
  s.pure_rotary = xyz == 0.0 && uvw == 0.0;
  if (s.length < kZeroLength) return s;
  double t_v = 0.0, t_a = 0.0;
  for (std::size_t i = 0; i < kSlots; ++i)
    if (d[i] > 0.0) {
      t_v = std::max(t_v, d[i] / limits.velocity[i]);
      t_a = std::max(t_a, d[i] / limits.acceleration[i]);
    }
  const double v_seg = t_v > 0.0 ? s.length / t_v : std::numeric_limits<double>::infinity();
  s.accel = t_a > 0.0 ? s.length / t_a : std::numeric_limits<double>::infinity();
  // G1: the programmed feed gives the path speed (G93's F is 1/minutes over the same length).
  s.reqvel = (!m.rapid && m.time_s > 0.0) ? std::min(v_seg, s.length / m.time_s) : v_seg;
  s.maxvel = std::min(v_seg, s.length / period);  // at least one cycle a line
  return s;
}

class TrajectoryPlanner {
 public:
  TrajectoryPlanner(std::vector<Segment> segments, const ControllerTimingOptions& o)
      : seg_(std::move(segments)), period_(o.servo_period_s), v_limit_(o.max_linear_velocity) {}

  //! Each line's share of the servo cycles, as the controller reports its current line: while two
  //! lines blend, the faster one's; in a line's last (split) cycle, its successor's.
  std::vector<double> run() {
    std::vector<double> time(seg_.size(), 0.0);
    std::vector<std::size_t> order;
    for (std::size_t i = 0; i < seg_.size(); ++i)
      if (seg_[i].length >= kZeroLength) order.push_back(i);
    for (std::size_t k = 0; k < order.size();) {
      Segment& tc = seg_[order[k]];
      Segment* nx = k + 1 < order.size() ? &seg_[order[k + 1]] : nullptr;
      tc.active = true;
      bool next_reported = false;
      if (tc.splitting) {
        // The rest of the line is covered in this cycle; a parabolic successor gets the whole cycle.
        tc.progress = tc.length;
        tc.remove = true;
        if (nx) {
          update(*nx);
          next_reported = true;
        }
      } else {
        update(tc);
        if (nx) {
          tc.blend_vel = blend_velocity(tc, *nx);
          if (!tc.stop && tc.on_final_decel && tc.v < tc.blend_vel) tc.blending_next = true;
          if (tc.blending_next) {
            nx->active = true;
            update(*nx);
            next_reported = nx->v > tc.v;
          }
        }
      }
      time[order[next_reported ? k + 1 : k]] += period_;
      if (tc.remove) ++k;
    }
    return time;
  }

 private:
  double target_vel(const Segment& s) const {
    return std::min({s.reqvel, s.maxvel, s.pure_rotary ? std::numeric_limits<double>::infinity() : v_limit_});
  }

  //! The speed below which a line hands over to the next (both then move).
  double blend_velocity(const Segment& a, const Segment& b) const {
    const double a1 = a.a_t(), a2 = b.a_t();
    auto triangle = [](const Segment& s) { return std::sqrt(s.a_t() * (s.finalized ? s.length : 0.5 * s.length)); };
    const double vr1 = std::min(triangle(a), target_vel(a)), vr2 = std::min(triangle(b), target_vel(b));
    const double t_reach = std::min(a.length / vr1, b.length / vr2);
    const double t_blend = std::min(t_reach, std::max(vr1 / a1, vr2 / a2));
    return std::min(vr1, t_blend * a1);
  }

  //! One cycle of a line: the trapezoid's step, then its end condition.
  void update(Segment& s) {
    const double T = period_, a = s.a_t(), vt = target_vel(s);
    const double dx = s.length - s.progress;
    const double h = 0.5 * a * T;
    const double disc = a * (2.0 * dx - s.v * T) + h * h;  // the final speed is 0: no tangent lines
    const double v_desired = -h + (disc > h * h ? std::sqrt(disc) : 0.0);
    const double v_new = std::clamp(v_desired, -vt, vt);
    const double acc = std::clamp((v_new - s.v) / T, -a, a);
    double v_next = s.v + acc * T;
    if (v_next < 0.0) {
      v_next = 0.0;
      if (dx < s.v * T) s.progress = s.length;
    } else {
      s.progress = std::clamp(s.progress + 0.5 * (s.v + v_next) * T, 0.0, s.length);
    }
    s.on_final_decel = std::abs(v_desired - v_next) < kVelEpsilon && acc < 0.0;
    s.v = v_next;
    end_condition(s, a);
  }

  void end_condition(Segment& s, double a) const {
    const double dx = s.length - s.progress;
    if (dx <= kZeroLength) {
      s.progress = s.length;
      s.splitting = true;
      if (s.stop) s.remove = true;
      return;
    }
    if (s.stop) return;
    const double v_avg = 0.5 * s.v;
    if (v_avg <= kVelEpsilon) return;
    double dt = dx / v_avg;
    if (std::abs(s.v / dt) > a) {
      // Stopping needs more than the line's deceleration: the time to cover dx braking at a.
      const double q = s.v * s.v - 2.0 * a * dx;
      dt = q >= 0.0 ? (s.v - std::sqrt(q)) / a : dx / s.v;
    }
    if (dt < kZeroLength) s.progress = s.length;
    if (dt < period_) s.splitting = true;
  }

  std::vector<Segment> seg_;
  double period_;
  double v_limit_;
};

}  // namespace

std::vector<double> linuxcnc_move_times(const std::vector<ExecutedMove>& moves, const MachineProfile& profile,
                                        const ControllerTimingOptions& options) {
  const Limits limits = axis_limits(profile, options);
  std::vector<Segment> segments;
  segments.reserve(moves.size());
  for (const ExecutedMove& m : moves) segments.push_back(make_segment(m, profile, limits, options.servo_period_s));
  // A change between G0 and G1 makes the earlier line stop.
  for (std::size_t i = 0; i + 1 < moves.size(); ++i)
    if (moves[i].rapid != moves[i + 1].rapid) segments[i].stop = true;
  if (!segments.empty()) {
    segments.back().finalized = false;
    segments.back().stop = true;  // the program ends at rest
  }
  return TrajectoryPlanner(std::move(segments), options).run();
}

std::optional<double> take_linuxcnc_time_s(ExecutionStats& executed, const MachineProfile& profile) {
  if (profile.controller != Controller::linuxcnc) return std::nullopt;
  const std::vector<double> times = linuxcnc_move_times(executed.executed_moves, profile);
  executed.executed_moves = {};
  return std::accumulate(times.begin(), times.end(), 0.0);
}

}  // namespace maam
