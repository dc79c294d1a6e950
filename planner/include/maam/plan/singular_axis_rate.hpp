// Rate shaping of the singular axis inside one toolpath (after ALGORITHM.md step 2). Near the
// singular direction a small turn of the nozzle about it costs the singular axis (the paper's C)
// a large turn: C then sets the tip speed. Turning each nozzle axis about the singular direction
// by at most a tolerance, C is kept to a rate per mm of tip path where the tolerance allows, so
// its turn is spread over more of the path instead of crowded where the nozzle passes the pole.
// The tilt away from the singular direction is kept, so no orientation enters or leaves the cone.
#pragma once

#include <cstddef>
#include <span>

#include "maam/machine/kinematics.hpp"

namespace maam {

struct SingularAxisRateSettings {
  //! The singular axis's largest turn per mm of tip path [rad/mm]; 0 turns the shaping off.
  double max_rad_per_mm = 0.0;
  //! A controller that stops at the end of every line that turns it (LinuxCNC) holds a turn of at
  //! most a t^2 / 2 in a line of time t = L / v: the largest turn per squared mm [rad/mm^2], 0 none.
  double max_rad_per_mm2 = 0.0;
  //! How far a nozzle axis may be turned about the singular direction [rad].
  double tolerance_rad = 0.0;

  bool enabled() const { return max_rad_per_mm > 0.0 && tolerance_rad > 0.0; }
};

//! Rewrites `orientations` in place (a toolpath's, `positions` its tips) and returns how many
//! changed. `hint_rad`: where the singular axis stands before the toolpath (picks the branch).
//! `singular_rad` (one per waypoint) receives the singular axis's value on that branch, unwrapped:
//! the value to take where a nozzle axis lies on the singular direction and the IK leaves it open.
//! It is left as it was when nothing is shaped.
//! Where no sequence within the tolerance keeps the rate, the tolerance wins: the rate is
//! exceeded there and the feed writer slows the tip as before.
std::size_t shape_singular_axis_rate(std::span<Vec3> orientations, std::span<const Vec3> positions,
                                     const KinematicChain& chain, const SingularAxisRateSettings& settings,
                                     double hint_rad, std::span<double> singular_rad);

}  // namespace maam
