// A limited C (the shipped Marlin machine, head C within +-185 deg) on toolpaths whose nozzle
// azimuth winds round several times: the written C never leaves its range, the planner unwinds it
// at breaks and travels, and every waypoint is still printed where and how it was planned.
#include <gtest/gtest.h>

#include <cmath>
#include <sstream>
#include <string>

#include "maam/gcode/gcode_executor.hpp"
#include "maam/gcode/gcode_writer.hpp"
#include "maam/plan/planner.hpp"
#include "maam/report/pose_check.hpp"

namespace maam {
namespace {

//! `turns` loops of a 20 mm circle, the nozzle tilted 30 deg towards the centre all the way round.
Toolpath winding_circle(double turns, double z_mm, std::size_t first_id) {
  Toolpath path;
  const int steps = int(turns * 240);
  for (int i = 0; i <= steps; ++i) {
    const double a = 2.0 * kPi * double(i) / 240.0;
    Waypoint w;
    w.position_mm = Vec3(20.0 * std::cos(a), 20.0 * std::sin(a), z_mm);
    const double tilt = deg_to_rad(30.0);
    w.orientation = Vec3(-std::sin(tilt) * std::cos(a), -std::sin(tilt) * std::sin(a), std::cos(tilt));
    w.thickness_mm = 0.3;
    w.id = first_id + std::size_t(i);
    path.waypoints.push_back(w);
  }
  return path;
}

TEST(LimitedRotary, WindingToolpathsStayInsideTheCRange) {
  const MachineProfile m = load_machine_profile(std::string(MAAM_SOURCE_DIR) + "/machine_profiles/marlin_head_ca_limited.json");
  const RotaryAxis& c = m.rotary[0];
  ASSERT_FALSE(c.continuous);
  ASSERT_EQ(c.letter, 'C');

  PrintJob job;
  Layer layer;
  layer.name = "0";
  layer.toolpaths.push_back(winding_circle(3.0, 0.3, 0));   // 1080 deg of azimuth in one toolpath
  layer.toolpaths.push_back(winding_circle(1.5, 0.6, 1000));
  job.layers.push_back(layer);
  job.waypoints_read = job.waypoint_count();

  const PlanResult r = plan(job, m, PlannerSettings::from_profile(m));
  EXPECT_TRUE(r.summary.not_printed.empty());
  EXPECT_GT(r.summary.breaks.size(), 0u);  // a 1080-deg winding cannot fit into 370 deg without one
  std::size_t points = 0;
  double c_min = kPi, c_max = -kPi;
  for (const TrajectoryPath& p : r.trajectory.paths)
    for (const TrajectoryPoint& q : p.points) {
      ++points;
      c_min = std::min(c_min, q.axes.rotary_rad[0]);
      c_max = std::max(c_max, q.axes.rotary_rad[0]);
      ASSERT_GE(q.axes.rotary_rad[0], c.min_rad - 1e-9);
      ASSERT_LE(q.axes.rotary_rad[0], c.max_rad + 1e-9);
    }
  EXPECT_GE(points, job.waypoint_count());
  EXPECT_GT(rad_to_deg(c_max - c_min), 300.0);  // the range is used, not avoided

  std::ostringstream out;
  write_gcode(out, r.trajectory, m, {});
  const std::string gcode = out.str();
  // Every written C word (prints, breaks, travels) is inside the range.
  std::istringstream lines(gcode);
  std::string line;
  std::size_t c_words = 0;
  while (std::getline(lines, line)) {
    if (line.empty() || line[0] != 'G') continue;
    const std::size_t at = line.find(" C");
    if (at == std::string::npos) continue;
    ++c_words;
    const double deg = std::stod(line.substr(at + 2));
    EXPECT_GE(deg, -185.0) << line;
    EXPECT_LE(deg, 185.0) << line;
  }
  EXPECT_GT(c_words, points);
  const PoseCheck check = check_written_poses(gcode, r.trajectory, m);
  EXPECT_EQ(check.matched, check.waypoints);
  EXPECT_LT(check.max_position_error_mm, 0.002);
  EXPECT_LT(check.max_orientation_error_deg, 0.01);
}

}  // namespace
}  // namespace maam
