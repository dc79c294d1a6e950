#include "maam/machine/kinematics.hpp"

#include <algorithm>
#include <stdexcept>

namespace maam {

// Rodrigues' formula: one sincos, no 4x4 products on this hot path.
Eigen::Isometry3d rotation_about(const RotaryAxis& axis, double angle_rad) {
  const Vec3& k = axis.direction;
  const double s = std::sin(angle_rad);
  const double c = std::cos(angle_rad);
  Eigen::Matrix3d kx;
  kx << 0.0, -k.z(), k.y(), k.z(), 0.0, -k.x(), -k.y(), k.x(), 0.0;
  Eigen::Isometry3d t;
  t.linear() = Eigen::Matrix3d::Identity() + s * kx + (1.0 - c) * (kx * kx);
  t.translation() = axis.pivot_mm - t.linear() * axis.pivot_mm;
  t.makeAffine();
  return t;
}

namespace {

//! Signed angle about unit `w` that turns `from` onto `to` (both projected onto the plane normal
//! to w); `fallback` when `from` or `to` lies along w, where any angle is a solution.
double angle_about(const Vec3& w, const Vec3& from, const Vec3& to, double fallback) {
  const Vec3 a = from - w * w.dot(from);
  const Vec3 b = to - w * w.dot(to);
  constexpr double kDegenerate = 1e-12;
  if (a.squaredNorm() < kDegenerate || b.squaredNorm() < kDegenerate) return fallback;
  return std::atan2(w.dot(a.cross(b)), a.dot(b));
}

//! Paden-Kahan subproblem 2 for directions: the angles (t1, t2) with
//! R(w1, t1) R(w2, t2) u = v. Returns how many of the two solutions exist (0 or 2).
int rotate_two_axes(const Vec3& w1, const Vec3& w2, const Vec3& u, const Vec3& v, double hint1,
                    double hint2, std::array<std::array<double, 2>, 2>& out) {
  const double a = w1.dot(w2);
  const double s2 = 1.0 - a * a;  // |w1 x w2|^2, > 0 for non-parallel axes
  const double alpha = (w1.dot(v) - a * w2.dot(u)) / s2;
  const double beta = (w2.dot(u) - a * w1.dot(v)) / s2;
  double gamma2 = (u.squaredNorm() - alpha * alpha - beta * beta - 2.0 * alpha * beta * a) / s2;
  // Orientations a hair outside the reachable cone (rounding) take the boundary solution.
  constexpr double kReachTolerance = 1e-9;
  if (gamma2 < -kReachTolerance) return 0;
  gamma2 = std::max(gamma2, 0.0);
  const double gamma = std::sqrt(gamma2);
  const Vec3 w12 = w1.cross(w2);
  for (int k = 0; k < 2; ++k) {
    const Vec3 c = alpha * w1 + beta * w2 + (k == 0 ? gamma : -gamma) * w12;
    out[k][1] = wrap_angle(angle_about(w2, u, c, hint2));
    out[k][0] = wrap_angle(angle_about(w1, c, v, hint1));
  }
  return 2;
}

}  // namespace

KinematicChain::KinematicChain(std::array<RotaryAxis, 2> rotary, Vec3 part_origin_mm)
    : rotary_(std::move(rotary)), part_origin_mm_(std::move(part_origin_mm)) {
  for (std::size_t i = 0; i < 2; ++i) {
    const Vec3& k = rotary_[i].direction.normalized();
    rotary_[i].direction = k;
    cross_[i] << 0.0, -k.z(), k.y(), k.z(), 0.0, -k.x(), -k.y(), k.x(), 0.0;
    cross_squared_[i] = cross_[i] * cross_[i];
  }
  if (rotary_[0].side == AxisSide::head && rotary_[1].side == AxisSide::table)
    throw std::invalid_argument("rotary axes must list table axes before head axes");
  if (std::abs(rotary_[0].direction.dot(rotary_[1].direction)) > 1.0 - 1e-9)
    throw std::invalid_argument("the two rotary axes are parallel: orientations are not reachable");
  // The IK degenerates when the nozzle lies along the axis nearest the part on the table side
  // (it only spins the part about the nozzle), or along the first head axis when the table has no
  // rotary axis (it only spins the head about the nozzle). Part and machine axes are parallel at
  // the zero pose, so that axis's zero-pose direction is the part-frame direction.
  const bool both_table = rotary_[1].side == AxisSide::table;
  singular_axis_ = both_table ? 1 : 0;
  singular_direction_ = rotary_[singular_axis_].direction;
}

Eigen::Isometry3d KinematicChain::turn(std::size_t i, double angle_rad) const {
  const double s = std::sin(angle_rad);
  const double c = std::cos(angle_rad);
  Eigen::Isometry3d t;
  t.linear() = Eigen::Matrix3d::Identity() + s * cross_[i] + (1.0 - c) * cross_squared_[i];
  t.translation() = rotary_[i].pivot_mm - t.linear() * rotary_[i].pivot_mm;
  t.makeAffine();
  return t;
}

Eigen::Isometry3d KinematicChain::part_to_machine(const std::array<double, 2>& rotary_rad) const {
  Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
  for (std::size_t i = 0; i < 2; ++i)
    if (rotary_[i].side == AxisSide::table) t = t * turn(i, rotary_rad[i]);
  t.translate(part_origin_mm_);
  return t;
}

Eigen::Isometry3d KinematicChain::head_to_machine(const AxisConfig& q) const {
  Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
  t.translate(q.linear_mm);
  for (std::size_t i = 0; i < 2; ++i)
    if (rotary_[i].side == AxisSide::head) t = t * turn(i, q.rotary_rad[i]);
  return t;
}

ToolPose KinematicChain::forward(const AxisConfig& q, const Vec3& tool_offset_mm) const {
  const Eigen::Isometry3d part = part_to_machine(q.rotary_rad);
  const Eigen::Isometry3d head = head_to_machine(q);
  const Eigen::Isometry3d machine_to_part = part.inverse(Eigen::Isometry);
  ToolPose pose;
  pose.tip_mm = machine_to_part * (head * tool_offset_mm);
  pose.axis = machine_to_part.linear() * (head.linear() * Vec3::UnitZ());
  return pose;
}

Vec3 KinematicChain::orientation(const std::array<double, 2>& rotary_rad) const {
  AxisConfig q;
  q.rotary_rad = rotary_rad;
  const Eigen::Matrix3d part = part_to_machine(rotary_rad).linear();
  const Eigen::Matrix3d head = head_to_machine(q).linear();
  return part.transpose() * (head * Vec3::UnitZ());
}

OrientationSolutions KinematicChain::inverse_orientation(const Vec3& n, double singular_hint_rad) const {
  // Orientation equation: R_table^T R_head e_z = n, written as R(w1, t1) R(w2, t2) u = v.
  const Vec3& d0 = rotary_[0].direction;
  const Vec3& d1 = rotary_[1].direction;
  const Vec3 ez = Vec3::UnitZ();
  const Vec3 unit_n = n.normalized();
  OrientationSolutions result;
  std::array<std::array<double, 2>, 2> t{};
  const bool hint_on_0 = singular_axis_ == 0;
  if (rotary_[1].side == AxisSide::table) {
    // Both on the table: R_0 R_1 n = e_z.
    const double h0 = hint_on_0 ? singular_hint_rad : 0.0;
    const double h1 = hint_on_0 ? 0.0 : singular_hint_rad;
    result.count = rotate_two_axes(d0, d1, unit_n, ez, h0, h1, t);
    for (int k = 0; k < result.count; ++k) result.rotary_rad[k] = {t[k][0], t[k][1]};
  } else if (rotary_[0].side == AxisSide::head) {
    // Both on the head: R_0 R_1 e_z = n.
    result.count = rotate_two_axes(d0, d1, ez, unit_n, singular_hint_rad, 0.0, t);
    for (int k = 0; k < result.count; ++k) result.rotary_rad[k] = {t[k][0], t[k][1]};
  } else {
    // Table axis 0, head axis 1: R_0 n = R_1 e_z, i.e. R(d1, -t1) R(d0, t0) n = e_z.
    result.count = rotate_two_axes(d1, d0, unit_n, ez, 0.0, singular_hint_rad, t);
    for (int k = 0; k < result.count; ++k) result.rotary_rad[k] = {t[k][1], wrap_angle(-t[k][0])};
  }
  if (result.count == 2) {
    const auto& a = result.rotary_rad[0];
    const auto& b = result.rotary_rad[1];
    if (std::abs(wrap_angle(a[0] - b[0])) < 1e-12 && std::abs(wrap_angle(a[1] - b[1])) < 1e-12)
      result.count = 1;
  }
  return result;
}

Vec3 KinematicChain::linear_for(const Vec3& p_mm, const std::array<double, 2>& rotary_rad,
                                const Vec3& tool_offset_mm) const {
  AxisConfig q;
  q.rotary_rad = rotary_rad;  // linear axes zero: the head transform is its rotary part only
  return part_to_machine(rotary_rad) * p_mm - head_to_machine(q) * tool_offset_mm;
}

double KinematicChain::singular_angle(const Vec3& n) const {
  const double c = std::abs(n.normalized().dot(singular_direction_));
  return std::acos(std::min(1.0, c));
}

}  // namespace maam
