#include "report/pose_check_report.hpp"

#include "maam/gcode/line_interpolation.hpp"
#include "maam/report/pose_check.hpp"

namespace maam {

nlohmann::ordered_json pose_check_json(const PoseCheck& c) {
  constexpr double kLimitUm = 2.0, kLimitDeg = 0.01;  // what a written pose may be off by
  const double position_um = c.max_position_error_mm * 1000.0;
  return {
      {"note", "the written G-code re-read with this machine's FK, against every planned waypoint"},
      {"waypoints", c.waypoints},
      {"matched", c.matched},
      {"max_position_error_um", position_um},
      {"max_orientation_error_deg", c.max_orientation_error_deg},
      {"limits", {{"position_um", kLimitUm}, {"orientation_deg", kLimitDeg}}},
      {"on_joined_lines", {{"note", "waypoints inside a line the writer joined (LinuxCNC): their distance to it"},
                           {"waypoints", c.on_joined_lines},
                           {"max_position_error_um", c.max_joined_position_error_mm * 1000.0},
                           {"max_orientation_error_deg", c.max_joined_orientation_error_deg},
                           {"limits", {{"position_um", kJoinedLineToleranceMm * 1000.0},
                                       {"orientation_deg", kJoinedLineToleranceDeg}}}}},
      {"within_limits", c.matched + c.on_joined_lines == c.waypoints && position_um <= kLimitUm &&
                            c.max_orientation_error_deg <= kLimitDeg}};
}

}  // namespace maam
