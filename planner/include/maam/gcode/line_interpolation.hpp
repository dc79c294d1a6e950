// Where the controller has the tool partway along one G1 line: the machine axes move linearly
// (the tip follows the forward kinematics), or, in TCP mode, the tip moves linearly with the
// rotaries. The writer joins short segments into one line only where every waypoint lies this
// close to it; the pose check holds it to the same.
#pragma once

#include "maam/machine/kinematics.hpp"

namespace maam {

//! How far a waypoint inside a joined line may be from it: tip, and nozzle axis.
constexpr double kJoinedLineToleranceMm = 0.025;
constexpr double kJoinedLineToleranceDeg = 0.5;

struct LineEnds {
  AxisConfig from, to;                    //!< machine axes
  Vec3 from_tip_mm = Vec3::Zero(), to_tip_mm = Vec3::Zero();  //!< part frame
};

struct LinePoint {
  double s = 0.0;                         //!< share of the line, 0 to 1
  Vec3 tip_mm = Vec3::Zero();
  Vec3 axis = Vec3::UnitZ();
};

//! The pose at share `s` of the line.
LinePoint point_along(const KinematicChain& chain, const LineEnds& line, double s, bool tcp, const Vec3& tool_offset_mm);

//! The line's point nearest `p` (searched finely enough for the tolerances above).
LinePoint nearest_along(const KinematicChain& chain, const LineEnds& line, const Vec3& p, bool tcp,
                        const Vec3& tool_offset_mm);

}  // namespace maam
