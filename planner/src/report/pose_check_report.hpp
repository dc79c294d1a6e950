// The report's "pose_check" section: kept apart from pipeline.cpp so the pipeline gains one call.
#pragma once

#include <nlohmann/json.hpp>
#include "maam/report/pose_check.hpp"

namespace maam {

//! The section from the check made as the plan was written: the largest distance of a waypoint
//! from the written tip [um] and of the planned orientation from the written nozzle axis [deg],
//! with the limits they are held to.
nlohmann::ordered_json pose_check_json(const PoseCheck& check);

}  // namespace maam
