// The whole carriage: the head mesh's shells as convex parts per printing tool, the idle nozzle
// raised, refusals of meshes that do not hold every nozzle, and a print where only the idle
// nozzle collides.
#include <gtest/gtest.h>

#include "maam/collision/carriage.hpp"
#include "maam/collision/collision_exact.hpp"
#include "maam/collision/collision_fast.hpp"
#include "maam/collision/collision_model.hpp"
#include "maam/error.hpp"
#include "maam/fixtures/collision_fixtures.hpp"
#include "maam/machine/machine_meshes.hpp"
#include "maam/plan/planner.hpp"
#include "test_machines.hpp"

namespace maam {
namespace {

double lowest_z(const HeadShape& s) {
  double z = 1e300;
  for (const Vec3& v : s.hull.vertices) z = std::min(z, v.z());
  return z;
}

TEST(Carriage, TheReferenceCarriageIsTwoNozzleShells) {
  const auto shells = mesh_shells(make_reference_carriage_mesh());
  ASSERT_EQ(shells.size(), 2u);
  // The same mesh with every triangle's corners written apart still falls into its two solids.
  const TriangleMesh joined = make_reference_carriage_mesh();
  TriangleMesh apart;
  for (const auto& t : joined.triangles) {
    const auto first = std::uint32_t(apart.vertices.size());
    for (const std::uint32_t v : t) apart.vertices.push_back(joined.vertices[v]);
    apart.triangles.push_back({first, first + 1, first + 2});
  }
  EXPECT_EQ(mesh_shells(apart).size(), 2u);
}

TEST(Carriage, EachToolSeesItsNozzleCutAndTheOtherRaisedBesideIt) {
  const MachineProfile profile = test::reference_machine();
  const auto parts = carriage_parts(profile, make_reference_carriage_mesh());
  ASSERT_EQ(parts.size(), 2u);
  for (std::size_t t = 0; t < 2; ++t) {
    ASSERT_EQ(parts[t].parts.size(), 2u);
    const HeadShape& own = parts[t].parts[0];
    const HeadShape& idle = parts[t].parts[1];
    EXPECT_NEAR(lowest_z(own), profile.tip_clearance_mm, 1e-9);  // cut at the clearance
    EXPECT_NEAR(lowest_z(idle), profile.tools[1 - t].idle_lift_mm, 1e-5);
    // The idle nozzle stands 40 mm beside the printing tip, on the side the offsets say.
    const double side = t == 0 ? 40.0 : -40.0;
    EXPECT_NEAR(idle.centre_mm.x(), side, 1e-3);
    EXPECT_NEAR(idle.centre_mm.y(), 0.0, 1e-3);
    EXPECT_LT(idle.bounding_radius_mm, own.bounding_radius_mm + 1.0);  // its own sphere, not one about the tip
  }
}

TEST(Carriage, AMeshWithoutEveryNozzleIsRefusedNamingTheTool) {
  MachineProfile profile = test::reference_machine();
  profile.source = "machine.json";
  profile.head_mesh = "carriage.obj";
  try {
    carriage_parts(profile, make_head_mesh({}));  // one nozzle for two tools
    FAIL() << "a carriage without the support nozzle was accepted";
  } catch (const InputError& e) {
    EXPECT_EQ(e.where(), "carriage.obj");
    EXPECT_NE(std::string(e.what()).find("tools/1 (\"support\")"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("offset_mm [40, 0, 0]"), std::string::npos) << e.what();
  }
  // One solid under both tips (a block from x = 0 to 40, its bottom at the tips' height).
  TriangleMesh block;
  for (int i = 0; i < 8; ++i) block.vertices.emplace_back(i & 1 ? 40.0f : 0.0f, i & 2 ? 10.0f : 0.0f, i & 4 ? 30.0f : 0.0f);
  block.triangles = {{0, 2, 1}, {1, 2, 3}, {4, 5, 6}, {5, 7, 6}, {0, 1, 4}, {1, 5, 4},
                     {2, 6, 3}, {3, 6, 7}, {0, 4, 2}, {2, 4, 6}, {1, 3, 5}, {3, 7, 5}};
  try {
    carriage_parts(profile, block);
    FAIL() << "two nozzles sharing a shell were accepted";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("one shell"), std::string::npos) << e.what();
  }
  // A flat shell beside the nozzles.
  TriangleMesh flat = make_reference_carriage_mesh();
  const auto first = std::uint32_t(flat.vertices.size());
  flat.vertices.emplace_back(0.0f, 60.0f, 10.0f);
  flat.vertices.emplace_back(5.0f, 60.0f, 10.0f);
  flat.vertices.emplace_back(0.0f, 65.0f, 10.0f);
  flat.triangles.push_back({first, first + 1, first + 2});
  try {
    carriage_parts(profile, flat);
    FAIL() << "a flat shell was accepted";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("shell 3"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("closed solid"), std::string::npos) << e.what();
  }
}

//! Plans the support in a tube with `checker` and counts the planned points where the whole
//! carriage collides, judged exactly.
struct TubePlan {
  std::size_t points = 0, colliding = 0, reported_unavoidable = 0;
};
TubePlan plan_tube(const SampleModel& tube, const MachineProfile& profile, const ValidityChecker& validity,
                   const MotionValidator& motion, const ExactCollisionChecker& judge) {
  PlannerSettings settings = PlannerSettings::from_profile(profile);
  settings.validity = &validity;
  settings.motion = &motion;
  TubePlan out;
  settings.paths_planned = [&](std::vector<TrajectoryPath>& paths) {
    for (const TrajectoryPath& path : paths) {
      if (path.tool != 1) continue;
      for (const TrajectoryPoint& p : path.points) {
        ++out.points;
        out.colliding += judge.is_valid({&p.waypoint, p.axes, path.tool}) ? 0 : 1;
      }
    }
  };
  const PlanResult r = plan(tube.job, profile, settings);
  out.reported_unavoidable = r.summary.collision.unavoidable.size();
  return out;
}

TEST(Carriage, SupportInATubeFindsTheIdleNozzlesCollisionThatTheNozzleAloneMisses) {
  MachineProfile profile = test::reference_machine();
  SampleModel tube = make_support_in_a_tube();
  for (Layer& l : tube.job.layers)
    for (Toolpath& p : l.toolpaths)
      for (Waypoint& w : p.waypoints) w.thickness_mm = 0.4;
  const TriangleMesh carriage = make_reference_carriage_mesh(), platform = make_platform_mesh({});
  CollisionSettings nozzle_only;
  nozzle_only.whole_carriage = false;
  const CollisionModel whole(profile, carriage, platform, tube.job);
  const CollisionModel alone(profile, carriage, platform, tube.job, nozzle_only);
  const ExactCollisionChecker judge(whole);

  // Checking the printing nozzle alone, the support is planned as if free; the whole carriage
  // collides at its points: the model nozzle, raised 30 mm and 40 mm aside, is in the tube's wall.
  const FastCollisionChecker blind(alone);
  const TubePlan before = plan_tube(tube, profile, blind, blind, judge);
  ASSERT_GT(before.points, 0u);
  EXPECT_EQ(before.reported_unavoidable, 0u);
  EXPECT_GT(before.colliding, before.points / 2);

  // Checking the whole carriage, each point that still collides is reported as unavoidable.
  const FastCollisionChecker seeing(whole);
  const TubePlan after = plan_tube(tube, profile, seeing, seeing, judge);
  ASSERT_GT(after.points, 0u);
  EXPECT_EQ(after.colliding, after.reported_unavoidable) << after.points << " points";
}

}  // namespace
}  // namespace maam
