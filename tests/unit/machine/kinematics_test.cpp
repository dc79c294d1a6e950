#include <gtest/gtest.h>

#include "maam/machine/kinematics.hpp"
#include "test_machines.hpp"

namespace maam {
namespace {

using test::reference_chain;

TEST(Kinematics, ReferenceMatchesDatasetClosedForm) {
  const KinematicChain chain = reference_chain();
  const Vec3 n = Vec3(0.3, -0.4, 0.8).normalized();
  const double b = -std::acos(n.z());
  const double c = -std::atan2(n.y(), n.x());
  const OrientationSolutions s = chain.inverse_orientation(n);
  ASSERT_EQ(s.count, 2);
  bool found = false;
  for (int k = 0; k < 2; ++k)
    found |= std::abs(wrap_angle(s.rotary_rad[k][0] - b)) < 1e-12 &&
             std::abs(wrap_angle(s.rotary_rad[k][1] - c)) < 1e-12;
  EXPECT_TRUE(found);
  const Vec3 p(3, -7, 12);
  const Vec3 xyz = chain.linear_for(p, {b, c}, Vec3::Zero());
  const Vec3 expected = Eigen::AngleAxisd(b, Vec3::UnitY()) * (Eigen::AngleAxisd(c, Vec3::UnitZ()) * (p + Vec3(0, 0, 40.5)));
  EXPECT_LT((xyz - expected).norm(), 1e-12);
  AxisConfig q;
  q.linear_mm = xyz;
  q.rotary_rad = {b, c};
  const ToolPose pose = chain.forward(q, Vec3::Zero());
  EXPECT_LT((pose.tip_mm - p).norm(), 1e-12);
  EXPECT_LT((pose.axis - n).norm(), 1e-12);
  EXPECT_EQ(chain.singular_axis(), 1);
}

TEST(Kinematics, SingularOrientationTakesTheHint) {
  const KinematicChain chain = reference_chain();
  const OrientationSolutions s = chain.inverse_orientation(Vec3::UnitZ(), 0.7);
  ASSERT_GE(s.count, 1);
  EXPECT_NEAR(s.rotary_rad[0][0], 0.0, 1e-12);
  EXPECT_NEAR(s.rotary_rad[0][1], 0.7, 1e-12);
}

}  // namespace
}  // namespace maam
