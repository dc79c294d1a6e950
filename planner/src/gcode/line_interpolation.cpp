#include "maam/gcode/line_interpolation.hpp"

#include <algorithm>

namespace maam {

LinePoint point_along(const KinematicChain& chain, const LineEnds& line, double s, bool tcp, const Vec3& tool_offset_mm) {
  AxisConfig q;
  q.linear_mm = (1.0 - s) * line.from.linear_mm + s * line.to.linear_mm;
  for (std::size_t r = 0; r < 2; ++r) q.rotary_rad[r] = (1.0 - s) * line.from.rotary_rad[r] + s * line.to.rotary_rad[r];
  LinePoint p;
  p.s = s;
  p.axis = chain.orientation(q.rotary_rad);
  p.tip_mm = tcp ? Vec3((1.0 - s) * line.from_tip_mm + s * line.to_tip_mm) : chain.forward(q, tool_offset_mm).tip_mm;
  return p;
}

LinePoint nearest_along(const KinematicChain& chain, const LineEnds& line, const Vec3& p, bool tcp,
                        const Vec3& tool_offset_mm) {
  // A coarse scan, then a ternary search in the best interval: the distance is smooth along a
  // line and has one minimum near a waypoint that lies on it.
  constexpr int kScan = 32;
  int best = 0;
  double best_d = (point_along(chain, line, 0.0, tcp, tool_offset_mm).tip_mm - p).norm();
  for (int k = 1; k <= kScan; ++k) {
    const double d = (point_along(chain, line, double(k) / kScan, tcp, tool_offset_mm).tip_mm - p).norm();
    if (d < best_d) {
      best_d = d;
      best = k;
    }
  }
  double lo = std::max(0.0, double(best - 1) / kScan), hi = std::min(1.0, double(best + 1) / kScan);
  for (int it = 0; it < 40; ++it) {
    const double m1 = lo + (hi - lo) / 3.0, m2 = hi - (hi - lo) / 3.0;
    const double d1 = (point_along(chain, line, m1, tcp, tool_offset_mm).tip_mm - p).norm();
    const double d2 = (point_along(chain, line, m2, tcp, tool_offset_mm).tip_mm - p).norm();
    if (d1 < d2) hi = m2;
    else lo = m1;
  }
  return point_along(chain, line, 0.5 * (lo + hi), tcp, tool_offset_mm);
}

}  // namespace maam
