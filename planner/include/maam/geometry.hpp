// Small geometric helpers shared by the planner: vector aliases and angle arithmetic.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cmath>
#include <numbers>

namespace maam {

using Vec3 = Eigen::Vector3d;

constexpr double kPi = std::numbers::pi;

constexpr double deg_to_rad(double deg) { return deg * kPi / 180.0; }
constexpr double rad_to_deg(double rad) { return rad * 180.0 / kPi; }

//! Angle folded into (-pi, pi].
inline double wrap_angle(double angle_rad) {
  double a = std::remainder(angle_rad, 2.0 * kPi);
  if (a <= -kPi) a += 2.0 * kPi;
  return a;
}

//! The representative of `angle_rad` (mod 2 pi) closest to `reference_rad`.
inline double unwrap_near(double angle_rad, double reference_rad) {
  return reference_rad + wrap_angle(angle_rad - reference_rad);
}

}  // namespace maam
