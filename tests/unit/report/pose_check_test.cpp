// The report's pose check must catch a writer or profile mistake, not only pass on correct output.
#include "maam/gcode/line_interpolation.hpp"
#include "maam/report/pose_check.hpp"

#include <gtest/gtest.h>

#include <sstream>
#include <string>

#include "dome_plans.hpp"

namespace maam {
namespace {

using Written = test::WrittenPlan;

Written plan_dome(const std::string& machine) { return test::plan_and_write_dome(machine, 3); }

TEST(PoseCheck, WrittenPlanIsWithinLimitsOnEveryDialect) {
  for (const char* machine : {"reference_platform_bc", "trunnion_ac_linuxcnc", "rrf_table_c_head_a",
                              "marlin_head_ca_limited", "linuxcnc_tcp_trunnion_ac"}) {
    const Written w = plan_dome(machine);
    const PoseCheck c = check_written_poses(w.gcode, w.trajectory, w.profile);
    EXPECT_GT(c.waypoints, 1000u) << machine;
    // LinuxCNC: waypoints inside a joined line lie on it within its tolerances; the rest are reached.
    EXPECT_EQ(c.matched + c.on_joined_lines, c.waypoints) << machine << ": " << c.matched << " reached, "
                                                          << c.on_joined_lines << " on joined lines";
    EXPECT_EQ(c.on_joined_lines > 0, std::string(machine).find("linuxcnc") != std::string::npos) << machine;
    EXPECT_LT(c.max_position_error_mm, 0.002) << machine;
    EXPECT_LT(c.max_orientation_error_deg, 0.01) << machine;
    EXPECT_LE(c.max_joined_position_error_mm, kJoinedLineToleranceMm) << machine;
    EXPECT_LE(c.max_joined_orientation_error_deg, kJoinedLineToleranceDeg) << machine;
  }
}

TEST(PoseCheck, ShiftedWordIsFound) {
  Written w = plan_dome("head_cb_rs274");
  // Move the X word of one printing line 5 um: that waypoint must show the error.
  const std::size_t line = w.gcode.find("\nG1 X", w.gcode.size() / 2);
  ASSERT_NE(line, std::string::npos);
  const std::size_t x = line + 5;
  const std::size_t end = w.gcode.find(' ', x);
  const double value = std::stod(w.gcode.substr(x, end - x));
  std::ostringstream shifted;
  shifted.setf(std::ios::fixed);
  shifted.precision(4);
  shifted << value + 0.005;
  w.gcode.replace(x, end - x, shifted.str());
  const PoseCheck c = check_written_poses(w.gcode, w.trajectory, w.profile);
  EXPECT_NEAR(c.max_position_error_mm, 0.005, 0.0002);
}

TEST(PoseCheck, ProfileWithAnotherToolLengthDoesNotMatch) {
  const Written w = plan_dome("linuxcnc_table_c_head_b");
  MachineProfile other = w.profile;
  other.tools[0].offset_mm.z() += 0.01;  // a 10 um tool length error, on a tilting head
  const PoseCheck c = check_written_poses(w.gcode, w.trajectory, other);
  EXPECT_GT(c.max_position_error_mm, 0.002);
}

TEST(PoseCheck, OrientationErrorIsMeasured) {
  Written w = plan_dome("trunnion_ac_linuxcnc");
  // Tilt every planned orientation by 0.05 deg about x: the written axes no longer agree.
  const Eigen::AngleAxisd tilt(deg_to_rad(0.05), Vec3::UnitX());
  for (TrajectoryPath& path : w.trajectory.paths)
    for (TrajectoryPoint& p : path.points) p.waypoint.orientation = tilt * p.waypoint.orientation;
  const PoseCheck c = check_written_poses(w.gcode, w.trajectory, w.profile);
  EXPECT_NEAR(c.max_orientation_error_deg, 0.05, 0.001);
}

}  // namespace
}  // namespace maam
