// What `maam-profile` shows a vendor: a profile's resolved values with the quantities derived from
// them, and a picture of the machine in a pose, so wrong offsets are seen before a print.
#pragma once

#include <string>

#include "maam/machine/machine_profile.hpp"

namespace maam {

//! Every resolved value with its unit, then derived quantities: tip-speed range, the workspace of
//! the part frame with the nozzle along the singular direction, the singular cone.
std::string describe_profile(const MachineProfile& profile);

//! Axis values from "X=10,Z=40,B=30,C=-90" (mm and deg, the profile's letters; absent axes 0).
//! InputError names the word and the letters the machine has.
AxisConfig parse_pose(const MachineProfile& profile, const std::string& text);

//! An SVG picture of the head, the platform and the rotary axes in pose `q`: a front view
//! (looking along +Y) and a side view (looking along -X), machine frame, millimetres.
std::string render_profile_svg(const MachineProfile& profile, const AxisConfig& q);

}  // namespace maam
