// The dome sample planned and written for a shipped machine: the common print of the tests that
// look at written G-code.
#pragma once

#include <string>
#include <vector>

#include "maam/machine/machine_profile.hpp"
#include "maam/trajectory.hpp"

namespace maam::test {

//! A profile of machine_profiles/ by name.
MachineProfile shipped_profile(const std::string& name);

struct WrittenPlan {
  MachineProfile profile;
  MachineTrajectory trajectory;
  std::string gcode;
};

//! `layers` layers of the dome, every waypoint 0.4 mm thick, planned with the profile's own
//! settings and written with `header`.
WrittenPlan plan_and_write_dome(const std::string& machine, int layers, const std::vector<std::string>& header = {});
//! The same for a profile given whole (a shipped one with a field changed).
WrittenPlan plan_and_write_dome(const MachineProfile& profile, int layers, const std::vector<std::string>& header = {});

}  // namespace maam::test
