// The report's "pose_check" section: kept apart from pipeline.cpp so the pipeline gains one call.
#pragma once

#include <nlohmann/json.hpp>
#include <string_view>

#include "maam/machine/machine_profile.hpp"
#include "maam/report/pose_check.hpp"
#include "maam/trajectory.hpp"

namespace maam {

//! The section for a check already made (as the plan was written).
nlohmann::ordered_json pose_check_json(const PoseCheck& check);

//! Re-reads `gcode` with the profile's FK and adds report["pose_check"]: the largest distance of
//! a waypoint from the written tip [um] and of the planned orientation from the written nozzle
//! axis [deg], with the limits they are held to.
void add_pose_check(nlohmann::ordered_json& report, std::string_view gcode, const MachineTrajectory& trajectory,
                    const MachineProfile& profile);

}  // namespace maam
