// The travel's machine poses: the profile's route and the re-routes the planner may choose.
#include "maam/machine/travel_route.hpp"

#include <gtest/gtest.h>

#include "test_machines.hpp"

namespace maam {
namespace {

AxisConfig pose_at(const KinematicChain& chain, const MachineProfile& profile, const Vec3& tip, double b_deg,
                   double c_deg, int tool = 0) {
  AxisConfig q;
  q.rotary_rad = {deg_to_rad(b_deg), deg_to_rad(c_deg)};
  q.linear_mm = chain.linear_for(tip, q.rotary_rad, profile.tools[std::size_t(tool)].offset_mm);
  return q;
}

MachineProfile with_safe_height() {
  MachineProfile m = test::reference_machine();
  m.travel.safe_z_mm = 250.0;
  return m;
}

class TravelRouteTest : public ::testing::Test {
 protected:
  MachineProfile profile = with_safe_height();
  KinematicChain chain = profile.chain();
};

TEST_F(TravelRouteTest, TheLiftFollowsTheNozzleAxis) {
  const AxisConfig from = pose_at(chain, profile, Vec3(5, -3, 2), 30.0, 40.0);
  const TravelPose lifted = lifted_pose(chain, profile, from, 0, TravelRoute{});
  const ToolPose before = chain.forward(from, Vec3::Zero());
  const ToolPose after = chain.forward(lifted.axes, Vec3::Zero());
  EXPECT_LT((after.tip_mm - (before.tip_mm + profile.travel.lift_mm * before.axis)).norm(), 1e-9);
  ASSERT_TRUE(lifted.tip_mm);
  EXPECT_LT((*lifted.tip_mm - after.tip_mm).norm(), 1e-9);
  EXPECT_EQ(lifted.axes.rotary_rad, from.rotary_rad);
  TravelRoute high;
  high.lift_mm = 8.0;
  const ToolPose higher = chain.forward(lifted_pose(chain, profile, from, 0, high).axes, Vec3::Zero());
  EXPECT_NEAR((higher.tip_mm - before.tip_mm).norm(), 8.0, 1e-9);
}

TEST_F(TravelRouteTest, ASmallTurnGoesStraightToAboveTheStartThenDownItsAxis) {
  const AxisConfig from = pose_at(chain, profile, Vec3(0, 0, 2), 10.0, 0.0);
  const AxisConfig to = pose_at(chain, profile, Vec3(20, 5, 2), 12.0, 2.0);
  const std::vector<TravelPose> poses = travel_poses(chain, profile, from, 0, to, 0, TravelRoute{});
  ASSERT_EQ(poses.size(), 3u);  // lifted, above the start, the start
  const ToolPose start = chain.forward(to, Vec3::Zero());
  const ToolPose above = chain.forward(poses[1].axes, Vec3::Zero());
  EXPECT_LT((above.tip_mm - (start.tip_mm + profile.travel.lift_mm * start.axis)).norm(), 1e-9);
  EXPECT_EQ(poses[1].axes.rotary_rad, to.rotary_rad);
  EXPECT_EQ(poses.back().axes.linear_mm, to.linear_mm);
}

TEST_F(TravelRouteTest, ALargeTurnRisesToTheSafeHeightAndChangesTheToolThere) {
  const AxisConfig from = pose_at(chain, profile, Vec3(0, 0, 2), 10.0, 0.0);
  const AxisConfig to = pose_at(chain, profile, Vec3(20, 5, 2), 40.0, 90.0, 1);
  const std::vector<TravelPose> poses = travel_poses(chain, profile, from, 0, to, 1, TravelRoute{});
  ASSERT_EQ(poses.size(), 5u);  // lifted, up, over, above, the start
  EXPECT_EQ(poses[0].tool, 0);
  EXPECT_EQ(poses[1].tool, 0) << "the rise is made with the tool that printed";
  for (std::size_t k = 2; k < poses.size(); ++k) EXPECT_EQ(poses[k].tool, 1);
  EXPECT_DOUBLE_EQ(poses[1].axes.linear_mm.z(), profile.travel.safe_z_mm);
  EXPECT_EQ(poses[1].axes.rotary_rad, from.rotary_rad);
  EXPECT_EQ(poses[1].axes.linear_mm.x(), poses[0].axes.linear_mm.x());
  EXPECT_DOUBLE_EQ(poses[2].axes.linear_mm.z(), profile.travel.safe_z_mm);
  EXPECT_EQ(poses[2].axes.rotary_rad, to.rotary_rad);
  EXPECT_EQ(poses[2].axes.linear_mm.x(), poses[3].axes.linear_mm.x()) << "the descent is vertical";
}

TEST_F(TravelRouteTest, ReroutesRiseAndTurnAtTheHeight) {
  const AxisConfig from = pose_at(chain, profile, Vec3(0, 0, 2), 0.0, 0.0);
  const AxisConfig to = pose_at(chain, profile, Vec3(20, 0, 2), 1.0, 0.0);
  const std::vector<TravelRoute> routes = travel_reroutes(profile, from, to);
  ASSERT_GE(routes.size(), 3u);
  EXPECT_GT(routes[0].lift_mm.value_or(0.0), profile.travel.lift_mm);
  EXPECT_FALSE(routes[0].height_mm);
  EXPECT_EQ(routes[1].height_mm, profile.travel.safe_z_mm);
  ASSERT_TRUE(routes[2].turn_at_height);
  for (const TravelRoute& r : routes) EXPECT_FALSE(r.is_default());
  // The small turn alone would go straight; a route with a height rises all the same, and with
  // the turn at the height the rotaries turn in place up there before the head moves across.
  const std::vector<TravelPose> poses = travel_poses(chain, profile, from, 0, to, 0, routes[2]);
  ASSERT_EQ(poses.size(), 6u);  // lifted, up, turned, over, above, the start
  EXPECT_EQ(poses[2].axes.linear_mm, poses[1].axes.linear_mm);
  EXPECT_EQ(poses[2].axes.rotary_rad, to.rotary_rad);
  EXPECT_DOUBLE_EQ(poses[3].axes.linear_mm.z(), profile.travel.safe_z_mm);
  // Without a safe height in the profile, the height is taken above the higher end.
  MachineProfile no_safe = profile;
  no_safe.travel.safe_z_mm = 0.0;
  const std::vector<TravelRoute> own = travel_reroutes(no_safe, from, to);
  ASSERT_GE(own.size(), 2u);
  EXPECT_GT(own[1].height_mm.value_or(0.0), std::max(from.linear_mm.z(), to.linear_mm.z()));
}

}  // namespace
}  // namespace maam
