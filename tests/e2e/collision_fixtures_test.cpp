// The collision fixtures end to end with collision checking on: every waypoint printed, and the
// written G-code free of collisions by the brute-force checker.
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>
#include <set>

#include "collision_support.hpp"
#include "e2e_support.hpp"
#include "maam/collision/collision_fast.hpp"
#include "maam/collision/collision_model.hpp"
#include "maam/fixtures/collision_fixtures.hpp"
#include "maam/fixtures/large_print.hpp"
#include "maam/plan/planner.hpp"
#include "maam/pipeline.hpp"

namespace maam {
namespace {

class CollisionFixture : public ::testing::TestWithParam<test::CollisionFixtureCase> {};

TEST_P(CollisionFixture, PlansWithoutCollisionsAndWithoutLosingWaypoints) {
  const std::filesystem::path dir = test::scratch_dir(GetParam().name);
  write_reference_model(GetParam().make(), dir);
  PipelineOptions o;
  o.input = dir / "waypoint";
  o.machine = MAAM_SOURCE_DIR "/machine_profiles/reference_platform_bc.json";
  const PipelineResult r = run_pipeline(o);
  const auto report = nlohmann::json::parse(r.report_json);
  const auto& c = report["collision"];
  std::printf("%s: %zu waypoints, %zu needed variants, %zu unavoidable, %zu poses (%zu to FCL), %zu edge fallbacks, %zu breaks\n",
              GetParam().name, r.waypoints_read, c["waypoints_needing_variants"].get<std::size_t>(),
              c["unavoidable"].get<std::size_t>(), c["pose_checks"].get<std::size_t>(),
              c["poses_passed_to_fcl"].get<std::size_t>(), c["edge_fallbacks"].get<std::size_t>(), r.summary.breaks.size());
  EXPECT_EQ(report["waypoints"]["not_printed"], 0) << report["waypoints"]["not_printed_list"].dump();
  EXPECT_EQ(report["waypoints"]["printed"], report["waypoints"]["read"]);
  // The fixture provokes collisions: without variants it would collide.
  EXPECT_GT(c["waypoints_needing_variants"].get<std::size_t>(), 0u);
  EXPECT_EQ(c["unavoidable"], 0) << c["unavoidable_list"].dump();
  // Breaks for a collision are counted and reported; their resume poses are not yet re-planned.
  EXPECT_LE(c["colliding_edges_printed"].get<std::size_t>(), c["breaks_for_collision"].get<std::size_t>());
  EXPECT_EQ(c["colliding_edges_printed_list"].size(), c["colliding_edges_printed"].get<std::size_t>());
  const test::CollisionRecheck check = test::recheck_collisions(o, r.gcode);
  EXPECT_GT(check.poses, 0u);
  EXPECT_EQ(check.unmatched, 0u);
  EXPECT_EQ(check.colliding_poses, 0u) << "first at G-code line " << check.first_colliding_line;
  EXPECT_EQ(check.colliding_edges, 0u) << "first at G-code line " << check.first_colliding_line;
  const test::SegmentCheck segments = test::check_segments(o, r.gcode);
  EXPECT_EQ(segments.missing, 0u);

  // The plan, and which checks found it, do not depend on how many threads check.
  for (const unsigned threads : {1u, 3u}) {
    PipelineOptions t = o;
    t.threads = threads;
    const PipelineResult other = run_pipeline(t);
    EXPECT_EQ(other.gcode, r.gcode) << threads << " threads";
    const auto oc = nlohmann::json::parse(other.report_json)["collision"];
    for (const char* key : {"pose_checks", "edge_checks", "rays_cast", "poses_free_by_face_planes",
                            "poses_colliding_by_platform_test", "poses_passed_to_fcl"})
      EXPECT_EQ(oc[key], c[key]) << key << ", " << threads << " threads";
  }

  // The same plan without collision checking collides: the re-check can tell.
  o.collision = false;
  const PipelineResult off = run_pipeline(o);
  const test::CollisionRecheck bad = test::recheck_collisions(o, off.gcode);
  EXPECT_GT(bad.colliding_poses, 0u);
  std::filesystem::remove_all(dir);
}

INSTANTIATE_TEST_SUITE_P(Analytic, CollisionFixture, ::testing::ValuesIn(test::collision_fixture_cases()),
                         [](const auto& param_info) { return std::string(param_info.param.name); });


// A collision-prone generated print: segments no pose of either end prints free are printed,
// counted and listed, each right after the collision break that leads into it.
// The most collision-prone large print: moves no pose pairing prints free are common there.
LargePrintOptions most_prone() {
  LargePrintOptions lo;
  lo.waypoints = 20000;
  lo.prone = 1.0;
  return lo;
}

TEST(CollisionProneLargePrint, BlockedMovesGetVariantsBeforeTheyBreakTheToolpath) {
  const std::filesystem::path dir = test::scratch_dir("large_prone_widen");
  write_large_print(layout_large_print(most_prone()), dir);
  PipelineOptions o;
  o.input = dir / "waypoint";
  o.machine = MAAM_SOURCE_DIR "/machine_profiles/reference_platform_bc.json";
  const MachineProfile profile = load_machine_profile(o.machine);
  const PrintJob job = test::read_job(o, profile);
  const CollisionModel model(profile, load_collision_meshes(profile), job);
  const FastCollisionChecker checker(model);
  PlannerSettings settings = PlannerSettings::from_profile(profile);
  settings.validity = &checker;
  settings.motion = &checker;
  const PlanResult widened = plan(job, profile, settings);
  settings.variants.widen_blocked_moves = false;
  const PlanResult broken = plan(job, profile, settings);
  const CollisionSummary& w = widened.summary.collision;
  const CollisionSummary& b = broken.summary.collision;
  std::printf("breaks for collision %zu with %zu waypoints widened, %zu without; colliding edges printed %zu, %zu\n",
              w.breaks_for_collision, w.waypoints_widened_for_moves, b.breaks_for_collision,
              w.colliding_edges_printed, b.colliding_edges_printed);
  EXPECT_EQ(b.waypoints_widened_for_moves, 0u);
  EXPECT_GT(w.waypoints_widened_for_moves, 20u);
  EXPECT_GT(b.breaks_for_collision, 40u);
  EXPECT_LT(2 * w.breaks_for_collision, b.breaks_for_collision);
  EXPECT_LE(w.colliding_edges_printed, b.colliding_edges_printed);
  EXPECT_EQ(widened.summary.waypoints_planned, broken.summary.waypoints_planned);
  std::filesystem::remove_all(dir);
}

TEST(CollisionProneLargePrint, CollidingEdgesPrintedAreListedAfterTheirBreaks) {
  const LargePrintOptions lo = most_prone();
  const std::filesystem::path dir = test::scratch_dir("large_prone");
  write_large_print(layout_large_print(lo), dir);
  PipelineOptions o;
  o.input = dir / "waypoint";
  o.machine = MAAM_SOURCE_DIR "/machine_profiles/reference_platform_bc.json";
  o.compare_baseline = false;
  const PipelineResult r = run_pipeline(o);
  const auto report = nlohmann::json::parse(r.report_json);
  const auto& c = report["collision"];
  EXPECT_EQ(report["waypoints"]["printed"], report["waypoints"]["read"]);
  EXPECT_GT(c["waypoints_needing_variants"].get<std::size_t>(), 100u);
  const std::size_t printed = c["colliding_edges_printed"];
  ASSERT_GT(printed, 0u) << "the fixture no longer provokes segments that cannot be printed free";
  ASSERT_EQ(c["colliding_edges_printed_list"].size(), printed);
  std::set<std::pair<std::string, std::size_t>> breaks;
  for (const auto& b : report["breaks"]["list"])
    breaks.insert({b["layer"].get<std::string>(), b["waypoint_id"].get<std::size_t>()});
  for (const auto& e : c["colliding_edges_printed_list"]) {
    const std::string layer = e["layer"].get<std::string>();
    const std::size_t end = e["waypoint_id"].get<std::size_t>();
    EXPECT_TRUE(breaks.count({layer, end - 1})) << "layer " << layer << ", edge into waypoint " << end;
  }
  std::filesystem::remove_all(dir);
}
TEST(ComparisonCollisions, TheComparisonStrategysCollisionsAreCountedOnTheSameCheckers) {
  const std::filesystem::path dir = test::scratch_dir("comparison_collisions");
  write_reference_model(make_wall_and_leaning_path(), dir);
  PipelineOptions o;
  o.input = dir / "waypoint";
  o.machine = MAAM_SOURCE_DIR "/machine_profiles/reference_platform_bc.json";
  const PipelineResult plain = run_pipeline(o);
  EXPECT_FALSE(nlohmann::json::parse(plain.report_json)["before_after"]["collisions"]["counted"].get<bool>());
  o.compare_collisions = true;
  const PipelineResult counted = run_pipeline(o);
  EXPECT_EQ(counted.gcode, plain.gcode) << "counting changes nothing of the plan";
  const auto c = nlohmann::json::parse(counted.report_json)["before_after"]["collisions"];
  ASSERT_TRUE(c["counted"].get<bool>());
  // The comparison keeps the waypoints' own orientations, which lean into the wall.
  EXPECT_EQ(c["baseline"]["poses"], counted.waypoints_read);
  EXPECT_GT(c["baseline"]["colliding_poses"].get<std::size_t>(), 0u);
  EXPECT_GT(c["baseline"]["colliding_edges"].get<std::size_t>(), 0u);
  EXPECT_EQ(c["planned"]["colliding_poses"], 0);
  EXPECT_EQ(c["planned"]["colliding_edges"], 0);
  o.threads = 1;
  EXPECT_EQ(nlohmann::json::parse(run_pipeline(o).report_json)["before_after"]["collisions"], c);
}

//! The highest machine Z the G-code's moves reach.
double highest_z(const std::string& gcode) {
  double top = -1e9;
  for (std::size_t at = gcode.find(" Z"); at != std::string::npos; at = gcode.find(" Z", at + 2))
    top = std::max(top, std::strtod(gcode.c_str() + at + 2, nullptr));
  return top;
}

struct WallCase {
  int wall_layers;
  double gap_mm;
  bool over_the_top;  //!< the higher lift is not enough: the travel must rise to the safe height
};

class TravelOverAWall : public ::testing::TestWithParam<WallCase> {};

TEST_P(TravelOverAWall, IsReRoutedAndTheWrittenTravelIsFree) {
  const WallCase& w = GetParam();
  const std::filesystem::path dir = test::scratch_dir("wall_between_paths_" + std::to_string(w.wall_layers));
  write_reference_model(make_wall_between_paths(w.wall_layers, w.gap_mm), dir);
  PipelineOptions o;
  o.input = dir / "waypoint";
  o.machine = MAAM_SOURCE_DIR "/machine_profiles/reference_platform_bc.json";
  o.compare_baseline = false;
  const PipelineResult on = run_pipeline(o);
  const auto c = nlohmann::json::parse(on.report_json)["collision"];
  EXPECT_EQ(c["travels_checked"], w.wall_layers + 1) << "one travel per path after the first";
  EXPECT_EQ(c["travels_colliding"], 1);
  EXPECT_EQ(c["travels_rerouted"], 1);
  EXPECT_EQ(c["travels_unavoidable"], 0) << c["travels_unavoidable_list"].dump();
  const test::CollisionRecheck check = test::recheck_collisions(o, on.gcode);
  EXPECT_EQ(check.unmatched, 0u);
  EXPECT_EQ(check.colliding_poses + check.colliding_edges, 0u) << "first at G-code line " << check.first_colliding_line;
  EXPECT_GT(check.travel_moves, 2u * std::size_t(w.wall_layers));
  EXPECT_EQ(check.colliding_travel_moves, 0u) << "first at G-code line " << check.first_colliding_travel_line;
  // The first route that is free: the higher lift, or over the top at the safe height.
  const MachineProfile profile = load_machine_profile(o.machine);
  if (w.over_the_top) EXPECT_GE(highest_z(on.gcode), profile.travel.safe_z_mm - 1e-9);
  else EXPECT_LT(highest_z(on.gcode), profile.travel.safe_z_mm);

  // Unchecked, the profile's travel goes through the wall: the recheck sees it, the report does not.
  o.check_travels = false;
  const PipelineResult off = run_pipeline(o);
  EXPECT_EQ(nlohmann::json::parse(off.report_json)["collision"]["travels_checked"], 0);
  const test::CollisionRecheck bad = test::recheck_collisions(o, off.gcode);
  EXPECT_GT(bad.colliding_travel_moves, 0u);
  EXPECT_LT(highest_z(off.gcode), profile.travel.safe_z_mm);
}

INSTANTIATE_TEST_SUITE_P(Fixture, TravelOverAWall,
                         ::testing::Values(WallCase{10, 6.0, false}, WallCase{25, 12.0, true}),
                         [](const auto& param_info) { return param_info.param.over_the_top ? "TallWall" : "LowWall"; });

}  // namespace
}  // namespace maam
