// The plots' per-pixel decimation: exact envelopes, every sample in one column, and a single
// segment outside the band among a million still counted in its column.
#include "maam/report/column_envelope.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <string>
#include <vector>

namespace maam {
namespace {

TEST(ColumnEnvelope, RampIsExactPerColumn) {
  std::vector<double> ramp(1000);
  for (std::size_t i = 0; i < ramp.size(); ++i) ramp[i] = double(i);
  const auto cols = column_envelope(ramp, 100);
  ASSERT_EQ(cols.size(), 100u);
  for (std::size_t c = 0; c < cols.size(); ++c) {
    EXPECT_EQ(cols[c].first, 10 * c);
    EXPECT_EQ(cols[c].count, 10u);
    EXPECT_EQ(cols[c].min, double(10 * c));
    EXPECT_EQ(cols[c].max, double(10 * c + 9));
    EXPECT_EQ(cols[c].last, double(10 * c + 9));
  }
}

TEST(ColumnEnvelope, TriangleWaveHasItsKnownExtremes) {
  // Period 8 samples: 0 1 2 3 4 3 2 1. A column of 16 samples holds two periods: [0, 4].
  std::vector<double> wave(16 * 37);
  for (std::size_t i = 0; i < wave.size(); ++i) wave[i] = 4.0 - std::abs(double(i % 8) - 4.0);
  for (const EnvelopeColumn& c : column_envelope(wave, 37)) {
    EXPECT_EQ(c.count, 16u);
    EXPECT_EQ(c.min, 0.0);
    EXPECT_EQ(c.max, 4.0);
  }
}

TEST(ColumnEnvelope, EverySampleLandsInExactlyOneColumn) {
  for (const std::size_t n : {1u, 7u, 880u, 881u, 1003u, 294683u})
    for (const std::size_t columns : {1u, 3u, 880u, 5000u}) {
      std::vector<double> v(n);
      for (std::size_t i = 0; i < n; ++i) v[i] = std::sin(double(i) * 0.37);
      const auto cols = column_envelope(v, columns);
      ASSERT_EQ(cols.size(), std::min(n, columns));
      std::size_t next = 0;
      for (std::size_t c = 0; c < cols.size(); ++c) {
        EXPECT_EQ(cols[c].first, next);
        ASSERT_GE(cols[c].count, 1u);
        double lo = v[next], hi = v[next];
        for (std::size_t i = next; i < next + cols[c].count; ++i) {
          lo = std::min(lo, v[i]), hi = std::max(hi, v[i]);
          EXPECT_EQ(envelope_column(i, columns, n), c) << "n " << n << " columns " << columns << " sample " << i;
        }
        EXPECT_EQ(cols[c].min, lo);
        EXPECT_EQ(cols[c].max, hi);
        next += cols[c].count;
      }
      EXPECT_EQ(next, n);
    }
}

TEST(ColumnEnvelope, OneOutOfBandSegmentAmongAMillionIsKept) {
  constexpr std::size_t n = 1'000'000, slow = 654'321;
  std::vector<double> v(n, 20.0);
  std::vector<BandSide> sides(n, BandSide::inside);
  v[slow] = 0.999;  // just under a band starting at 1 mm/s: less than a pixel below it
  sides[slow] = BandSide::below;
  const auto cols = column_envelope(v, 880, sides);
  std::size_t flagged = 0;
  for (std::size_t c = 0; c < cols.size(); ++c) {
    if (cols[c].below == 0) continue;
    ++flagged;
    EXPECT_EQ(c, envelope_column(slow, 880, n));
    EXPECT_EQ(cols[c].min, 0.999);
  }
  EXPECT_EQ(flagged, 1u);
}

}  // namespace
}  // namespace maam
