#include "maam/machine/feed.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "test_machines.hpp"

namespace maam {
namespace {

using test::reference_machine;

AxisConfig config(double x, double y, double z, double b_deg, double c_deg) {
  AxisConfig q;
  q.linear_mm = Vec3(x, y, z);
  q.rotary_rad = {deg_to_rad(b_deg), deg_to_rad(c_deg)};
  return q;
}

constexpr Dialect kAllDialects[] = {Dialect::rs274, Dialect::inverse_time, Dialect::rrf_combined,
                                    Dialect::marlin, Dialect::tcp};

TEST(Feed, SegmentTimeIsTipTimeOrSlowestAxis) {
  const MachineProfile m = reference_machine(Dialect::rs274);
  // 10 mm at 20 mm/s: 0.5 s; the axes need far less.
  EXPECT_DOUBLE_EQ(segment_time_s(config(0, 0, 0, 0, 0), config(10, 0, 0, 0, 1), 10.0, 20.0, m), 0.5);
  // C turns 100 deg at 50 deg/s: 2 s, although the tip moves 1 mm only.
  EXPECT_DOUBLE_EQ(segment_time_s(config(0, 0, 0, 0, 0), config(1, 0, 0, 0, 100), 1.0, 20.0, m), 2.0);
  // Y at 100 mm/s is slower than X at 133.33 mm/s.
  EXPECT_DOUBLE_EQ(axis_limited_time_s(config(0, 0, 0, 0, 0), config(50, 50, 0, 0, 0), m), 0.5);
}

TEST(Feed, Rs274FeedIsLinearLengthOrRotaryDegrees) {
  const MachineProfile m = reference_machine(Dialect::rs274);
  // 3-4-5 mm in 0.25 s: 20 mm/s = 1200 mm/min; the rotaries move along but do not count.
  EXPECT_NEAR(feed_word(config(0, 0, 0, 0, 0), config(3, 4, 0, 2, 2), 99.0, 0.25, m), 1200.0, 1e-9);
  // Rotary-only: sqrt(3^2 + 4^2) = 5 deg in 0.5 s = 600 deg/min.
  EXPECT_NEAR(feed_word(config(1, 1, 1, 0, 0), config(1, 1, 1, 3, 4), 99.0, 0.5, m), 600.0, 1e-9);
  const MachineProfile marlin = reference_machine(Dialect::marlin);
  EXPECT_NEAR(feed_word(config(0, 0, 0, 0, 0), config(3, 4, 0, 2, 2), 99.0, 0.25, marlin), 1200.0, 1e-9);
}

TEST(Feed, InverseTimeFeedIsMovesPerMinute) {
  const MachineProfile m = reference_machine(Dialect::inverse_time);
  EXPECT_NEAR(feed_word(config(0, 0, 0, 0, 0), config(3, 4, 0, 2, 2), 1.0, 0.25, m), 240.0, 1e-9);
  EXPECT_NEAR(feed_word(config(0, 0, 0, 0, 0), config(0, 0, 0, 0, 90), 0.0, 2.0, m), 30.0, 1e-9);
}

TEST(Feed, RrfCombinedCountsDegreesAsMillimetres) {
  const MachineProfile m = reference_machine(Dialect::rrf_combined);
  // X 3 mm and B 4 deg: a 5-unit move; in 0.5 s that is 600 per minute.
  EXPECT_NEAR(feed_word(config(0, 0, 0, 0, 0), config(3, 0, 0, 4, 0), 1.0, 0.5, m), 600.0, 1e-9);
}

TEST(Feed, TcpFeedIsTipPathLength) {
  const MachineProfile m = reference_machine(Dialect::tcp);
  EXPECT_NEAR(feed_word(config(0, 0, 0, 0, 0), config(30, 0, 0, 10, 0), 2.0, 0.1, m), 1200.0, 1e-9);
  // The tip stays put while the head turns: degrees per minute.
  EXPECT_NEAR(feed_word(config(0, 0, 0, 0, 0), config(0, 0, 0, 6, 8), 0.0, 1.0, m), 600.0, 1e-9);
}

TEST(Feed, ZeroMovesAndZeroTimesStayFinite) {
  for (Dialect d : kAllDialects) {
    const MachineProfile m = reference_machine(d);
    const AxisConfig q = config(1, 2, 3, 4, 5);
    EXPECT_EQ(segment_time_s(q, q, 0.0, 20.0, m), 0.0);
    EXPECT_EQ(feed_word(q, q, 0.0, 0.0, m), 0.0);
    EXPECT_EQ(firmware_time_s(q, q, 0.0, 0.0, m), 0.0);
    EXPECT_EQ(firmware_time_s(q, q, 0.0, 1200.0, m), 0.0);
    // A move with no feed is one firmwares refuse: infinite, not NaN.
    const double t = firmware_time_s(q, config(2, 2, 3, 4, 5), 1.0, 0.0, m);
    EXPECT_TRUE(std::isinf(t)) << int(d);
  }
}

TEST(Feed, FirmwareTimeInvertsFeedWordOnRandomMoves) {
  std::mt19937_64 rng(20240611);
  std::uniform_real_distribution<double> lin(-60.0, 60.0);
  std::uniform_real_distribution<double> rot(-120.0, 120.0);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  for (Dialect d : kAllDialects) {
    const MachineProfile m = reference_machine(d);
    for (int i = 0; i < 20000; ++i) {
      AxisConfig a = config(lin(rng), lin(rng), lin(rng), rot(rng), rot(rng));
      AxisConfig b = a;
      const double kind = unit(rng);
      // Small steps like printing, large ones like travels, and moves of one side only.
      const double scale = unit(rng) < 0.5 ? 0.01 : 1.0;
      if (kind > 0.2) b.linear_mm += scale * Vec3(lin(rng), lin(rng), lin(rng));
      if (kind < 0.8) {
        b.rotary_rad[0] += scale * deg_to_rad(rot(rng));
        b.rotary_rad[1] += scale * deg_to_rad(rot(rng));
      }
      const double tip_mm = (b.linear_mm - a.linear_mm).norm() * (0.5 + unit(rng));
      const double speed = 1.0 + 40.0 * unit(rng);
      const double t = segment_time_s(a, b, tip_mm, speed, m);
      ASSERT_GT(t, 0.0);
      const double f = feed_word(a, b, tip_mm, t, m);
      ASSERT_GT(f, 0.0);
      ASSERT_NEAR(firmware_time_s(a, b, tip_mm, f, m), t, 1e-12 * t) << int(d) << " move " << i;
    }
  }
}

TEST(Feed, FirmwareNeverBeatsTheAxisLimits) {
  const MachineProfile m = reference_machine(Dialect::rs274);
  // F asks for 1 s, but C needs 3 s for 150 deg.
  const AxisConfig a = config(0, 0, 0, 0, 0);
  const AxisConfig b = config(10, 0, 0, 0, 150);
  EXPECT_NEAR(firmware_time_s(a, b, 10.0, 600.0, m), 3.0, 1e-12);
}

}  // namespace
}  // namespace maam
