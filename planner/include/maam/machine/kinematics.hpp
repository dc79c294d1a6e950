// A 5-axis machine as a kinematic chain: three linear axes moving the head, two rotary axes each
// on the table side or the head side. FK is composed from the chain; IK is closed form (two
// rotations about known axes: Paden-Kahan subproblem 2) and returns both solutions.
#pragma once

#include <array>
#include <optional>

#include "maam/geometry.hpp"

namespace maam {

enum class AxisSide { table, head };

struct LinearAxis {
  char letter = 'X';
  double min_mm = -1e9;                   //!< travel range [mm]
  double max_mm = 1e9;
  double max_speed_mm_s = 100.0;          //!< [mm/s]
  double max_accel_mm_s2 = 1000.0;        //!< [mm/s^2]
};

struct RotaryAxis {
  char letter = 'C';
  AxisSide side = AxisSide::table;
  Vec3 direction = Vec3::UnitZ();         //!< unit axis at the zero pose, machine frame; right-handed
  Vec3 pivot_mm = Vec3::Zero();           //!< a point on the axis at the zero pose, machine frame [mm]
  double min_rad = -kPi;                  //!< travel range, ignored when continuous
  double max_rad = kPi;
  bool continuous = false;                //!< unlimited turns (a slip-ring C)
  double max_speed_rad_s = deg_to_rad(50.0);
  double max_accel_rad_s2 = deg_to_rad(500.0);
};

//! Machine axis values. Rotary values are in the order of KinematicChain::rotary().
struct AxisConfig {
  Vec3 linear_mm = Vec3::Zero();
  std::array<double, 2> rotary_rad{0.0, 0.0};
};

//! Where the tool tip is and where the nozzle points, in the part frame.
struct ToolPose {
  Vec3 tip_mm = Vec3::Zero();
  Vec3 axis = Vec3::UnitZ();
};

//! Both rotary solutions that give one orientation; `count` is 0 (unreachable), 1 or 2.
struct OrientationSolutions {
  std::array<std::array<double, 2>, 2> rotary_rad{};
  int count = 0;
};

//! Rigid rotation by `angle_rad` about the axis' zero-pose line (through its pivot, along its
//! direction; right-handed).
Eigen::Isometry3d rotation_about(const RotaryAxis& axis, double angle_rad);

class KinematicChain {
 public:
  //! `rotary` in chain order: table axes from the machine base out to the part, then head axes
  //! from the carriage out to the tool (within a side, the first listed is nearest the base).
  //! `part_origin_mm`: the part frame's origin in the machine frame at the zero pose; part and
  //! machine axes are parallel there. At the zero pose the nozzle points along machine +Z.
  KinematicChain(std::array<RotaryAxis, 2> rotary, Vec3 part_origin_mm);

  const std::array<RotaryAxis, 2>& rotary() const { return rotary_; }
  const Vec3& part_origin_mm() const { return part_origin_mm_; }

  //! Rigid transform taking part-frame points into the machine frame for these rotary values.
  Eigen::Isometry3d part_to_machine(const std::array<double, 2>& rotary_rad) const;
  //! Rigid transform of the head (carriage frame -> machine frame) for these axis values; the tool
  //! offset is a point in the carriage frame.
  Eigen::Isometry3d head_to_machine(const AxisConfig& q) const;

  //! Forward kinematics: tip position and nozzle axis in the part frame.
  ToolPose forward(const AxisConfig& q, const Vec3& tool_offset_mm) const;
  //! Nozzle axis in the part frame for these rotary values (independent of the linear axes).
  Vec3 orientation(const std::array<double, 2>& rotary_rad) const;

  //! Both rotary solutions for nozzle axis `n` (part frame), principal values in (-pi, pi].
  //! At the singularity the undetermined axis takes `singular_hint_rad`.
  OrientationSolutions inverse_orientation(const Vec3& n, double singular_hint_rad = 0.0) const;
  //! Linear axis values that put the tip of the tool with `tool_offset_mm` at part point `p_mm`.
  Vec3 linear_for(const Vec3& p_mm, const std::array<double, 2>& rotary_rad,
                  const Vec3& tool_offset_mm) const;

  //! Index (0 or 1) of the rotary axis left undetermined when the nozzle is along
  //! singular_direction(): the "C" of the paper.
  int singular_axis() const { return singular_axis_; }
  //! The part-frame direction where the IK degenerates (the C axis seen from the part).
  const Vec3& singular_direction() const { return singular_direction_; }
  //! Angle [rad] between `n` and the singular direction, folded to [0, pi/2] (both poles count).
  double singular_angle(const Vec3& n) const;

 private:
  //! The turn of rotary axis `i` by `angle_rad` about its pivot, from the axis's precomputed K.
  Eigen::Isometry3d turn(std::size_t i, double angle_rad) const;

  std::array<RotaryAxis, 2> rotary_;
  //! Per axis the cross-product matrix K of its direction and K squared: Rodrigues' rotation
  //! I + sin(t) K + (1 - cos(t)) K^2 needs only them, and the chain turns axes millions of times.
  std::array<Eigen::Matrix3d, 2> cross_{}, cross_squared_{};
  Vec3 part_origin_mm_;
  int singular_axis_ = 1;
  Vec3 singular_direction_ = Vec3::UnitZ();
};

//! `rotary_rad` with each continuous axis at its turn nearest `reference_rad`; limited axes keep
//! their absolute values.
inline std::array<double, 2> unwrap_rotary(const std::array<double, 2>& rotary_rad,
                                           const std::array<double, 2>& reference_rad,
                                           const std::array<bool, 2>& continuous) {
  std::array<double, 2> out = rotary_rad;
  for (std::size_t a = 0; a < 2; ++a)
    if (continuous[a]) out[a] = unwrap_near(rotary_rad[a], reference_rad[a]);
  return out;
}

}  // namespace maam
