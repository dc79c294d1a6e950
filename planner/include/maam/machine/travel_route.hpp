// The machine moves of a travel between two printed paths: lift along the nozzle, rise to a
// height when the rotaries turn far, move across, come down over the next start, approach it along
// its nozzle. The writer writes them, and the planner and the G-code input check them; a route
// other than the profile's is their answer to a travel that collides.
#pragma once

#include <optional>
#include <vector>

#include "maam/machine/kinematics.hpp"
#include "maam/machine/machine_profile.hpp"

namespace maam {

struct TravelRoute {
  //! Lift along the nozzle at both ends [mm]; none: the profile's.
  std::optional<double> lift_mm;
  //! Machine Z the head rises to before it crosses [mm]; none: the profile's rule (its safe height
  //! when the rotaries turn more than its threshold, else no rise).
  std::optional<double> height_mm;
  //! At the height, the rotaries turn in place before the head moves across (else both at once).
  bool turn_at_height = false;
  bool is_default() const { return !lift_mm && !height_mm && !turn_at_height; }
};

//! One pose a travel passes; the move into it is made with `tool`.
struct TravelPose {
  AxisConfig axes;
  int tool = 0;
  //! The part-frame tip, where the route defines it (along a nozzle); else it follows from FK.
  std::optional<Vec3> tip_mm;
};

//! The larger of the two rotary axes' turns from `a` to `b`: what the profile's reorientation
//! threshold is held against.
double rotary_turn_rad(const AxisConfig& a, const AxisConfig& b);

//! The end of a path lifted along its nozzle by the route's lift.
TravelPose lifted_pose(const KinematicChain& chain, const MachineProfile& profile, const AxisConfig& from, int tool,
                       const TravelRoute& route);

//! From a lifted head (or wherever the start code left the machine), holding `lifted_tool`, to `to`
//! with `tool`, in order, the last being `to` itself. A travel that rises changes the tool at the
//! height, one that does not at once. Moves that do not change the axes are kept (a writer
//! leaves them out).
std::vector<TravelPose> arrival_poses(const KinematicChain& chain, const MachineProfile& profile,
                                      const AxisConfig& lifted, int lifted_tool, const AxisConfig& to, int tool,
                                      const TravelRoute& route);

//! The whole travel from the end of a path: lifted_pose, then the arrival.
std::vector<TravelPose> travel_poses(const KinematicChain& chain, const MachineProfile& profile,
                                     const AxisConfig& from, int from_tool, const AxisConfig& to, int to_tool,
                                     const TravelRoute& route);

//! The routes tried, in order, when the profile's collides: a higher lift, the rise to a height
//! with the turn during the crossing, then with the turn in place at the height, then higher.
std::vector<TravelRoute> travel_reroutes(const MachineProfile& profile, const AxisConfig& from, const AxisConfig& to);

}  // namespace maam
