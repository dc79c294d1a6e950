// The bead model: an obround cross-section of the waypoints' width and thickness whose top runs
// through the nozzle tips, and its exact distance and intersection tests against sampled beads.
#include <gtest/gtest.h>

#include <random>

#include "maam/collision/bead.hpp"
#include "maam/collision/collision_geometry.hpp"
#include "maam/collision/collision_model.hpp"

namespace maam {
namespace {

Waypoint waypoint(const Vec3& p, const Vec3& n, double thickness, double width) {
  Waypoint w;
  w.position_mm = p;
  w.orientation = n;
  w.thickness_mm = thickness;
  w.width_mm = width;
  return w;
}

//! Points of the bead: the rectangle's grid, each moved by a sampled offset within the rounding.
std::vector<Vec3> sample(const Bead& b, int n) {
  std::vector<Vec3> out;
  const Vec3 d = b.b_mm - b.a_mm;
  Vec3 m = d.cross(b.span_mm);
  if (m.squaredNorm() <= 0.0) m = d.unitOrthogonal();
  m.normalize();
  const Vec3 u = d.normalized();
  const Vec3 v = m.cross(u);
  for (int i = 0; i <= n; ++i)
    for (int j = 0; j <= n; ++j) {
      const Vec3 c = b.a_mm + d * (double(i) / n) + b.span_mm * (2.0 * double(j) / n - 1.0);
      for (int k = 0; k < 12; ++k) {
        const double phi = 2.0 * kPi * k / 12;
        for (const Vec3& dir : {Vec3(std::cos(phi) * m + std::sin(phi) * v), Vec3(std::cos(phi) * m + std::sin(phi) * u)})
          out.push_back(c + dir * b.rounding_mm);
      }
      out.push_back(c);
    }
  return out;
}

//! A box with a roof apex: the polytope the sampled-bead tests are measured against.
ConvexPolytope roofed_box() {
  std::vector<Vec3> pts;
  for (int i = 0; i < 8; ++i) pts.emplace_back(i & 1 ? 1.0 : -1.0, i & 2 ? 0.6 : -0.6, i & 4 ? 0.8 : -0.8);
  pts.emplace_back(0.0, 0.0, 1.4);
  return convex_hull(pts);
}

//! A random bead starting within `spread` of the origin on each axis, up to `length` per axis long,
//! of random thickness and a mostly upward nozzle axis.
Bead random_bead(std::mt19937_64& rng, double spread, double length) {
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  const Vec3 p(spread * u(rng), spread * u(rng), spread * u(rng));
  const Vec3 q = p + Vec3(u(rng), u(rng), u(rng)) * length;
  const Vec3 n = Vec3(u(rng), u(rng), u(rng) + 1.5).normalized();
  return make_bead(waypoint(p, n, 0.05 + 0.6 * (u(rng) + 1.0), 0.7), waypoint(q, n, 0.05 + 0.6 * (u(rng) + 1.0), 0.7));
}

TEST(Bead, WideBeadTopRunsThroughTheTipsAndSpansItsWidthAndThickness) {
  const Bead b = make_bead(waypoint({0, 0, 1.0}, {0, 0, 1}, 0.3, 0.8), waypoint({10, 0, 1.0}, {0, 0, 1}, 0.3, 0.8));
  EXPECT_NEAR(b.rounding_mm, 0.15, 1e-12);
  EXPECT_NEAR(b.span_mm.norm(), 0.25, 1e-12);
  EXPECT_NEAR(std::abs(b.span_mm.y()), 0.25, 1e-12);  // across the path
  // Highest point on the tips, lowest one thickness down, half the width to each side.
  EXPECT_NEAR(bead_distance(b, {5, 0, 1.0}), 0.0, 1e-12);
  EXPECT_NEAR(bead_distance(b, {5, 0, 0.7}), 0.0, 1e-12);
  EXPECT_NEAR(bead_distance(b, {5, 0.4, 0.85}), 0.0, 1e-12);
  EXPECT_NEAR(bead_distance(b, {5, 0, 1.5}), 0.5, 1e-12);
  EXPECT_LT(bead_distance(b, {5, 0, 0.85}), -0.149);
  // The ends reach a half span past the waypoints so a turn's outer corner is covered.
  EXPECT_NEAR(bead_distance(b, {10.25, 0, 0.85}), -0.15, 1e-12);
  Vec3 lo, hi;
  bead_bounds(b, lo, hi);
  EXPECT_NEAR(hi.z(), 1.0, 1e-12);
  EXPECT_NEAR(lo.z(), 0.7, 1e-12);
  EXPECT_NEAR(hi.y(), 0.4, 1e-12);
}

TEST(Bead, ThickBeadSpansAlongTheNozzleAxisAndAThinEndKeepsItBelowItsTip) {
  const Bead thick = make_bead(waypoint({0, 0, 0}, {0, 0, 1}, 1.5, 0.7), waypoint({1, 0, 0}, {0, 0, 1}, 1.5, 0.7));
  EXPECT_NEAR(thick.rounding_mm, 0.35, 1e-12);
  EXPECT_NEAR(std::abs(thick.span_mm.z()), 0.4, 1e-12);
  EXPECT_NEAR(bead_distance(thick, {0.5, 0, 0}), 0.0, 1e-12);
  EXPECT_NEAR(bead_distance(thick, {0.5, 0, -1.5}), 0.0, 1e-12);
  EXPECT_NEAR(bead_distance(thick, {0.5, 0.35, -0.75}), 0.0, 1e-12);
  // One end thin: the top still runs through both tips.
  const Bead mixed = make_bead(waypoint({0, 0, 0}, {0, 0, 1}, 1.5, 0.7), waypoint({1, 0, 0}, {0, 0, 1}, 0.1, 0.7));
  Vec3 lo, hi;
  bead_bounds(mixed, lo, hi);
  EXPECT_NEAR(hi.z(), 0.0, 1e-12);
}

TEST(Bead, DistanceAndIntersectionAgreeWithSampledBeads) {
  std::mt19937_64 rng(7);
  const ConvexPolytope poly = roofed_box();
  int hits = 0, misses = 0;
  for (int c = 0; c < 300; ++c) {
    const Bead b = random_bead(rng, 1.6, 1.5);
    const std::vector<Vec3> points = sample(b, 8);
    double nearest = 1e9;
    for (const Vec3& x : points) {
      nearest = std::min(nearest, signed_distance(poly, x));
      ASSERT_LE(bead_distance(b, x), 1e-9);  // every sample lies in the bead
    }
    const bool meets = bead_intersects(poly, b);
    if (nearest < 0.0) {
      EXPECT_TRUE(meets) << "case " << c;  // a sampled point inside: they meet
    }
    if (meets) {
      EXPECT_LT(nearest, 0.25) << "case " << c;  // and a meeting lies within the sample spacing
    }
    (meets ? hits : misses)++;
  }
  EXPECT_GT(hits, 30);
  EXPECT_GT(misses, 30);
}

// A nozzle tilted over a layer: no face plane of the cone clears the flat bead under its tip,
// the layer's own normal does; grown past the gap, nothing separates them.
TEST(Bead, ItsOwnNormalSeparatesATiltedNozzleNoFacePlaneClears) {
  const Eigen::Matrix3d tilt = Eigen::AngleAxisd(deg_to_rad(40), Vec3::UnitX()).toRotationMatrix();
  std::vector<Vec3> pts;
  for (int k = 0; k < 24; ++k) {
    const double phi = 2.0 * kPi * k / 24;
    pts.push_back(tilt * Vec3(0.3 * std::cos(phi), 0.3 * std::sin(phi), 0.0));
    pts.push_back(tilt * Vec3(3.0 * std::cos(phi), 3.0 * std::sin(phi), 5.0));
  }
  double lowest = 1e9;
  for (const Vec3& p : pts) lowest = std::min(lowest, p.z());
  for (Vec3& p : pts) p.z() += 0.05 - lowest;  // 0.05 mm above the bead's top
  const ConvexPolytope cone = convex_hull(pts);
  // Wide enough that the tilted tip face does not clear its far side either.
  const Bead b = make_bead(waypoint({-5, 0, 0}, {0, 0, 1}, 0.4, 2.0), waypoint({5, 0, 0}, {0, 0, 1}, 0.4, 2.0));
  EXPECT_FALSE(beyond_a_face(cone, b));
  EXPECT_TRUE(beyond_its_faces(cone, b));
  EXPECT_FALSE(bead_intersects(cone, b));
  EXPECT_FALSE(beyond_its_faces(cone, b, 0.06));
}

// Whenever the bead's directions separate it from the polytope grown by g, every point of the
// bead lies farther than g from the polytope.
TEST(Bead, ItsOwnDirectionsSeparateOnlyWhatIsApart) {
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> u(0.0, 0.4);
  const ConvexPolytope poly = roofed_box();
  int separated = 0, not_by_a_face = 0;
  for (int c = 0; c < 2000; ++c) {
    const Bead b = random_bead(rng, 2.5, 2.0);
    const double grow = u(rng);
    if (!beyond_its_faces(poly, b, grow)) continue;
    ++separated;
    not_by_a_face += !beyond_a_face(poly, b, grow);
    for (const Vec3& x : sample(b, 8)) ASSERT_GT(signed_distance(poly, x), grow - 1e-9) << "case " << c;
  }
  EXPECT_GT(separated, 200);
  EXPECT_GT(not_by_a_face, 20) << "it proves what the face planes do not";
}

}  // namespace
}  // namespace maam
