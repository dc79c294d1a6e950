// A travel's moves against the material printed so far, and the first free re-route when the
// route asked for collides: one rule for the planner's travels and the G-code input's.
#pragma once

#include <optional>
#include <vector>

#include "maam/collision/collision.hpp"
#include "maam/machine/travel_route.hpp"
#include "maam/waypoint.hpp"

namespace maam {

//! Whether each move from `from` through `poses` is free, against what is printed up to
//! `printed` (its print order). `profile` set: every pose must also keep the linear axes in range.
bool travel_free(const MotionValidator& motion, const Waypoint& printed, const AxisConfig& from, int from_tool,
                 const std::vector<TravelPose>& poses, const MachineProfile* profile = nullptr);

//! The first of travel_reroutes(profile, from, to) whose moves are free and in range; none when
//! no route is free.
std::optional<TravelRoute> free_reroute(const MotionValidator& motion, const Waypoint& printed,
                                        const KinematicChain& chain, const MachineProfile& profile,
                                        const AxisConfig& from, int from_tool, const AxisConfig& to, int to_tool);

}  // namespace maam
