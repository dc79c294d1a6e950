#include "report/collision_report.hpp"

namespace maam {
namespace {

nlohmann::ordered_json places_json(const std::vector<WaypointPlace>& places,
                                   const std::function<nlohmann::ordered_json(std::size_t layer)>& layer,
                                   const char* id_name) {
  nlohmann::ordered_json list = nlohmann::ordered_json::array();
  for (const WaypointPlace& p : places) list.push_back({{"layer", layer(p.layer)}, {id_name, p.waypoint_id}});
  return list;
}

}  // namespace

nlohmann::ordered_json collision_json(const CollisionStats& c, const CollisionSummary& cs,
                                      const CollisionModelFacts& facts, nlohmann::ordered_json unavoidable_list,
                                      const std::function<nlohmann::ordered_json(std::size_t layer)>& layer,
                                      const char* id_name, const std::string& note) {
  const std::size_t poses = c.pose_checks;
  const std::size_t early = c.decided_free_early + c.decided_colliding_early;
  return {{"enabled", true},
          {"method", "Embree distance query (freedom) and rays (collision) first, FCL exact on the local window"},
          {"head", {{"hull_vertices", facts.head_hull_vertices},
                    {"tip_clearance_mm", facts.tip_clearance_mm},
                    {"bounding_radius_mm", facts.head_bounding_radius_mm}}},
          {"beads", facts.beads},
          {"platform_triangles", facts.platform_triangles},
          {"sweep_inflation_mm", facts.sweep_inflation_mm},
          {"pose_checks", poses},
          {"edge_checks", c.edge_checks},
          {"edges_free_early", c.edges_free_early},
          {"rays_cast", c.rays_cast},
          {"point_queries", c.point_queries},
          {"beads_tested_by_point_queries", c.beads_tested},
          {"poses_free_early", c.decided_free_early},
          {"poses_colliding_early", c.decided_colliding_early},
          {"poses_decided_early_share", poses ? double(early) / double(poses) : 1.0},
          {"poses_free_by_face_planes", c.decided_free_by_planes},
          {"poses_colliding_by_platform_test", c.decided_by_platform},
          {"poses_colliding_by_face_planes", c.decided_colliding_by_planes},
          {"poses_passed_to_fcl", c.passed_to_fcl},
          {"poses_confirmed_colliding_by_fcl", c.confirmed_colliding_by_fcl},
          {"waypoints_needing_variants", cs.waypoints_colliding},
          {"needing_variants_list", places_json(cs.needing_variants, layer, id_name)},
          {"waypoints_freed_by_variants", cs.waypoints_freed},
          {"variants_drawn", cs.variants_drawn},
          {"unavoidable", cs.unavoidable.size()},
          {"unavoidable_list", std::move(unavoidable_list)},
          {"waypoints_widened_for_moves", cs.waypoints_widened_for_moves},
          {"edge_fallbacks", cs.edge_fallbacks},
          {"breaks_for_collision", cs.breaks_for_collision},
          {"resumes_moved", cs.resumes_moved},
          {"speed_resumes_moved", cs.speed_resumes_moved},
          {"colliding_edges_printed", cs.colliding_edges_printed},
          {"colliding_edges_printed_list", places_json(cs.colliding_edges, layer, id_name)},
          {"first_arrival_checked", cs.first_arrival_checked},
          {"first_arrival_colliding", cs.first_arrival_colliding},
          {"first_arrival_rerouted", cs.first_arrival_rerouted},
          {"final_lift_checked", cs.final_lift_checked},
          {"final_lift_colliding", cs.final_lift_colliding},
          {"travels_checked", cs.travels_checked},
          {"travels_colliding", cs.travels_colliding},
          {"travels_rerouted", cs.travels_rerouted},
          {"travels_at_colliding_poses", cs.travels_at_colliding_poses},
          {"travels_unavoidable", cs.travels_unavoidable.size()},
          {"travels_unavoidable_list", places_json(cs.travels_unavoidable, layer, id_name)},
          {"note", note}};
}

}  // namespace maam
