#include "maam/machine/travel_route.hpp"

#include <algorithm>
#include <cmath>

namespace maam {
namespace {

Vec3 tool_offset(const MachineProfile& profile, int tool) {
  return profile.tools.empty() ? Vec3::Zero() : profile.tools[std::size_t(tool)].offset_mm;
}

double lift_of(const MachineProfile& profile, const TravelRoute& route) {
  return route.lift_mm.value_or(profile.travel.lift_mm);
}

}  // namespace

double rotary_turn_rad(const AxisConfig& a, const AxisConfig& b) {
  return std::max(std::abs(a.rotary_rad[0] - b.rotary_rad[0]), std::abs(a.rotary_rad[1] - b.rotary_rad[1]));
}

TravelPose lifted_pose(const KinematicChain& chain, const MachineProfile& profile, const AxisConfig& from, int tool,
                       const TravelRoute& route) {
  const Vec3 offset = tool_offset(profile, tool);
  const ToolPose pose = chain.forward(from, offset);
  const Vec3 lifted = pose.tip_mm + lift_of(profile, route) * pose.axis;
  AxisConfig q = from;
  q.linear_mm = chain.linear_for(lifted, q.rotary_rad, offset);
  return {q, tool, lifted};
}

std::vector<TravelPose> arrival_poses(const KinematicChain& chain, const MachineProfile& profile,
                                      const AxisConfig& lifted, int lifted_tool, const AxisConfig& to, int tool,
                                      const TravelRoute& route) {
  // Over the start along its nozzle: the lift seen from the other end.
  const TravelPose above = lifted_pose(chain, profile, to, tool, route);

  std::optional<double> height = route.height_mm;
  if (!height && profile.travel.safe_z_mm > 0.0 && rotary_turn_rad(lifted, to) > profile.travel.reorient_threshold_rad)
    height = profile.travel.safe_z_mm;

  std::vector<TravelPose> out;
  if (height) {
    AxisConfig up = lifted;
    up.linear_mm.z() = std::max(up.linear_mm.z(), *height);
    // The idle nozzle may hang beside the lifted one: tools change where the head is clear.
    out.push_back({up, lifted_tool, std::nullopt});
    if (route.turn_at_height) {
      AxisConfig turned = up;
      turned.rotary_rad = to.rotary_rad;
      out.push_back({turned, tool, std::nullopt});
    }
    AxisConfig over = above.axes;
    over.linear_mm.z() = up.linear_mm.z();
    out.push_back({over, tool, std::nullopt});
  }
  out.push_back(above);
  out.push_back({to, tool, std::nullopt});
  return out;
}

std::vector<TravelPose> travel_poses(const KinematicChain& chain, const MachineProfile& profile,
                                     const AxisConfig& from, int from_tool, const AxisConfig& to, int to_tool,
                                     const TravelRoute& route) {
  std::vector<TravelPose> out{lifted_pose(chain, profile, from, from_tool, route)};
  const std::vector<TravelPose> rest = arrival_poses(chain, profile, out.front().axes, from_tool, to, to_tool, route);
  out.insert(out.end(), rest.begin(), rest.end());
  return out;
}

std::vector<TravelRoute> travel_reroutes(const MachineProfile& profile, const AxisConfig& from, const AxisConfig& to) {
  // A lift well clear of a bead's height and the part's own unevenness.
  const double high_lift = std::max(4.0 * profile.travel.lift_mm, 8.0);
  const double z_ends = std::max(from.linear_mm.z(), to.linear_mm.z());
  const double height = profile.travel.safe_z_mm > 0.0 ? profile.travel.safe_z_mm : z_ends + 30.0;
  // The top of the Z axis, or (a profile without a real limit) well above the height.
  const double z_max = profile.linear[2].max_mm;
  const double top = z_max < 1e6 ? z_max : std::max(height, z_ends) + 100.0;

  std::vector<TravelRoute> routes;
  routes.push_back({high_lift, std::nullopt, false});
  routes.push_back({std::nullopt, height, false});
  routes.push_back({std::nullopt, height, true});
  if (top > std::max(height, z_ends) + 1.0) {
    routes.push_back({std::nullopt, top, true});
    routes.push_back({high_lift, top, true});
  }
  return routes;
}

}  // namespace maam
