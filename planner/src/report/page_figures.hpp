// The HTML report's figures as inline SVG: pure geometry of what they are given. Counts and
// labels with numbers are the page's (plan_page.cpp), so every number shown comes from the report.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "maam/gcode/gcode_executor.hpp"
#include "maam/report/column_envelope.hpp"

namespace maam {

//! One strategy's extruding segments as the re-reader saw them, in print order.
struct StrategySeries {
  std::string id;                          //!< "planned" or "baseline": element ids and classes
  const char* colour = "#1f5fbf";
  std::vector<double> tip_speed_mm_s;
  std::vector<BandSide> sides;             //!< the re-reader's band verdict per segment
  std::vector<std::array<double, 2>> rotary_deg;  //!< machine rotary axes at each segment's end
};

//! What the plan did, per segment of the planned series.
struct SegmentMarks {
  enum Singular : std::uint8_t { none = 0, run = 1, flip = 2 };
  std::vector<std::uint8_t> singular;      //!< per segment, empty: not known
  std::vector<std::size_t> breaks_after;   //!< segments after which the print stops and resumes
  std::vector<std::size_t> variants;       //!< segments ending at a waypoint that needed variants
  std::vector<std::size_t> unavoidable;    //!< segments ending at an unavoidable collision
};

struct TipSpeedBand {
  double min_mm_s = 1.0;
  double max_mm_s = 25.0;
};

//! Colours the page's legends share with the figures.
inline constexpr const char* kBandFill = "#d5ecd4";
inline constexpr const char* kSingularFill = "#fff0a8";
inline constexpr const char* kFlipFill = "#e8892b";
inline constexpr const char* kBreakColour = "#c0392b";
inline constexpr std::array<const char*, 10> kTiltColours = {"#440154", "#482878", "#3e4989", "#31688e", "#26828e",
                                                             "#1f9e89", "#35b779", "#6ece58", "#b5de2b", "#fde725"};
//! Nozzle tilt from the part's +Z [deg]: bin k of kTiltColours holds [edge k, edge k+1), the last
//! everything from its edge on. Fine near vertical, where the singular cone lies.
inline constexpr std::array<double, 10> kTiltEdgesDeg = {0, 3, 6, 10, 15, 20, 30, 45, 60, 90};

//! Tip speed per segment along the print, log scale, the band shaded; per pixel column the
//! envelope of each series, and under the plot a mark for every column holding a segment outside
//! the band. Each series' group carries data-below / data-above: the segments it shows outside.
std::string tip_speed_svg(const std::vector<const StrategySeries*>& series, TipSpeedBand band,
                          int width_px = 960);

//! The two rotary axes along the print, one panel each: singular runs shaded per pixel column by
//! their share of its segments, flips in a strip along each panel's top, breaks as lines; the
//! planned series solid, the comparison thin behind it (clipped when it winds far wider).
std::string rotary_axes_svg(const std::array<char, 2>& letters, const StrategySeries& planned,
                            const StrategySeries* baseline, const SegmentMarks& marks, int width_px = 960);

//! Histogram of tip speeds (log bins, log counts) for each series, the band shaded.
std::string speed_histogram_svg(const std::vector<const StrategySeries*>& series, TipSpeedBand band,
                                int width_px = 960);

//! Top (XY) and front (XZ) views of the printed segments, part frame, coloured by nozzle tilt,
//! with the marks and the places of waypoints not printed. Lines and marks are decimated per
//! pixel: a short segment whose pixels are drawn in its colour already is left out.
std::string toolpath_views_svg(const std::vector<ExecutedSegment>& segments, const SegmentMarks& marks,
                               const std::vector<Vec3>& not_printed_mm, int width_px = 960);

}  // namespace maam
