#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <vector>

#include "maam/plan/singular_axis_rate.hpp"
#include "test_machines.hpp"

namespace maam {
namespace {

using test::reference_chain;

//! The normals of a sphere of radius `r` around (0, 0, -r), seen at the tip positions: vertical at
//! the origin, tilting by about rho / r away from it.
Vec3 cap_normal(const Vec3& p, double r) { return Vec3(p.x(), p.y(), r).normalized(); }

struct Pass {
  std::vector<Vec3> tips, normals;
};

//! A raster line along x at `y`, from -15 to 15 mm (or back), every 0.5 mm, on a cap of radius 40.
void add_pass(Pass& pass, double y, bool backwards) {
  for (int i = 0; i <= 60; ++i) {
    const double x = backwards ? 15.0 - 0.5 * i : -15.0 + 0.5 * i;
    pass.tips.emplace_back(x, y, 0.0);
    pass.normals.push_back(cap_normal(pass.tips.back(), 40.0));
  }
}

double angle(const Vec3& a, const Vec3& b) { return std::acos(std::clamp(a.normalized().dot(b.normalized()), -1.0, 1.0)); }

//! The largest turn of the singular axis per mm over segments [first, last).
double max_rate(const std::vector<double>& c, const std::vector<Vec3>& tips, std::size_t first, std::size_t last) {
  double worst = 0.0;
  for (std::size_t i = first; i + 1 <= last && i + 1 < c.size(); ++i)
    worst = std::max(worst, std::abs(c[i + 1] - c[i]) / (tips[i + 1] - tips[i]).norm());
  return worst;
}

//! The singular axis along the path as given, on one branch, unwrapped.
std::vector<double> given_singular(const std::vector<Vec3>& normals) {
  const KinematicChain chain = reference_chain();
  std::vector<double> c;
  for (const Vec3& n : normals) {
    const double previous = c.empty() ? 0.0 : c.back();
    const OrientationSolutions s = chain.inverse_orientation(n, previous);
    double best = 0.0, cost = 1e9;
    for (int k = 0; k < s.count; ++k) {
      const double v = unwrap_near(s.rotary_rad[std::size_t(k)][1], previous);
      if (std::abs(v - previous) < cost) {
        cost = std::abs(v - previous);
        best = v;
      }
    }
    c.push_back(best);
  }
  return c;
}

SingularAxisRateSettings settings(double deg_per_mm, double tolerance_deg) {
  SingularAxisRateSettings s;
  s.max_rad_per_mm = deg_to_rad(deg_per_mm);
  s.tolerance_rad = deg_to_rad(tolerance_deg);
  return s;
}

//! A raster at 5 mm from the pole, shaped with `s`: its orientations and singular axis values.
struct Shaped {
  Pass pass;
  std::vector<Vec3> n;
  std::vector<double> c;
};
Shaped shaped_pass(const SingularAxisRateSettings& s) {
  Shaped out;
  add_pass(out.pass, 5.0, false);
  out.n = out.pass.normals;
  out.c.resize(out.n.size());
  shape_singular_axis_rate(out.n, out.pass.tips, reference_chain(), s, 0.0, out.c);
  return out;
}

TEST(SingularAxisRate, OffLeavesEveryOrientation) {
  Pass pass;
  add_pass(pass, 5.0, false);
  std::vector<Vec3> n = pass.normals;
  std::vector<double> c(n.size(), 7.0);
  EXPECT_EQ(shape_singular_axis_rate(n, pass.tips, reference_chain(), settings(0.0, 10.0), 0.0, c), 0u);
  EXPECT_EQ(shape_singular_axis_rate(n, pass.tips, reference_chain(), settings(2.0, 0.0), 0.0, c), 0u);
  for (std::size_t i = 0; i < n.size(); ++i) EXPECT_EQ(n[i], pass.normals[i]);
  EXPECT_EQ(c.front(), 7.0);
}

TEST(SingularAxisRate, SpreadsTheTurnPastThePoleWithinTheTolerance) {
  // 7 deg from the pole at closest, C turns 11 deg per mm there.
  Pass pass;
  add_pass(pass, 5.0, false);
  const KinematicChain chain = reference_chain();
  std::vector<Vec3> n = pass.normals;
  std::vector<double> c(n.size());
  const std::size_t changed = shape_singular_axis_rate(n, pass.tips, chain, settings(2.0, 15.0), 0.0, c);
  EXPECT_GT(changed, 10u);
  for (std::size_t i = 0; i < n.size(); ++i) {
    EXPECT_LE(angle(n[i], pass.normals[i]), deg_to_rad(15.0) + 1e-9) << i;
    // Turned about the singular direction only: no nozzle comes nearer the pole or leaves it.
    EXPECT_NEAR(chain.singular_angle(n[i]), chain.singular_angle(pass.normals[i]), 1e-9) << i;
    // The values handed on are those of the new orientation.
    const OrientationSolutions s = chain.inverse_orientation(n[i], c[i]);
    double nearest = 1e9;
    for (int k = 0; k < s.count; ++k)
      nearest = std::min(nearest, (chain.orientation({s.rotary_rad[std::size_t(k)][0], c[i]}) - n[i]).norm());
    EXPECT_LT(nearest, 1e-9) << i;
  }
  const double before = max_rate(given_singular(pass.normals), pass.tips, 0, n.size());
  const double after = max_rate(c, pass.tips, 0, n.size());
  EXPECT_GT(rad_to_deg(before), 10.0);
  EXPECT_LT(after, before / 2.0);
}

TEST(SingularAxisRate, KeepsTheRateWhereTheToleranceAllows) {
  const Shaped r = shaped_pass(settings(6.0, 30.0));
  EXPECT_LE(max_rate(r.c, r.pass.tips, 0, r.n.size()), deg_to_rad(6.0) * (1.0 + 1e-9));
}

TEST(SingularAxisRate, AccelerationBoundCountsShortSegmentsTighter) {
  // Per segment at most min(rate L, k L^2): on 0.5 mm segments k = 2 deg/mm^2 allows 0.5 deg,
  // half of what the rate alone would.
  SingularAxisRateSettings s = settings(2.0, 45.0);
  s.max_rad_per_mm2 = deg_to_rad(2.0);
  const Shaped bounded = shaped_pass(s);
  const Shaped rate_only = shaped_pass(settings(2.0, 45.0));
  const std::size_t n = bounded.n.size();
  EXPECT_LT(max_rate(bounded.c, bounded.pass.tips, 0, n), 0.75 * max_rate(rate_only.c, rate_only.pass.tips, 0, n));
}

TEST(SingularAxisRate, WhereTheToleranceCannotKeepTheRateItStillHolds) {
  const Shaped r = shaped_pass(settings(0.5, 2.0));
  const std::size_t n = r.n.size();
  for (std::size_t i = 0; i < n; ++i) EXPECT_LE(angle(r.n[i], r.pass.normals[i]), deg_to_rad(2.0) + 1e-9) << i;
  const double before = max_rate(given_singular(r.pass.normals), r.pass.tips, 0, n);
  const double after = max_rate(r.c, r.pass.tips, 0, n);
  EXPECT_GT(after, deg_to_rad(0.5));  // not reachable with 2 deg
  EXPECT_LT(after, before);           // but spread as far as they allow
}

TEST(SingularAxisRate, EachPassOfAZigzagGetsItsOwnRate) {
  // A hard pass near the pole, then (after the zigzag's turn) an easier one further out: the
  // second is shaped as if it were alone, not held back to the first one's excess.
  Pass zigzag;
  add_pass(zigzag, 4.0, false);
  const std::size_t turn = zigzag.tips.size() - 1;
  add_pass(zigzag, 9.0, true);
  zigzag.tips.erase(zigzag.tips.begin() + std::ptrdiff_t(turn) + 1);  // the passes share no point:
  zigzag.normals.erase(zigzag.normals.begin() + std::ptrdiff_t(turn) + 1);  // keep the turn once
  std::vector<Vec3> n = zigzag.normals;
  std::vector<double> c(n.size());
  shape_singular_axis_rate(n, zigzag.tips, reference_chain(), settings(1.0, 10.0), 0.0, c);
  const double first = max_rate(c, zigzag.tips, 0, turn);
  const double second = max_rate(c, zigzag.tips, turn + 1, n.size());

  Pass alone;
  add_pass(alone, 9.0, true);
  std::vector<Vec3> m = alone.normals;
  m.erase(m.begin());
  alone.tips.erase(alone.tips.begin());
  std::vector<double> c_alone(m.size());
  shape_singular_axis_rate(m, alone.tips, reference_chain(), settings(1.0, 10.0), 0.0, c_alone);
  const double second_alone = max_rate(c_alone, alone.tips, 0, m.size());
  EXPECT_GT(first, 1.2 * second);
  EXPECT_LT(second, 1.15 * second_alone);
}

}  // namespace
}  // namespace maam
