#include "maam/collision/bead.hpp"

#include <algorithm>
#include <cmath>

namespace maam {

Bead make_bead(const Waypoint& from, const Waypoint& to) {
  const Vec3 n_from = from.orientation.normalized(), n_to = to.orientation.normalized();
  // The bead's top follows the nozzle tips from one waypoint to the next, so it hangs the smaller
  // of the two thicknesses below them: with the larger one, a thin end's bead would stand above
  // its own tip. What lies deeper belongs to the layer underneath, which has its own beads.
  const double width = std::max(from.width_mm, to.width_mm);
  const double thickness = std::min(from.thickness_mm, to.thickness_mm);
  Bead bead;
  bead.a_mm = from.position_mm - n_from * (0.5 * thickness);
  bead.b_mm = to.position_mm - n_to * (0.5 * thickness);
  bead.rounding_mm = 0.5 * std::min(width, thickness);
  const double half_span = 0.5 * std::abs(width - thickness);

  const Vec3 d = bead.b_mm - bead.a_mm;
  const double len = d.norm();
  const Vec3 along = len > 0.0 ? Vec3(d / len) : Vec3::Zero();
  Vec3 up = n_from + n_to;
  up = up.squaredNorm() > 1e-12 ? up.normalized() : n_to;
  up -= along * along.dot(up);  // the nozzle axis across the line
  if (up.squaredNorm() < 1e-12) {
    // The path runs along the nozzle axis: any direction across it will do.
    up = along.cross(std::abs(along.x()) < 0.9 ? Vec3::UnitX() : Vec3::UnitY());
  }
  up.normalize();
  Vec3 across = along.cross(up);
  if (len <= 0.0) across = up.cross(std::abs(up.x()) < 0.9 ? Vec3::UnitX() : Vec3::UnitY()).normalized();
  bead.span_mm = (width >= thickness ? across : up) * half_span;
  bead.a_mm -= along * half_span;
  bead.b_mm += along * half_span;
  return bead;
}

Bead placed(const Bead& bead, const Eigen::Isometry3d& transform) {
  Bead out = bead;
  out.a_mm = transform * bead.a_mm;
  out.b_mm = transform * bead.b_mm;
  out.span_mm = transform.linear() * bead.span_mm;
  return out;
}

Vec3 closest_point_on_core(const Bead& bead, const Vec3& p) {
  // The rectangle's sides are perpendicular: the two parameters clamp independently.
  const Vec3 d = bead.b_mm - bead.a_mm;
  const Vec3 r = p - bead.a_mm;
  const double dd = d.squaredNorm(), ss = bead.span_mm.squaredNorm();
  const double s = dd > 0.0 ? std::clamp(r.dot(d) / dd, 0.0, 1.0) : 0.0;
  const double t = ss > 0.0 ? std::clamp(r.dot(bead.span_mm) / ss, -1.0, 1.0) : 0.0;
  return bead.a_mm + s * d + t * bead.span_mm;
}

double bead_distance(const Bead& bead, const Vec3& p) {
  return (p - closest_point_on_core(bead, p)).norm() - bead.rounding_mm;
}

std::array<Vec3, 4> core_corners(const Bead& bead) {
  return {bead.a_mm - bead.span_mm, bead.a_mm + bead.span_mm, bead.b_mm + bead.span_mm, bead.b_mm - bead.span_mm};
}

void bead_bounds(const Bead& bead, Vec3& lower, Vec3& upper) {
  const auto c = core_corners(bead);
  lower = c[0], upper = c[0];
  for (const Vec3& p : c) lower = lower.cwiseMin(p), upper = upper.cwiseMax(p);
  lower.array() -= bead.rounding_mm;
  upper.array() += bead.rounding_mm;
}

}  // namespace maam
