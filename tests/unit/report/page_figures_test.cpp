// The HTML report's figures: a plot of a million segments stays light and still shows the one
// outside the band.
#include "report/page_figures.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <regex>
#include <string>

namespace maam {
namespace {

TEST(TipSpeedFigure, DrawsTheOneOutOfBandSegmentAmongAMillion) {
  constexpr std::size_t n = 1'000'000, slow = 123'457;
  StrategySeries s;
  s.id = "planned";
  s.tip_speed_mm_s.assign(n, 20.0);
  s.sides.assign(n, BandSide::inside);
  s.tip_speed_mm_s[slow] = 0.999;
  s.sides[slow] = BandSide::below;
  const std::string svg = tip_speed_svg({&s}, {1.0, 25.0});
  EXPECT_NE(svg.find("data-below=\"1\" data-above=\"0\""), std::string::npos);
  // One mark under the plot, where the segment is along the print.
  const std::regex mark("<path class=\"out-of-band\" d=\"M([0-9.]+) [0-9.]+h([0-9.]+)[^\"]*\"");
  std::smatch m;
  ASSERT_TRUE(std::regex_search(svg, m, mark)) << "no out-of-band mark";
  EXPECT_EQ(std::count(m[0].first, m[0].second, 'M'), 1);
  const double x = std::stod(m[1].str()), width = std::stod(m[2].str());
  EXPECT_GE(width, 1.5);
  const double left = 64.0, plot_w = 960.0 - 64.0 - 16.0;  // the figure's plot area
  EXPECT_NEAR(x, left + plot_w * double(slow) / double(n), 1.5);
  EXPECT_LT(svg.size(), 200'000u) << "a million segments must not make the figure heavy";
}

}  // namespace
}  // namespace maam
