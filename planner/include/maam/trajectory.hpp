// The planned motion: machine axis values for every printed waypoint, grouped in paths.
#pragma once

#include <cstddef>
#include <string>
#include <vector>

#include "maam/machine/kinematics.hpp"
#include "maam/machine/travel_route.hpp"
#include "maam/waypoint.hpp"

namespace maam {

struct TrajectoryPoint {
  Waypoint waypoint;                      //!< with the orientation the plan chose
  AxisConfig axes;                        //!< machine axes, rotary values unwrapped continuously
};

//! Points printed one after the other. Consecutive paths are joined by a travel (retract, lift,
//! move, return); a path that starts with `after_break` resumes at the same waypoint where the
//! previous one stopped, so no segment of the toolpath is left out.
struct TrajectoryPath {
  std::size_t layer = 0;                  //!< index into PrintJob::layers
  std::size_t toolpath = 0;               //!< index into Layer::toolpaths
  int tool = 0;                           //!< index into MachineProfile::tools
  bool after_break = false;
  //! How the travel into this path goes (the one from the previous path's end); the profile's
  //! unless the planner found that one colliding.
  TravelRoute arrival;
  std::vector<TrajectoryPoint> points;
};

struct MachineTrajectory {
  std::vector<TrajectoryPath> paths;
  std::vector<std::string> layer_names;   //!< per layer of the job, for ;LAYER comments
};

}  // namespace maam
