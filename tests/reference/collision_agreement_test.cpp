// The fast checker against the brute-force one around real printed material: seeded random poses
// and edges at the reference models' waypoints, the material printed before each as obstacles.
// MAAM_COLLISION_CASES sets the number of poses (and as many edges) per model.
#include <gtest/gtest.h>

#include <cstdio>
#include <cstdlib>
#include <random>

#include "collision_support.hpp"
#include "e2e_support.hpp"
#include "maam/collision/collision_exact.hpp"
#include "maam/collision/collision_fast.hpp"
#include "maam/collision/collision_model.hpp"
#include "maam/machine/machine_profile.hpp"

namespace maam {
namespace {

class CollisionAgreement : public ::testing::TestWithParam<const char*> {};

TEST_P(CollisionAgreement, FastAgreesWithBruteForceAroundPrintedMaterial) {
  const std::filesystem::path dir = test::reference_model(GetParam());
  if (dir.empty()) GTEST_SKIP() << "reference data not found (../shared/datasets/maam-reference); skipping " << GetParam();
  std::size_t n = 200;
  if (const char* env = std::getenv("MAAM_COLLISION_CASES")) n = std::size_t(std::strtoull(env, nullptr, 10));
  PipelineOptions o;
  o.input = dir / "waypoint";
  const MachineProfile profile = load_machine_profile(MAAM_SOURCE_DIR "/machine_profiles/reference_platform_bc.json");
  const PrintJob job = test::read_job(o, profile);
  const CollisionModel model(profile, load_collision_meshes(profile), job);
  const ExactCollisionChecker exact(model);
  const FastCollisionChecker fast(model);
  std::vector<const Waypoint*> order;
  for (const Layer& l : job.layers)
    for (const Toolpath& p : l.toolpaths)
      for (std::size_t i = 0; i + 1 < p.waypoints.size(); ++i) order.push_back(&p.waypoints[i]);
  ASSERT_GT(order.size(), 1000u);

  // Poses in print order, as the planner asks; tilts up to 60 degrees off the waypoint's own axis
  // put the head into the material often.
  std::mt19937_64 rng(20261214);
  std::vector<std::size_t> picks(n);
  for (auto& p : picks) p = std::size_t(rng() % order.size());
  std::sort(picks.begin(), picks.end());
  std::uniform_real_distribution<double> u(0.0, 1.0);
  const KinematicChain chain = profile.chain();
  auto random_pose = [&](const Waypoint& w, int tool) {
    const Vec3 n0 = w.orientation.normalized();
    const Vec3 e1 = n0.unitOrthogonal(), e2 = n0.cross(e1);
    const double tilt = deg_to_rad(60.0) * u(rng), phi = 2.0 * kPi * u(rng);
    const Vec3 v = std::cos(tilt) * n0 + std::sin(tilt) * (std::cos(phi) * e1 + std::sin(phi) * e2);
    const OrientationSolutions sol = chain.inverse_orientation(v);
    AxisConfig q;
    q.rotary_rad = sol.rotary_rad[std::size_t(u(rng) < 0.5 ? 0 : sol.count - 1)];
    q.linear_mm = chain.linear_for(w.position_mm, q.rotary_rad, profile.tools[std::size_t(tool)].offset_mm);
    return q;
  };
  // Edges whose end poses are both free but whose sweep collides test the sweep itself.
  std::size_t colliding = 0, edge_colliding = 0, middle_only = 0, tool_1 = 0;
  for (std::size_t i = 0; i < n; ++i) {
    const Waypoint& w = *order[picks[i]];
    const Waypoint& next = *(&w + 1);  // the next waypoint of the same toolpath
    // Tool 1 (the support nozzle, offset from the model's) as well as tool 0.
    const int tool = u(rng) < 0.5 ? 0 : 1;
    tool_1 += std::size_t(tool);
    const CandidatePose pose{&w, random_pose(w, tool), tool};
    const bool e = exact.is_valid(pose);
    ASSERT_EQ(fast.is_valid(pose), e) << GetParam() << ": pose " << i << " at waypoint " << w.id;
    colliding += e ? 0 : 1;
    // Edges to the next waypoint: its own pose or a tilted one.
    CandidatePose to{&next, random_pose(next, tool), tool};
    if (u(rng) < 0.5) {
      AxisConfig q;
      q.rotary_rad = pose.axes.rotary_rad;
      q.linear_mm = chain.linear_for(next.position_mm, q.rotary_rad, profile.tools[std::size_t(tool)].offset_mm);
      to.axes = q;
    }
    const bool em = exact.check_motion(pose, to);
    ASSERT_EQ(fast.check_motion(pose, to), em) << GetParam() << ": edge " << i << " to waypoint " << next.id;
    edge_colliding += em ? 0 : 1;
    if (!em && e && exact.is_valid(to)) ++middle_only;
  }
  std::printf("%s: %zu poses (%zu colliding, %zu with tool 1), %zu edges (%zu colliding, %zu of them between free "
              "poses) agree\n",
              GetParam(), n, colliding, tool_1, n, edge_colliding, middle_only);
  // Both outcomes occur, for both tools and for sweeps between free poses, or the agreement
  // would say little.
  EXPECT_GT(colliding, n / 20);
  EXPECT_LT(colliding, n - n / 20);
  EXPECT_GT(edge_colliding, n / 20);
  EXPECT_LT(edge_colliding, n - n / 20);
  EXPECT_GT(tool_1, n / 4);
  EXPECT_LT(tool_1, n - n / 4);
  EXPECT_GE(middle_only, n / 100);
}

INSTANTIATE_TEST_SUITE_P(Shared, CollisionAgreement, ::testing::Values("simple_curve", "freeform"),
                         [](const auto& param_info) { return std::string(param_info.param); });

}  // namespace
}  // namespace maam
