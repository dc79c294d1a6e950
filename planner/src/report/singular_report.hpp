// The report's "singular" section, one form for the waypoint-folder and the G-code input.
#pragma once

#include <cstddef>
#include <functional>
#include <nlohmann/json.hpp>
#include <vector>

#include "maam/plan/planner.hpp"

namespace maam {

//! Singular waypoints, those whose nozzle was turned to keep the singular axis's rate, runs by
//! kind, and every run as [layer, first, last, kind]: `layer` names a run's layer, `place_names`
//! the columns of its ends (waypoint ids, or input lines).
nlohmann::ordered_json singular_json(std::size_t singular_waypoints, std::size_t rate_shaped_waypoints,
                                     const std::vector<SingularRunRecord>& runs,
                                     const std::function<nlohmann::ordered_json(std::size_t layer)>& layer,
                                     const char* first_name, const char* last_name);

}  // namespace maam
