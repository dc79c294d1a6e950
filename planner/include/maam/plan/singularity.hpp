// Singular-region processing of one toolpath (ALGORITHM.md step 2): runs of waypoints whose nozzle
// lies within the singular cone get new orientations so the undetermined rotary axis moves
// smoothly: anchored start/end runs, minor-arc projection or the flip to the other IK solution.
#pragma once

#include <cstddef>
#include <span>
#include <vector>

#include "maam/machine/kinematics.hpp"

namespace maam {

enum class SingularRunKind {
  start,           //!< touches the toolpath's start: takes the orientation of the anchor after it
  end,             //!< touches the toolpath's end: takes the orientation of the anchor before it
  whole_toolpath,  //!< no anchor: the singular axis stays where the machine is
  minor_arc,       //!< anchors within 90 deg: projected onto the cone boundary between them
  flip,            //!< anchors further apart: interpolated to the other IK solution of the end anchor
};

const char* to_string(SingularRunKind kind);

struct SingularRun {
  std::size_t first = 0;                  //!< index of the first singular waypoint of the run
  std::size_t last = 0;                   //!< index of the last one (inclusive)
  SingularRunKind kind = SingularRunKind::minor_arc;
};

//! Rewrites `orientations` of the singular runs in place and returns the runs found.
//! `machine_singular_rad`: the singular axis's current value, used by a whole-toolpath run.
std::vector<SingularRun> process_singular_runs(std::span<Vec3> orientations, const KinematicChain& chain,
                                               double singular_angle_rad, double machine_singular_rad);

//! The IK solution used as the canonical branch for anchors: the one whose tilt (the axis that is
//! not singular) is <= 0, as the dataset's B = -acos(nz).
std::array<double, 2> canonical_solution(const KinematicChain& chain, const Vec3& n, double hint_rad);

}  // namespace maam
