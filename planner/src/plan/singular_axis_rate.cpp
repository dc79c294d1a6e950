#include "maam/plan/singular_axis_rate.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <vector>

namespace maam {

namespace {

//! The tip path turns by more than 60 deg at waypoint i.
bool is_corner(std::span<const Vec3> positions, std::size_t i) {
  const Vec3 a = positions[i] - positions[i - 1], b = positions[i + 1] - positions[i];
  const double na = a.norm(), nb = b.norm();
  return na > 0.0 && nb > 0.0 && a.dot(b) < 0.5 * na * nb;
}

//! Each waypoint's band for the singular axis and each segment's allowed turn.
struct Bands {
  std::vector<double> lo, hi, step;
  //! Per segment, the multiple of `step` allowed.
  std::vector<double> scale;
  //! Backward results: the values from which the rest of the path keeps the allowed turns.
  std::vector<double> blo, bhi;

  //! Backward over waypoints [first, last] with each segment's scale times `factor`; false where
  //! no value can keep them.
  bool reachable(std::size_t first, std::size_t last, double factor) {
    blo[last] = lo[last];
    bhi[last] = hi[last];
    for (std::size_t i = last; i-- > first;) {
      const double d = factor * scale[i] * step[i];
      blo[i] = std::max(lo[i], blo[i + 1] - d);
      bhi[i] = std::min(hi[i], bhi[i + 1] + d);
      if (blo[i] > bhi[i]) return false;
    }
    return true;
  }

  //! The least factor >= 1 with which [first, last] is reachable (to 1 %); the reachable sets are
  //! left for it. As the factor grows only the bands remain, and they are never empty; 0 if even
  //! a huge factor does not do (segments too short for any bound).
  double least_factor(std::size_t first, std::size_t last) {
    if (reachable(first, last, 1.0)) return 1.0;
    double feasible = 2.0;
    while (!reachable(first, last, feasible))
      if ((feasible *= 2.0) > 1e30) return 0.0;
    double infeasible = feasible / 2.0;
    while (feasible / infeasible > 1.01) {
      const double mid = std::sqrt(feasible * infeasible);
      (reachable(first, last, mid) ? feasible : infeasible) = mid;
    }
    reachable(first, last, feasible);
    return feasible;
  }
};

}  // namespace

std::size_t shape_singular_axis_rate(std::span<Vec3> orientations, std::span<const Vec3> positions,
                                     const KinematicChain& chain, const SingularAxisRateSettings& settings,
                                     double hint_rad, std::span<double> singular_rad) {
  const std::size_t n = orientations.size();
  if (!settings.enabled() || n < 2 || positions.size() != n || singular_rad.size() != n) return 0;
  const std::size_t sa = std::size_t(chain.singular_axis());
  const std::size_t tilt = 1 - sa;

  // One IK branch followed along the path, the singular axis unwrapped: its turns are then the
  // machine's whichever branch the graph picks later (the other branch turns the same amounts).
  std::vector<std::array<double, 2>> q(n);
  std::array<double, 2> previous{0.0, 0.0};
  previous[sa] = hint_rad;
  for (std::size_t i = 0; i < n; ++i) {
    const OrientationSolutions s = chain.inverse_orientation(orientations[i], previous[sa]);
    if (s.count == 0) return 0;  // unreachable orientations: left for the graph to report
    double best = std::numeric_limits<double>::infinity();
    for (int k = 0; k < s.count; ++k) {
      std::array<double, 2> r = s.rotary_rad[std::size_t(k)];
      r[sa] = unwrap_near(r[sa], previous[sa]);
      // The first waypoint takes the canonical (tilt <= 0) branch on a tie.
      const double cost = i == 0 ? std::abs(r[sa] - previous[sa]) + (r[tilt] > 0.0 ? 1e-9 : 0.0)
                                 : std::abs(r[sa] - previous[sa]) + std::abs(r[tilt] - previous[tilt]);
      if (cost < best) {
        best = cost;
        q[i] = r;
      }
    }
    previous = q[i];
  }

  // Turning about the singular direction by d moves the nozzle axis by 2 asin(sin(theta) sin(d/2)),
  // theta its angle from that direction: the band is the d that keeps this within the tolerance.
  const double half_tol = std::sin(settings.tolerance_rad / 2.0);
  Bands b{std::vector<double>(n), std::vector<double>(n), std::vector<double>(n, 0.0), std::vector<double>(n, 1.0),
          std::vector<double>(n), std::vector<double>(n)};
  for (std::size_t i = 0; i < n; ++i) {
    const double sin_theta = orientations[i].normalized().cross(chain.singular_direction()).norm();
    const double d = sin_theta <= half_tol ? kPi : 2.0 * std::asin(half_tol / sin_theta);
    b.lo[i] = q[i][sa] - d;
    b.hi[i] = q[i][sa] + d;
    if (i + 1 == n) continue;
    const double length = (positions[i + 1] - positions[i]).norm();
    // A turn in place is the feed writer's to time: not bounded here.
    if (length < 1e-9) {
      b.step[i] = 2.0 * kPi;
      continue;
    }
    b.step[i] = settings.max_rad_per_mm * length;
    if (settings.max_rad_per_mm2 > 0.0) b.step[i] = std::min(b.step[i], settings.max_rad_per_mm2 * length * length);
  }

  // Where no sequence within the bands keeps the rate, the least multiple of it that one does,
  // found per window between corners of the tip path (a zigzag's turns): one pass near the pole
  // does not hold back every other pass of the toolpath. Then the least common factor on top that
  // joins the windows up.
  for (std::size_t first = 0; first + 1 < n;) {
    std::size_t last = first + 1;
    while (last + 1 < n && !is_corner(positions, last)) ++last;
    const double factor = b.least_factor(first, last);
    if (factor == 0.0) return 0;
    std::fill(b.scale.begin() + std::ptrdiff_t(first), b.scale.begin() + std::ptrdiff_t(last), factor);
    first = last;
  }
  const double factor = b.least_factor(0, n - 1);
  if (factor == 0.0) return 0;

  // Forward: as near the given value as the allowed turns and the rest of the path allow.
  std::size_t changed = 0;
  double value = std::clamp(q[0][sa], b.blo[0], b.bhi[0]);
  for (std::size_t i = 0; i < n; ++i) {
    if (i > 0) {
      const double d = factor * b.scale[i - 1] * b.step[i - 1];
      const double a = std::max(b.blo[i], value - d);
      value = std::clamp(q[i][sa], a, std::max(a, std::min(b.bhi[i], value + d)));
    }
    singular_rad[i] = value;
    if (value == q[i][sa]) continue;
    std::array<double, 2> r = q[i];
    r[sa] = value;
    orientations[i] = chain.orientation(r);
    ++changed;
  }
  return changed;
}

}  // namespace maam
