// The planner's travel checks against checkers that put a wall between two paths, or make a
// path's start collide: which route is chosen, and what is counted.
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <functional>
#include <vector>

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

//! The two paths on the reference machine with a safe height, `checker` deciding poses and moves.
template <typename Checker>
PlanResult plan_two_paths(const Checker& checker, bool check_travels = true) {
  MachineProfile profile = test::reference_machine();
  profile.travel.safe_z_mm = 250.0;
  PlannerSettings settings = PlannerSettings::from_profile(profile);
  settings.validity = &checker;
  settings.motion = &checker;
  settings.check_travels = check_travels;
  return plan(two_paths(), profile, settings);
}

Planned plan_with(const WallChecker& checker, bool check_travels = true) {
  Planned p{plan_two_paths(checker, check_travels), 0.0};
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

//! Every pose free; a move collides where `blocks` says so. The moves asked about are kept.
class MoveChecker : public ValidityChecker, public MotionValidator {
 public:
  using Blocks = std::function<bool(const CandidatePose& from, const CandidatePose& to)>;
  explicit MoveChecker(Blocks blocks) : blocks_(std::move(blocks)) {}
  bool is_valid(const CandidatePose&) const override { return true; }
  double penetration_mm(const CandidatePose&, double) const override { return 0.0; }
  bool check_motion(const CandidatePose& from, const CandidatePose& to) const override {
    moves.push_back({from.axes, to.axes});
    return !blocks_(from, to);
  }
  mutable std::vector<std::array<AxisConfig, 2>> moves;

 private:
  Blocks blocks_;
};

bool same(const AxisConfig& a, const AxisConfig& b) {
  return (a.linear_mm - b.linear_mm).norm() < 1e-9 && a.rotary_rad == b.rotary_rad;
}

TEST(TravelPlanning, TheFirstArrivalIsCheckedFromItsFirstWrittenPose) {
  const MoveChecker free([](const CandidatePose&, const CandidatePose&) { return false; });
  const PlanResult p = plan_two_paths(free);
  const CollisionSummary& c = p.summary.collision;
  EXPECT_TRUE(c.first_arrival_checked);
  EXPECT_FALSE(c.first_arrival_colliding);
  EXPECT_EQ(c.travels_checked, 1u) << "the first arrival is not a travel between paths";
  const AxisConfig& start = p.trajectory.paths.front().points.front().axes;
  // The approach into the first start along its nozzle is asked about; the move out of the zero
  // pose the writer starts from (wherever the start code left the machine) is not.
  EXPECT_TRUE(std::any_of(free.moves.begin(), free.moves.end(), [&](const auto& m) { return same(m[1], start); }));
  EXPECT_TRUE(std::none_of(free.moves.begin(), free.moves.end(), [](const auto& m) { return same(m[0], AxisConfig{}); }));
}

TEST(TravelPlanning, AFirstArrivalWhoseApproachCollidesTakesTheHigherLift) {
  // Approaching the first start (waypoint 0) from less than 5 mm above it collides.
  const MoveChecker low([](const CandidatePose& from, const CandidatePose& to) {
    const double drop_mm = from.axes.linear_mm.z() - to.axes.linear_mm.z();
    return to.waypoint->id == 0 && drop_mm > 0.0 && drop_mm < 5.0;
  });
  const PlanResult p = plan_two_paths(low);
  const CollisionSummary& c = p.summary.collision;
  EXPECT_TRUE(c.first_arrival_colliding);
  EXPECT_TRUE(c.first_arrival_rerouted);
  const TravelRoute& arrival = p.trajectory.paths.front().arrival;
  ASSERT_TRUE(arrival.lift_mm);
  EXPECT_GT(*arrival.lift_mm, 5.0);
  // Every approach into it collides: reported, and the profile's route written.
  const MoveChecker blocked([](const CandidatePose&, const CandidatePose& to) { return to.waypoint->id == 0; });
  const PlanResult q = plan_two_paths(blocked);
  EXPECT_TRUE(q.summary.collision.first_arrival_colliding);
  EXPECT_FALSE(q.summary.collision.first_arrival_rerouted);
  EXPECT_TRUE(q.trajectory.paths.front().arrival.is_default());
}

TEST(TravelPlanning, TheLiftAfterTheLastPathIsCheckedAgainstTheWholePrint) {
  const MoveChecker free([](const CandidatePose&, const CandidatePose&) { return false; });
  const PlanResult p = plan_two_paths(free);
  EXPECT_TRUE(p.summary.collision.final_lift_checked);
  EXPECT_FALSE(p.summary.collision.final_lift_colliding);
  const AxisConfig end = p.trajectory.paths.back().points.back().axes;
  ASSERT_FALSE(free.moves.empty());
  EXPECT_TRUE(same(free.moves.back()[0], end)) << "the last move asked about leaves the last waypoint";
  EXPECT_NEAR(free.moves.back()[1].linear_mm.z() - end.linear_mm.z(), 2.0, 1e-9) << "the profile's lift";
  // A move up out of the last waypoint (id 9), with all ten printed, collides: reported.
  const MoveChecker above([](const CandidatePose& from, const CandidatePose& to) {
    return from.waypoint->id == 9 && to.waypoint->id == 9 && to.axes.linear_mm.z() > from.axes.linear_mm.z();
  });
  const PlanResult q = plan_two_paths(above);
  EXPECT_TRUE(q.summary.collision.final_lift_colliding);
}

}  // namespace
}  // namespace maam
