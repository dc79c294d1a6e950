#include "maam/plan/travel_check.hpp"

namespace maam {

bool travel_free(const MotionValidator& motion, const Waypoint& printed, const AxisConfig& from, int from_tool,
                 const std::vector<TravelPose>& poses, const MachineProfile* profile) {
  if (profile)
    for (const TravelPose& p : poses)
      if (!profile->linear_in_range(p.axes.linear_mm)) return false;
  CandidatePose previous{&printed, from, from_tool};
  for (const TravelPose& p : poses) {
    const CandidatePose next{&printed, p.axes, p.tool};
    if (!motion.check_motion(previous, next)) return false;
    previous = next;
  }
  return true;
}

std::optional<TravelRoute> free_reroute(const MotionValidator& motion, const Waypoint& printed,
                                        const KinematicChain& chain, const MachineProfile& profile,
                                        const AxisConfig& from, int from_tool, const AxisConfig& to, int to_tool) {
  for (const TravelRoute& route : travel_reroutes(profile, from, to))
    if (travel_free(motion, printed, from, from_tool, travel_poses(chain, profile, from, from_tool, to, to_tool, route),
                    &profile))
      return route;
  return std::nullopt;
}

}  // namespace maam
