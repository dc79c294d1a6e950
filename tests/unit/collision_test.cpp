// The collision stage: hull and distance geometry, the proven sweep bound, and the fast
// (Embree + FCL) checker against the brute-force exact one on seeded random poses and edges.
#include <gtest/gtest.h>

#include <cstdlib>
#include <random>

#include "maam/collision_exact.hpp"
#include "maam/collision_fast.hpp"
#include "maam/collision_fixtures.hpp"
#include "maam/collision_model.hpp"
#include "maam/machine_meshes.hpp"
#include "test_machines.hpp"

namespace maam {
namespace {

TEST(CollisionGeometry, HullOfACubeHasSixFacesWorthOfPlanesAndExactDistances) {
  std::vector<Vec3> pts;
  for (int i = 0; i < 8; ++i) pts.emplace_back(i & 1, (i >> 1) & 1, (i >> 2) & 1);
  pts.emplace_back(0.5, 0.5, 0.5);  // interior point: not a hull vertex
  const ConvexPolytope c = convex_hull(pts);
  EXPECT_EQ(c.vertices.size(), 8u);
  EXPECT_EQ(c.triangles.size(), 12u);
  EXPECT_EQ(c.edges.size(), 18u);
  EXPECT_NEAR(signed_distance(c, Vec3(0.5, 0.5, 0.5)), -0.5, 1e-12);
  EXPECT_NEAR(signed_distance(c, Vec3(2, 0.5, 0.5)), 1.0, 1e-12);
  EXPECT_NEAR(signed_distance(c, Vec3(2, 2, 0.5)), std::sqrt(2.0), 1e-12);
  EXPECT_NEAR(segment_signed_distance(c, Vec3(-1, 3, 0.5), Vec3(3, 3, 0.5)), 2.0, 1e-6);
  EXPECT_TRUE(triangle_intersects(c, Vec3(-1, -1, 0.5), Vec3(3, -1, 0.5), Vec3(-1, 3, 0.5)));  // cuts through
  EXPECT_FALSE(triangle_intersects(c, Vec3(-1, -1, 1.5), Vec3(3, -1, 1.5), Vec3(-1, 3, 1.5)));
  EXPECT_TRUE(triangle_intersects(c, Vec3(0.2, 0.2, 0.2), Vec3(0.3, 0.2, 0.2), Vec3(0.2, 0.3, 0.2)));  // inside
  EXPECT_THROW(convex_hull({Vec3(0, 0, 0), Vec3(1, 0, 0), Vec3(0, 1, 0), Vec3(1, 1, 0)}), std::invalid_argument);
}

TEST(CollisionGeometry, HeadShapeIsCutAtTheClearanceAndBoundedBySphereAndInflation) {
  const HeadShape h = make_head_shape(make_head_mesh({}), 1.0);
  double zmin = 1e9;
  for (const Vec3& v : h.hull.vertices) {
    zmin = std::min(zmin, v.z());
    EXPECT_LE((v - h.centre_mm).norm(), h.bounding_radius_mm);
  }
  EXPECT_NEAR(zmin, 1.0, 1e-9);
  EXPECT_LT(h.bounding_radius_mm, 22.0);  // cone 45 deg to r = 20 at z = 20, cylinder to z = 30
  EXPECT_GT(signed_distance(h.hull, Vec3(0, 0, 0.5)), 0.0);  // the nozzle end is in the clearance
  EXPECT_LT(signed_distance(h.hull, Vec3(0, 0, 5)), 0.0);
  const HeadShape big = inflate_head_shape(h, 0.3);
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  for (int i = 0; i < 200; ++i) {  // every point within 0.3 of the head is inside the inflated one
    const Vec3& v = h.hull.vertices[std::size_t(i) % h.hull.vertices.size()];
    const Vec3 d = Vec3(u(rng), u(rng), u(rng)).normalized() * 0.3;
    EXPECT_LE(signed_distance(big.hull, v + d), 1e-9);
  }
  EXPECT_THROW(make_head_shape(make_head_mesh({}), 40.0), std::invalid_argument);
}

struct Scene {
  MachineProfile profile = test::reference_machine();
  SampleModel model = make_leaning_plate(12.0, 60.0);
  std::unique_ptr<CollisionModel> collision;
  Scene() {
    for (Layer& l : model.job.layers)
      for (Toolpath& p : l.toolpaths)
        for (Waypoint& w : p.waypoints) w.thickness_mm = 0.4;
    profile.tip_clearance_mm = 1.0;
    collision = std::make_unique<CollisionModel>(profile, make_head_mesh({}), make_platform_mesh({}), model.job);
  }
  std::vector<const Waypoint*> waypoints() const {
    std::vector<const Waypoint*> out;
    for (const Layer& l : model.job.layers)
      for (const Toolpath& p : l.toolpaths)
        for (const Waypoint& w : p.waypoints) out.push_back(&w);
    return out;
  }
};

//! A pose at waypoint w whose nozzle is tilted up to `max_tilt_deg` in a random direction.
AxisConfig random_pose(const Scene& s, const Waypoint& w, std::mt19937_64& rng, double max_tilt_deg) {
  std::uniform_real_distribution<double> u(0.0, 1.0);
  const double tilt = deg_to_rad(max_tilt_deg) * u(rng), phi = 2 * kPi * u(rng);
  const Vec3 n(std::sin(tilt) * std::cos(phi), std::sin(tilt) * std::sin(phi), std::cos(tilt));
  const KinematicChain chain = s.profile.chain();
  const OrientationSolutions sol = chain.inverse_orientation(n);
  AxisConfig q;
  q.rotary_rad = sol.rotary_rad[std::size_t(u(rng) < 0.5 ? 0 : sol.count - 1)];
  q.linear_mm = chain.linear_for(w.position_mm, q.rotary_rad, Vec3::Zero());
  return q;
}

std::size_t case_count(std::size_t fallback) {
  if (const char* env = std::getenv("MAAM_COLLISION_CASES")) return std::size_t(std::strtoull(env, nullptr, 10));
  return fallback;
}

TEST(CollisionSweep, MotionBoundHoldsOnDenselySampledMoves) {
  const Scene s;
  std::mt19937_64 rng(11);
  const auto wps = s.waypoints();
  const HeadShape& h = s.collision->head();
  for (int i = 0; i < 50; ++i) {
    const AxisConfig a = random_pose(s, *wps[rng() % wps.size()], rng, 70);
    const AxisConfig b = random_pose(s, *wps[rng() % wps.size()], rng, 70);
    const double bound = s.collision->motion_bound_mm(a, b, 0);
    const AxisConfig bb = s.collision->unwrap_to(a, b);
    const int n = 400;
    double moved = 0.0;
    Eigen::Isometry3d prev = s.collision->head_to_part(a, 0);
    for (int k = 1; k <= n; ++k) {
      AxisConfig q;
      const double t = double(k) / n;
      q.linear_mm = a.linear_mm + t * (bb.linear_mm - a.linear_mm);
      for (std::size_t j = 0; j < 2; ++j) q.rotary_rad[j] = a.rotary_rad[j] + t * (bb.rotary_rad[j] - a.rotary_rad[j]);
      const Eigen::Isometry3d cur = s.collision->head_to_part(q, 0);
      double step = 0.0;
      for (const Vec3& v : h.hull.vertices) step = std::max(step, (cur * v - prev * v).norm());
      moved = std::max(moved, step * n);  // speed along the move, per unit parameter
      prev = cur;
    }
    EXPECT_LE(moved, bound * (1.0 + 1e-6)) << "move " << i;
  }
}

TEST(CollisionCheckers, FastAgreesWithBruteForceOnRandomPosesAndEdges) {
  const Scene s;
  const ExactCollisionChecker exact(*s.collision);
  const FastCollisionChecker fast(*s.collision);
  std::mt19937_64 rng(2024);
  auto wps = s.waypoints();
  const std::size_t n = case_count(150);
  // Poses in print order, as the planner asks (the fast checker keeps the current layer).
  std::vector<std::size_t> picks(n);
  for (auto& p : picks) p = std::size_t(rng() % (wps.size() - 1));
  std::sort(picks.begin(), picks.end());
  std::size_t colliding = 0, free = 0, edge_colliding = 0, edge_free = 0;
  for (std::size_t i = 0; i < n; ++i) {
    const Waypoint& w = *wps[picks[i]];
    const Waypoint& next = *wps[picks[i] + 1];
    const AxisConfig q = random_pose(s, w, rng, 75);
    const CandidatePose pose{&w, q, 0};
    const bool e = exact.is_valid(pose);
    ASSERT_EQ(fast.is_valid(pose), e) << "pose " << i << " at waypoint " << w.id;
    (e ? free : colliding) += 1;
    if (e) EXPECT_EQ(exact.penetration_mm(pose), 0.0);
    else EXPECT_GT(fast.penetration_mm(pose), 0.0);
    const AxisConfig q2 = random_pose(s, next, rng, 75);
    const CandidatePose to{&next, q2, 0};
    const bool em = exact.check_motion(pose, to);
    ASSERT_EQ(fast.check_motion(pose, to), em) << "edge " << i << " to waypoint " << next.id;
    (em ? edge_free : edge_colliding) += 1;
  }
  // Both outcomes occur often enough for the comparison to mean something.
  EXPECT_GT(colliding, n / 10);
  EXPECT_GT(free, n / 10);
  EXPECT_GT(edge_colliding, n / 10);
  EXPECT_GT(edge_free, n / 20);
  const CollisionStats& st = fast.stats();
  EXPECT_GT(st.rays_cast, 0u);
  EXPECT_GT(st.decided_free_early + st.decided_colliding_early, 0u);
  std::printf("fast checker: %zu poses, %zu free early, %zu colliding early, %zu to FCL (%zu colliding), %zu rays\n",
              st.pose_checks, st.decided_free_early, st.decided_colliding_early, st.passed_exact,
              st.confirmed_colliding, st.rays_cast);
}

}  // namespace
}  // namespace maam
