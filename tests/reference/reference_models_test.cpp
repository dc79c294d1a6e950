// The five reference models from ../shared (skipped when absent): the planner-core acceptance
// numbers, measured from the written G-code.
#include <gtest/gtest.h>

#include <cstdio>
#include <cstdlib>
#include <nlohmann/json.hpp>

#include "collision_support.hpp"
#include "e2e_support.hpp"
#include "maam/pipeline.hpp"

namespace maam {
namespace {

struct ModelCase {
  const char* name;
  UpAxis up;
};

void PrintTo(const ModelCase& m, std::ostream* os) { *os << m.name; }

class ReferenceModel : public ::testing::TestWithParam<ModelCase> {};

TEST_P(ReferenceModel, PlansInsideTheBandWithoutLosingWaypoints) {
  const ModelCase& m = GetParam();
  const std::filesystem::path dir = test::reference_model(m.name);
  if (dir.empty()) GTEST_SKIP() << "reference data not found (../shared/datasets/maam-reference); skipping " << m.name;
  PipelineOptions o;
  o.input = dir / "waypoint";
  o.machine = MAAM_SOURCE_DIR "/machine_profiles/reference_platform_bc.json";
  o.collision = false;
  o.up_axis = m.up;
  const PipelineResult r = run_pipeline(o);
  const auto report = nlohmann::json::parse(r.report_json);
  std::printf("%s: %zu waypoints, %zu extruding segments, out of band %.3f%% (baseline %.3f%%), %zu breaks\n",
              m.name, r.waypoints_read, r.executed.extruding_segments, 100.0 * r.executed.out_of_band_share(),
              r.baseline ? 100.0 * r.baseline->out_of_band_share() : -1.0, r.summary.breaks.size());
  EXPECT_EQ(report["waypoints"]["not_printed"], 0) << report["waypoints"]["not_printed_list"].dump();
  EXPECT_EQ(report["waypoints"]["printed"], report["waypoints"]["read"]);
  EXPECT_LE(r.executed.out_of_band_share(), 0.005);
  EXPECT_LE(double(r.summary.breaks.size()), 1e-3 * double(r.waypoints_read));
  const test::SegmentCheck check = test::check_segments(o, r.gcode);
  EXPECT_EQ(check.missing, 0u) << "first missing segment ends at waypoint id " << check.first_missing_id;
}

// With collision checking on, a run takes tens of seconds to minutes per model on two cores, so
// these run on request: MAAM_REFERENCE_COLLISION=1 (the re-check takes every
// MAAM_RECHECK_STRIDE-th move, default 50).
TEST_P(ReferenceModel, WithCollisionOnStaysInTheBandAndCollisionFree) {
  const ModelCase& m = GetParam();
  const std::filesystem::path dir = test::reference_model(m.name);
  if (dir.empty()) GTEST_SKIP() << "reference data not found (../shared/datasets/maam-reference); skipping " << m.name;
  if (!std::getenv("MAAM_REFERENCE_COLLISION"))
    GTEST_SKIP() << "collision-on reference runs are long; set MAAM_REFERENCE_COLLISION=1 to run " << m.name;
  std::size_t stride = 50;
  if (const char* env = std::getenv("MAAM_RECHECK_STRIDE")) stride = std::max<std::size_t>(1, std::strtoull(env, nullptr, 10));
  PipelineOptions o;
  o.input = dir / "waypoint";
  o.machine = MAAM_SOURCE_DIR "/machine_profiles/reference_platform_bc.json";
  o.collision = true;
  o.compare_baseline = false;
  o.up_axis = m.up;
  const PipelineResult r = run_pipeline(o);
  const auto report = nlohmann::json::parse(r.report_json);
  const auto& c = report["collision"];
  std::printf("%s: out of band %.3f%%, %zu needed variants, %zu unavoidable, early share %.4f\n", m.name,
              100.0 * r.executed.out_of_band_share(), c["waypoints_needing_variants"].get<std::size_t>(),
              c["unavoidable"].get<std::size_t>(), c["poses_decided_early_share"].get<double>());
  EXPECT_EQ(report["waypoints"]["not_printed"], 0) << report["waypoints"]["not_printed_list"].dump();
  EXPECT_LE(r.executed.out_of_band_share(), 0.005);
  const test::CollisionRecheck check = test::recheck_collisions(o, r.gcode, stride);
  EXPECT_EQ(check.unmatched, 0u);
  EXPECT_EQ(check.colliding_poses, 0u) << "first at G-code line " << check.first_colliding_line;
  EXPECT_EQ(check.colliding_edges, 0u) << "first at G-code line " << check.first_colliding_line;
  std::printf("%s: %zu of %zu travels checked by the planner re-routed, %zu unavoidable; the recheck found %zu of "
              "%zu travel moves colliding\n",
              m.name, c["travels_rerouted"].get<std::size_t>(), c["travels_checked"].get<std::size_t>(),
              c["travels_unavoidable"].get<std::size_t>(), check.colliding_travel_moves, check.travel_moves);
  EXPECT_GT(check.travel_moves, 0u);
  EXPECT_EQ(check.colliding_travel_moves, 0u) << "first at G-code line " << check.first_colliding_travel_line;
}

INSTANTIATE_TEST_SUITE_P(Shared, ReferenceModel,
                         ::testing::Values(ModelCase{"simple_curve", UpAxis::z}, ModelCase{"model_1", UpAxis::z},
                                           ModelCase{"model_2", UpAxis::z}, ModelCase{"freeform", UpAxis::z},
                                           ModelCase{"bunnyHead", UpAxis::y}),
                         [](const auto& param_info) { return std::string(param_info.param.name); });

}  // namespace
}  // namespace maam
