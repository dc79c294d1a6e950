// The report's "collision" section, one form for the waypoint-folder and the G-code input.
#pragma once

#include <cstddef>
#include <functional>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "maam/collision/collision_model.hpp"
#include "maam/plan/planner.hpp"

namespace maam {

//! What the report says about the obstacles the plan was checked against.
struct CollisionModelFacts {
  std::size_t head_hull_vertices = 0;
  double tip_clearance_mm = 0.0;
  double head_bounding_radius_mm = 0.0;
  std::size_t beads = 0;
  std::size_t platform_triangles = 0;
  double sweep_inflation_mm = 0.0;
};

//! report["collision"] with collision checking on: the checkers' counters, what the planner did
//! about collisions, `unavoidable_list` as the caller gives it, the summary's place lists named by
//! `layer` and `id_name` (each place as {"layer": layer(place.layer), id_name: its id}: a
//! waypoint id for a folder, an input line for G-code), and `note`.
nlohmann::ordered_json collision_json(const CollisionStats& stats, const CollisionSummary& summary,
                                      const CollisionModelFacts& facts, nlohmann::ordered_json unavoidable_list,
                                      const std::function<nlohmann::ordered_json(std::size_t layer)>& layer,
                                      const char* id_name, const std::string& note);

}  // namespace maam
