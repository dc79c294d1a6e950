// The collision stage: hull and distance geometry, the proven sweep bound, and the fast
// (Embree + FCL) checker against the brute-force exact one on seeded random poses and edges.
#include <gtest/gtest.h>

#include <cstdlib>
#include <optional>
#include <random>

#include "maam/collision/carriage.hpp"
#include "maam/collision/collision_exact.hpp"
#include "maam/collision/collision_fast.hpp"
#include "maam/collision/collision_model.hpp"
#include "maam/fixtures/collision_fixtures.hpp"
#include "maam/machine/machine_meshes.hpp"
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

TEST(CollisionGeometry, AMovingShapeStaysInsideItsTurnedSphereAndGrownFacePlanes) {
  // The reference nozzle and the idle one beside it (whole, raised): every point p moved by up to
  // tip + turn |p| stays in the turned sphere and behind each face plane pushed out by
  // tip + turn_grow_mm; both are tighter than the whole reach would give.
  const auto parts = carriage_parts(test::reference_machine(), make_reference_carriage_mesh());
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  for (const HeadShape& shape : parts.front().parts) {
    ASSERT_EQ(shape.turn_envelope.size(), shape.hull.planes.size());
    const auto& v = shape.hull.vertices;
    for (int i = 0; i < 60; ++i) {
      const double tip = i % 3 == 0 ? 0.0 : 2.0 * u(rng), turn = i % 4 == 0 ? 0.0 : 0.3 * u(rng) * u(rng);
      const Sphere sphere = turned_sphere(shape, tip, turn);
      EXPECT_LE(sphere.radius_mm, shape.bounding_radius_mm + tip + turn * shape.reach_mm + 1e-9);
      for (std::size_t k = 0; k < 40; ++k) {
        // A point of the hull (a vertex, or between two), moved the whole way in a random direction.
        const Vec3& a = v[rng() % v.size()];
        const Vec3 p = a + u(rng) * (v[rng() % v.size()] - a);
        const Vec3 dir = Vec3(2 * u(rng) - 1, 2 * u(rng) - 1, 2 * u(rng) - 1).normalized();
        const Vec3 moved = p + (tip + turn * p.norm()) * dir;
        EXPECT_LE((moved - sphere.centre_mm).norm(), sphere.radius_mm * (1.0 + 1e-12)) << "turn " << turn;
        for (std::size_t f = 0; f < shape.hull.planes.size(); ++f) {
          const std::size_t j = std::size_t(shape.hull.planes[f]);
          EXPECT_LE(shape.hull.normals[j].dot(moved) - shape.hull.offsets[j], tip + turn_grow_mm(shape, f, turn) + 1e-9);
        }
      }
      // The envelope is the vertices' maximum, not more.
      for (std::size_t f = 0; f < shape.hull.planes.size(); f += 7) {
        const std::size_t j = std::size_t(shape.hull.planes[f]);
        double brute = -1e300;
        for (const Vec3& p : v) brute = std::max(brute, shape.hull.normals[j].dot(p) - shape.hull.offsets[j] + turn * p.norm());
        EXPECT_NEAR(turn_grow_mm(shape, f, turn), brute, 1e-9);
      }
    }
  }
  // The printing nozzle's cut (its first, most downward plane) barely moves when it turns, and the
  // sphere of a turning nozzle reaches less far below the tip than its grown bounding sphere.
  const HeadShape& nozzle = parts.front().parts.front();
  EXPECT_LT(turn_grow_mm(nozzle, 0, 0.1), 0.25 * 0.1 * nozzle.reach_mm);
  const Sphere turned = turned_sphere(nozzle, 0.0, 0.1);
  EXPECT_GT(turned.centre_mm.z() - turned.radius_mm,
            nozzle.centre_mm.z() - nozzle.bounding_radius_mm - 0.1 * nozzle.reach_mm + 1.0);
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
    collision = std::make_unique<CollisionModel>(profile, make_reference_carriage_mesh(), make_platform_mesh({}), model.job);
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

//! Twice the farthest a vertex of the tool's swept carriage (or of its part `part`) gets from its
//! place at the middle pose along the move from a to b (unwrapped), from dense sampling: what
//! motion_bound_mm must not be below.
double sampled_reach(const CollisionModel& m, const AxisConfig& a, const AxisConfig& b, int tool,
                     bool machine_frame = false, std::optional<std::size_t> part = std::nullopt) {
  const int n = 200;
  auto at = [&](double t) {
    AxisConfig q;
    q.linear_mm = a.linear_mm + t * (b.linear_mm - a.linear_mm);
    for (std::size_t j = 0; j < 2; ++j) q.rotary_rad[j] = a.rotary_rad[j] + t * (b.rotary_rad[j] - a.rotary_rad[j]);
    return machine_frame ? m.head_to_machine(q, tool) : m.head_to_part(q, tool);
  };
  const Eigen::Isometry3d mid = at(0.5);
  double farthest = 0.0;
  for (int k = 0; k <= n; ++k) {
    const Eigen::Isometry3d cur = at(double(k) / n);
    const auto& parts = m.inflated_parts(tool, 0);
    for (std::size_t p = 0; p < parts.size(); ++p)
      if (!part || p == *part)
        for (const Vec3& v : parts[p].hull.vertices) farthest = std::max(farthest, (cur * v - mid * v).norm());
  }
  return 2.0 * farthest;
}

TEST(CollisionSweep, MotionBoundHoldsOnDenselySampledMovesAndTheirParts) {
  // Table-table, head-head and mixed chains, both tools, whole moves and sub-intervals.
  std::vector<MachineProfile> machines{test::reference_machine()};
  for (const char* name : {"head_cb_rs274.json", "rrf_table_c_head_a.json", "linuxcnc_tcp_trunnion_ac.json"})
    machines.push_back(load_machine_profile(std::string(MAAM_SOURCE_DIR "/machine_profiles/") + name));
  const SampleModel sample = make_leaning_plate(12.0, 60.0);
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  for (std::size_t mi = 0; mi < machines.size(); ++mi) {
    MachineProfile& profile = machines[mi];
    profile.tip_clearance_mm = 1.0;
    const CollisionModel model(profile, make_reference_carriage_mesh(), make_platform_mesh({}), sample.job);
    // With a part fixed in the machine frame the bound covers the head's motion there too.
    const CollisionModel framed(profile, CollisionMeshes{make_reference_carriage_mesh(), make_platform_mesh({}), {}, {make_platform_mesh({})}},
                                sample.job);
    double tightest = 0.0;
    for (int i = 0; i < 40; ++i) {
      AxisConfig a, b;
      for (int k = 0; k < 3; ++k) a.linear_mm[k] = 200 * u(rng) - 100, b.linear_mm[k] = a.linear_mm[k] + 20 * u(rng) - 10;
      for (std::size_t j = 0; j < 2; ++j) {
        a.rotary_rad[j] = 4 * u(rng) - 2;
        b.rotary_rad[j] = a.rotary_rad[j] + (i % 2 ? 0.05 : 1.5) * (2 * u(rng) - 1);
      }
      const int tool = int(rng() % profile.tools.size());
      const AxisConfig bb = model.unwrap_to(a, b);
      const double whole = model.motion_bound_mm(a, b, tool);
      const double reach = sampled_reach(model, a, bb, tool);
      EXPECT_LE(reach, whole * (1.0 + 1e-6)) << "machine " << mi << " move " << i;
      tightest = std::max(tightest, reach / whole);
      const double framed_bound = framed.motion_bound_mm(a, b, tool);
      EXPECT_LE(sampled_reach(framed, a, bb, tool), framed_bound * (1.0 + 1e-6)) << "machine " << mi << " move " << i;
      EXPECT_LE(sampled_reach(framed, a, bb, tool, true), framed_bound * (1.0 + 1e-6))
          << "machine " << mi << " move " << i << ", machine frame";
      // A part of the move, bounded from its own ends.
      const double t0 = 0.8 * u(rng), t1 = t0 + 0.2 * u(rng) + 1e-3;
      AxisConfig p0, p1;
      for (auto [t, q] : {std::pair{t0, &p0}, std::pair{t1, &p1}}) {
        q->linear_mm = a.linear_mm + t * (bb.linear_mm - a.linear_mm);
        for (std::size_t j = 0; j < 2; ++j) q->rotary_rad[j] = a.rotary_rad[j] + t * (bb.rotary_rad[j] - a.rotary_rad[j]);
      }
      EXPECT_LE(sampled_reach(model, p0, p1, tool), model.motion_bound_mm(p0, p1, tool) * (1.0 + 1e-6))
          << "machine " << mi << " part of move " << i;
      // Each carriage part alone, by its own reach: the printing nozzle's bound is the tighter one
      // whenever the move turns.
      for (std::size_t p = 0; p < model.head_parts(tool).size(); ++p) {
        const double own = model.motion_bound_mm(a, b, tool, p);
        EXPECT_LE(sampled_reach(model, a, bb, tool, false, p), own * (1.0 + 1e-6))
            << "machine " << mi << " move " << i << ", carriage part " << p;
        EXPECT_LE(own, whole * (1.0 + 1e-12)) << "machine " << mi << " move " << i << ", carriage part " << p;
      }
      EXPECT_LT(model.motion_bound_mm(a, b, tool, 0), whole) << "machine " << mi << " move " << i;
    }
    EXPECT_GT(tightest, 0.2) << "machine " << mi << ": the bound is far looser than the motion";
  }
}

TEST(CollisionSweep, BisectionLeavesCoverTheMoveAtTheInflationsSpacing) {
  const Scene s;
  std::mt19937_64 rng(5);
  const auto wps = s.waypoints();
  for (int i = 0; i < 20; ++i) {
    const AxisConfig a = random_pose(s, *wps[rng() % wps.size()], rng, 70);
    const AxisConfig b = random_pose(s, *wps[rng() % wps.size()], rng, 70);
    const std::vector<AxisConfig> leaves = s.collision->substeps(a, b, 0);
    const double bound = s.collision->motion_bound_mm(a, b, 0);
    const double steps = bound / (2.0 * s.collision->settings().sweep_inflation_mm);
    if (steps > s.collision->settings().max_substeps) {
      EXPECT_TRUE(leaves.empty());
      continue;
    }
    ASSERT_FALSE(leaves.empty());
    EXPECT_LE(double(leaves.size()), 2.0 * std::max(1.0, std::ceil(steps)));
    // Every sampled pose of the move is within the inflation of some leaf pose, head point by point.
    const AxisConfig bb = s.collision->unwrap_to(a, b);
    for (int k = 0; k <= 50; ++k) {
      const double t = k / 50.0;
      AxisConfig q;
      q.linear_mm = a.linear_mm + t * (bb.linear_mm - a.linear_mm);
      for (std::size_t j = 0; j < 2; ++j) q.rotary_rad[j] = a.rotary_rad[j] + t * (bb.rotary_rad[j] - a.rotary_rad[j]);
      const Eigen::Isometry3d at = s.collision->head_to_part(q, 0);
      double nearest = 1e300;
      for (const AxisConfig& l : leaves) {
        const Eigen::Isometry3d lt = s.collision->head_to_part(l, 0);
        double worst = 0.0;
        for (const Vec3& v : s.collision->head().hull.vertices) worst = std::max(worst, (at * v - lt * v).norm());
        nearest = std::min(nearest, worst);
      }
      EXPECT_LE(nearest, s.collision->settings().sweep_inflation_mm * (1.0 + 1e-9)) << "move " << i << " t " << t;
    }
  }
}

TEST(CollisionCheckers, AModelGrownLayerByLayerAnswersAsTheWholeOne) {
  // The G-code input grows its model and the checker's scenes one unit at a time.
  const Scene s;
  CollisionModel grown(s.profile, make_reference_carriage_mesh(), make_platform_mesh({}), PrintJob{});
  FastCollisionChecker grown_fast(grown);
  const FastCollisionChecker whole_fast(*s.collision);
  std::mt19937_64 rng(99);
  std::size_t asked = 0, colliding = 0;
  for (const Layer& layer : s.model.job.layers) {
    grown.append_layer(layer);
    grown_fast.add_layers();
    const FastCollisionChecker sibling = grown_fast.sibling();  // sees the new layer too
    std::vector<const Waypoint*> wps;
    for (const Toolpath& path : layer.toolpaths)
      for (const Waypoint& w : path.waypoints) wps.push_back(&w);
    for (int i = 0; i < 40; ++i) {
      const std::size_t k = std::size_t(rng() % (wps.size() - 1));
      const CandidatePose pose{wps[k], random_pose(s, *wps[k], rng, 75), 0};
      const CandidatePose to{wps[k + 1], random_pose(s, *wps[k + 1], rng, 75), 0};
      const bool free = whole_fast.is_valid(pose);
      EXPECT_EQ(grown_fast.is_valid(pose), free) << "waypoint " << wps[k]->id;
      EXPECT_EQ(sibling.is_valid(pose), free) << "waypoint " << wps[k]->id;
      EXPECT_EQ(grown_fast.check_motion(pose, to), whole_fast.check_motion(pose, to)) << "waypoint " << wps[k]->id;
      ++asked, colliding += free ? 0 : 1;
    }
  }
  EXPECT_EQ(grown.beads().size(), s.collision->beads().size());
  EXPECT_GT(colliding, asked / 10);
  EXPECT_LT(colliding, asked - asked / 10);
  // A layer whose ids do not run on from the model's is refused.
  EXPECT_THROW(grown.append_layer(s.model.job.layers.front()), std::invalid_argument);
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
              st.pose_checks, st.decided_free_early, st.decided_colliding_early, st.passed_to_fcl,
              st.confirmed_colliding_by_fcl, st.rays_cast);
}

}  // namespace
}  // namespace maam
