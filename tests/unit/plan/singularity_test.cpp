#include <gtest/gtest.h>

#include "maam/plan/singularity.hpp"
#include "maam/plan/smoothing.hpp"
#include "test_machines.hpp"

namespace maam {
namespace {

using test::reference_chain;

//! Nozzle tilted `tilt_deg` from vertical towards azimuth `azimuth_deg`.
Vec3 tilted(double tilt_deg, double azimuth_deg) {
  const double t = deg_to_rad(tilt_deg), a = deg_to_rad(azimuth_deg);
  return Vec3(std::sin(t) * std::cos(a), std::sin(t) * std::sin(a), std::cos(t));
}

const double kAlpha = deg_to_rad(6.0);

TEST(Singularity, RunAtToolpathStartTakesTheAnchorAfter) {
  std::vector<Vec3> n{tilted(2, 10), tilted(1, 200), tilted(3, 90), tilted(20, 30), tilted(22, 35)};
  const auto runs = process_singular_runs(n, reference_chain(), kAlpha, 0.0);
  ASSERT_EQ(runs.size(), 1u);
  EXPECT_EQ(runs[0].kind, SingularRunKind::start);
  EXPECT_EQ(runs[0].first, 0u);
  EXPECT_EQ(runs[0].last, 2u);
  for (int i = 0; i < 3; ++i) EXPECT_LT((n[std::size_t(i)] - tilted(20, 30)).norm(), 1e-12);
}

TEST(Singularity, RunAtToolpathEndTakesTheAnchorBefore) {
  std::vector<Vec3> n{tilted(20, 30), tilted(15, 35), tilted(5, 90), tilted(1, 270)};
  const auto runs = process_singular_runs(n, reference_chain(), kAlpha, 0.0);
  ASSERT_EQ(runs.size(), 1u);
  EXPECT_EQ(runs[0].kind, SingularRunKind::end);
  EXPECT_LT((n[2] - tilted(15, 35)).norm(), 1e-12);
  EXPECT_LT((n[3] - tilted(15, 35)).norm(), 1e-12);
}

TEST(Singularity, InteriorMinorArcLocksTiltAndSpacesTheSingularAxis) {
  const KinematicChain chain = reference_chain();
  std::vector<Vec3> n{tilted(20, 0), tilted(4, 170), tilted(1, 300), tilted(2, 20), tilted(20, 60)};
  const auto runs = process_singular_runs(n, chain, kAlpha, 0.0);
  ASSERT_EQ(runs.size(), 1u);
  EXPECT_EQ(runs[0].kind, SingularRunKind::minor_arc);
  const double c0 = canonical_solution(chain, n[0], 0.0)[1];
  const double c4 = canonical_solution(chain, n[4], 0.0)[1];
  const double step = wrap_angle(c4 - c0) / 4.0;
  for (std::size_t i = 1; i <= 3; ++i) {
    EXPECT_NEAR(chain.singular_angle(n[i]), kAlpha, 1e-12);
    const auto r = canonical_solution(chain, n[i], 0.0);
    EXPECT_NEAR(r[0], -kAlpha, 1e-12);
    EXPECT_NEAR(wrap_angle(r[1] - c0), step * double(i), 1e-9);
  }
}

TEST(Singularity, InteriorRunWithFarApartAnchorsFlipsThroughThePole) {
  const KinematicChain chain = reference_chain();
  std::vector<Vec3> n{tilted(20, 0), tilted(4, 60), tilted(3, 100), tilted(20, 150)};
  const auto runs = process_singular_runs(n, chain, kAlpha, 0.0);
  ASSERT_EQ(runs.size(), 1u);
  EXPECT_EQ(runs[0].kind, SingularRunKind::flip);
  // The end anchor's other solution is 30 deg away in C instead of 150: the run's C moves by a
  // third of that per step and B crosses zero.
  const double c0 = canonical_solution(chain, n[0], 0.0)[1];
  for (std::size_t i = 1; i <= 2; ++i) {
    const OrientationSolutions s = chain.inverse_orientation(n[i], c0);
    double best = 1e9;
    for (int k = 0; k < s.count; ++k) best = std::min(best, std::abs(wrap_angle(s.rotary_rad[std::size_t(k)][1] - c0)));
    EXPECT_LT(best, deg_to_rad(30.0) * double(i) / 3.0 + 1e-9);
  }
}

TEST(Singularity, WholeToolpathSingularKeepsTheMachinesSingularAxis) {
  const KinematicChain chain = reference_chain();
  const double machine_c = deg_to_rad(37.0);
  std::vector<Vec3> n{tilted(2, 10), tilted(3, 100), tilted(1, 250)};
  const auto runs = process_singular_runs(n, chain, kAlpha, machine_c);
  ASSERT_EQ(runs.size(), 1u);
  EXPECT_EQ(runs[0].kind, SingularRunKind::whole_toolpath);
  for (const Vec3& v : n) {
    const OrientationSolutions s = chain.inverse_orientation(v, machine_c);
    bool on_plane = false;
    for (int k = 0; k < s.count; ++k)
      on_plane |= std::abs(std::sin(s.rotary_rad[std::size_t(k)][1] - machine_c)) < 1e-9;
    EXPECT_TRUE(on_plane);
    EXPECT_LE(chain.singular_angle(v), kAlpha);
  }
}

TEST(Singularity, StraightPathThroughThePoleKeepsCStill) {
  const KinematicChain chain = reference_chain();
  std::vector<Vec3> n;
  for (int i = 0; i <= 20; ++i) n.push_back(tilted(20.0 - 2.0 * i, 0));  // 20 deg .. -20 deg over the top
  const auto runs = process_singular_runs(n, chain, kAlpha, 0.0);
  ASSERT_EQ(runs.size(), 1u);
  EXPECT_EQ(runs[0].kind, SingularRunKind::flip);
  for (std::size_t i = runs[0].first; i <= runs[0].last; ++i) {
    EXPECT_NEAR(n[i].y(), 0.0, 1e-12);  // stays in the plane of the path: C does not move
  }
}

TEST(Smoothing, KeepsEndpointsAndReducesTheKink) {
  std::vector<Vec3> n{tilted(10, 0), tilted(10, 0), tilted(30, 0), tilted(10, 0), tilted(10, 0)};
  const std::vector<Vec3> before = n;
  smooth_orientations(n, {0.5, 3});
  EXPECT_EQ(n.front(), before.front());
  EXPECT_EQ(n.back(), before.back());
  EXPECT_LT(std::acos(n[2].z()), deg_to_rad(30.0) - deg_to_rad(5.0));
  for (const Vec3& v : n) EXPECT_NEAR(v.norm(), 1.0, 1e-12);
}

}  // namespace
}  // namespace maam
