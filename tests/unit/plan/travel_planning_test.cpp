// The planner's travel checks against checkers that put a wall between two paths, or make a
// path's start collide: which route is chosen, and what is counted.
#include <gtest/gtest.h>

#include <algorithm>

#include "maam/collision/collision.hpp"
#include "maam/plan/planner.hpp"
#include "test_machines.hpp"

namespace maam {
namespace {

constexpr double kWallX_mm = 10.0;

//! Material only as a wall at machine x = 10 up to `wall_top_z_mm`: a move whose machine x crosses
//! it below that height collides. Poses at waypoint `blocked_id` collide whatever their axes.
class WallChecker : public ValidityChecker, public MotionValidator {
 public:
  WallChecker(double wall_top_z_mm, std::size_t blocked_id) : top_(wall_top_z_mm), blocked_(blocked_id) {}
  bool is_valid(const CandidatePose& pose) const override { return pose.waypoint->id != blocked_; }
  double penetration_mm(const CandidatePose& pose, double) const override { return is_valid(pose) ? 0.0 : 1.0; }
  bool check_motion(const CandidatePose& from, const CandidatePose& to) const override {
    const double x0 = from.axes.linear_mm.x(), x1 = to.axes.linear_mm.x();
    const bool crosses = std::min(x0, x1) < kWallX_mm && std::max(x0, x1) > kWallX_mm;
    return !crosses || std::min(from.axes.linear_mm.z(), to.axes.linear_mm.z()) > top_;
  }

 private:
  double top_;
  std::size_t blocked_;
};

//! Two straight paths printed with a vertical nozzle, at x = 0 and x = 20 of the part frame.
PrintJob two_paths() {
  PrintJob job;
  Layer layer;
  layer.name = std::to_string(0);
  std::size_t id = 0;
  for (const double x : {0.0, 20.0}) {
    Toolpath path;
    for (int k = 0; k < 5; ++k) {
      Waypoint w;
      w.position_mm = Vec3(x, 0.5 * k, 0.2);
      w.orientation = Vec3::UnitZ();
      w.thickness_mm = 0.2;
      w.id = id++;
      path.waypoints.push_back(w);
    }
    layer.toolpaths.push_back(path);
  }
  job.layers.push_back(layer);
  job.waypoints_read = id;
  return job;
}

struct Planned {
  PlanResult result;
  double start_z_mm = 0.0;  //!< machine z of the second path's start
};

Planned plan_with(const WallChecker& checker, bool check_travels = true) {
  MachineProfile profile = test::reference_machine();
  profile.travel.safe_z_mm = 250.0;
  PlannerSettings settings = PlannerSettings::from_profile(profile);
  settings.validity = &checker;
  settings.motion = &checker;
  settings.check_travels = check_travels;
  Planned p{plan(two_paths(), profile, settings), 0.0};
  p.start_z_mm = p.result.trajectory.paths.back().points.front().axes.linear_mm.z();
  return p;
}

TEST(TravelPlanning, AFreeTravelKeepsTheProfilesRoute) {
  const Planned p = plan_with(WallChecker(-1e9, std::size_t(-1)));
  ASSERT_EQ(p.result.trajectory.paths.size(), 2u);
  const CollisionSummary& c = p.result.summary.collision;
  EXPECT_EQ(c.travels_checked, 1u);
  EXPECT_EQ(c.travels_colliding, 0u);
  EXPECT_TRUE(p.result.trajectory.paths[1].arrival.is_default());
}

TEST(TravelPlanning, ALowWallTakesTheHigherLiftAndATallOneTheSafeHeight) {
  // The profile's 2 mm lift crosses below a wall 5 mm above the start; the 8 mm lift clears it.
  const double start_z = plan_with(WallChecker(-1e9, std::size_t(-1))).start_z_mm;
  const Planned low = plan_with(WallChecker(start_z + 5.0, std::size_t(-1)));
  EXPECT_EQ(low.result.summary.collision.travels_colliding, 1u);
  EXPECT_EQ(low.result.summary.collision.travels_rerouted, 1u);
  const TravelRoute& lifted = low.result.trajectory.paths[1].arrival;
  ASSERT_TRUE(lifted.lift_mm);
  EXPECT_GT(*lifted.lift_mm, 5.0);
  EXPECT_FALSE(lifted.height_mm);
  // A wall 50 mm tall: over it at the safe height.
  const Planned tall = plan_with(WallChecker(start_z + 50.0, std::size_t(-1)));
  EXPECT_EQ(tall.result.summary.collision.travels_rerouted, 1u);
  EXPECT_EQ(tall.result.trajectory.paths[1].arrival.height_mm, 250.0);
  // Unchecked, the travel keeps the profile's route and nothing is counted.
  const Planned off = plan_with(WallChecker(start_z + 50.0, std::size_t(-1)), false);
  EXPECT_EQ(off.result.summary.collision.travels_checked, 0u);
  EXPECT_TRUE(off.result.trajectory.paths[1].arrival.is_default());
}

TEST(TravelPlanning, AWallNoRouteClearsIsReportedAndTheProfilesRouteWritten) {
  const double start_z = plan_with(WallChecker(-1e9, std::size_t(-1))).start_z_mm;
  const Planned p = plan_with(WallChecker(start_z + 1000.0, std::size_t(-1)));
  const CollisionSummary& c = p.result.summary.collision;
  EXPECT_EQ(c.travels_colliding, 1u);
  EXPECT_EQ(c.travels_rerouted, 0u);
  ASSERT_EQ(c.travels_unavoidable.size(), 1u);
  EXPECT_EQ(c.travels_unavoidable.front().waypoint_id, 5u) << "the second path's first waypoint";
  EXPECT_TRUE(p.result.trajectory.paths[1].arrival.is_default());
}

TEST(TravelPlanning, ATravelIntoACollidingStartIsCountedApartAndNotReRouted) {
  const double start_z = plan_with(WallChecker(-1e9, std::size_t(-1))).start_z_mm;
  // The second path's first waypoint collides in every pose: printed as unavoidable.
  const Planned p = plan_with(WallChecker(start_z + 5.0, 5));
  const CollisionSummary& c = p.result.summary.collision;
  EXPECT_EQ(c.unavoidable.size(), 1u);
  EXPECT_EQ(c.travels_colliding, 1u);
  EXPECT_EQ(c.travels_at_colliding_poses, 1u);
  EXPECT_EQ(c.travels_rerouted, 0u);
  EXPECT_TRUE(c.travels_unavoidable.empty());
}

}  // namespace
}  // namespace maam
