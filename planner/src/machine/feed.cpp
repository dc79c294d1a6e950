#include "maam/machine/feed.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

namespace maam {
namespace {

// Axis deltas below this count as "not moving" when a dialect decides which distance F applies
// to; LinuxCNC makes the same decision with a threshold of this order. Written G-code carries at
// most a few decimals, so real moves are far above it.
constexpr double kTinyDelta = 1e-7;

double linear_length_mm(const AxisConfig& from, const AxisConfig& to) {
  return (to.linear_mm - from.linear_mm).norm();
}

double rotary_length_deg(const AxisConfig& from, const AxisConfig& to) {
  const double d0 = rad_to_deg(to.rotary_rad[0] - from.rotary_rad[0]);
  const double d1 = rad_to_deg(to.rotary_rad[1] - from.rotary_rad[1]);
  return std::hypot(d0, d1);
}

bool linear_moves(const AxisConfig& from, const AxisConfig& to) {
  const Vec3 d = (to.linear_mm - from.linear_mm).cwiseAbs();
  return d.maxCoeff() >= kTinyDelta;
}

//! The distance F is a rate of, in the dialect's units (mm or deg); 0 when nothing it counts moves.
//! Not used by inverse_time, where F is a rate of whole moves.
double feed_distance(const AxisConfig& from, const AxisConfig& to, double tip_length_mm,
                     Dialect dialect) {
  switch (dialect) {
    case Dialect::rs274:
    case Dialect::marlin:
      // Marlin raises feeds to its minimum feedrate (M205 S/T): firmware_time_s's floor.
      return linear_moves(from, to) ? linear_length_mm(from, to) : rotary_length_deg(from, to);
    case Dialect::rrf_combined: {
      const double lin = linear_length_mm(from, to);
      const double rot = rotary_length_deg(from, to);
      return std::sqrt(lin * lin + rot * rot);
    }
    case Dialect::tcp:
      return tip_length_mm >= kTinyDelta ? tip_length_mm : rotary_length_deg(from, to);
    case Dialect::inverse_time:
      break;
  }
  return 0.0;
}

}  // namespace

double axis_limited_time_s(const AxisConfig& from, const AxisConfig& to, const MachineProfile& profile) {
  double t = 0.0;
  for (int i = 0; i < 3; ++i) {
    const double v = profile.linear[i].max_speed_mm_s;
    if (v > 0.0) t = std::max(t, std::abs(to.linear_mm[i] - from.linear_mm[i]) / v);
  }
  for (int i = 0; i < 2; ++i) {
    const double v = profile.rotary[i].max_speed_rad_s;
    if (v > 0.0) t = std::max(t, std::abs(to.rotary_rad[i] - from.rotary_rad[i]) / v);
  }
  return t;
}

double segment_time_s(const AxisConfig& from, const AxisConfig& to, double tip_length_mm,
                      double speed_mm_s, const MachineProfile& profile) {
  const double path_t = speed_mm_s > 0.0 ? std::abs(tip_length_mm) / speed_mm_s : 0.0;
  return std::max(path_t, axis_limited_time_s(from, to, profile));
}

double feed_word(const AxisConfig& from, const AxisConfig& to, double tip_length_mm, double time_s,
                 const MachineProfile& profile) {
  // A move that takes no time moves nothing: no rate describes it, and writers leave it out.
  if (!(time_s > 0.0) || !std::isfinite(time_s)) return 0.0;
  if (profile.dialect == Dialect::inverse_time) return 60.0 / time_s;
  return 60.0 * feed_distance(from, to, tip_length_mm, profile.dialect) / time_s;
}

double firmware_time_s(const AxisConfig& from, const AxisConfig& to, double tip_length_mm,
                       double feed, const MachineProfile& profile, double min_rate_per_s) {
  const double axis_t = axis_limited_time_s(from, to, profile);
  if (profile.dialect == Dialect::inverse_time) {
    if (axis_t <= 0.0) return 0.0;  // nothing moves: firmwares drop the move
    if (!(feed > 0.0)) return std::numeric_limits<double>::infinity();
    return std::max(60.0 / feed, axis_t);
  }
  const double distance = feed_distance(from, to, tip_length_mm, profile.dialect);
  if (distance <= 0.0) return axis_t;
  if (!(feed > 0.0)) return std::numeric_limits<double>::infinity();  // firmwares refuse F0 moves
  return std::max(distance / std::max(feed / 60.0, min_rate_per_s), axis_t);
}

}  // namespace maam
