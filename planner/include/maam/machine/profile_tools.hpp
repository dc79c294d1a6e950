// What `maam-profile` shows a vendor: a profile's resolved values with the quantities derived from
// them, and a picture of the machine in a pose, so wrong offsets are seen before a print.
#pragma once

#include <string>
#include <vector>

#include "maam/machine/machine_profile.hpp"

namespace maam {

//! Every resolved value with its unit, then derived quantities: tip-speed range, the workspace of
//! the part frame with the nozzle along the singular direction, the singular cone.
std::string describe_profile(const MachineProfile& profile);

//! Axis values from "X=10,Z=40,B=30,C=-90" (mm and deg, the profile's letters; absent axes 0).
//! InputError names the word and the letters the machine has.
AxisConfig parse_pose(const MachineProfile& profile, const std::string& text);

//! What a picture of the machine shows besides the machine.
struct MachinePictureOptions {
  std::string id;                         //!< the svg element's id; empty: none
  std::string caption;                    //!< under the views; empty: profile, configuration and pose
  //! Drawn riding with the part (part frame, mm): the print on the table, say.
  std::vector<std::vector<Vec3>> part_polylines_mm;
};

//! An SVG picture of the head, the platform and the rotary axes in pose `q`: a front view
//! (looking along +Y) and a side view (looking along -X), machine frame, millimetres. The one
//! picture `maam-profile render` writes and the HTML plan report shows.
std::string render_profile_svg(const MachineProfile& profile, const AxisConfig& q,
                               const MachinePictureOptions& options = {});

}  // namespace maam
