#include <gtest/gtest.h>

#include "maam/gcode/gcode_writer.hpp"
#include "maam/machine/feed.hpp"
#include "maam/report/pose_check.hpp"

#include <map>
#include <sstream>
#include <tuple>

#include "maam/collision/collision.hpp"
#include "maam/plan/planner.hpp"

namespace maam {
namespace {

MachineProfile reference_profile() {
  return load_machine_profile(MAAM_SOURCE_DIR "/machine_profiles/reference_platform_bc.json");
}

Vec3 tilted(double tilt_deg, double azimuth_deg) {
  const double t = deg_to_rad(tilt_deg), a = deg_to_rad(azimuth_deg);
  return Vec3(std::sin(t) * std::cos(a), std::sin(t) * std::sin(a), std::cos(t));
}

PrintJob one_toolpath(const std::vector<Vec3>& orientations, double spacing_mm) {
  PrintJob job;
  Layer layer;
  layer.name = std::to_string(0);  // (a literal trips GCC 12's false -Wrestrict at -O3)
  Toolpath path;
  for (std::size_t i = 0; i < orientations.size(); ++i) {
    Waypoint w;
    w.position_mm = Vec3(spacing_mm * double(i), 0.0, 1.0);
    w.orientation = orientations[i];
    w.thickness_mm = 0.4;
    w.id = i;
    path.waypoints.push_back(w);
  }
  layer.toolpaths.push_back(path);
  job.layers.push_back(layer);
  job.waypoints_read = orientations.size();
  return job;
}

TEST(Planner, TakesTheOtherSolutionWhenOneIsOutOfRange) {
  MachineProfile profile = reference_profile();
  profile.rotary[0].min_rad = 0.0;  // B may only tilt positive: the canonical B = -acos(nz) is out
  std::vector<Vec3> n(10, tilted(20, 30));
  const PlanResult r = plan(one_toolpath(n, 0.5), profile, PlannerSettings::from_profile(profile));
  ASSERT_EQ(r.trajectory.paths.size(), 1u);
  EXPECT_TRUE(r.summary.not_printed.empty());
  for (const TrajectoryPoint& p : r.trajectory.paths[0].points) {
    EXPECT_NEAR(p.axes.rotary_rad[0], deg_to_rad(20), 1e-9);
    EXPECT_LT((p.waypoint.orientation - tilted(20, 30)).norm(), 1e-9);
  }
}

TEST(Planner, ReportsWaypointsNoSolutionCanReachAndPrintsTheRest) {
  MachineProfile profile = reference_profile();
  profile.rotary[0].min_rad = deg_to_rad(-30);
  profile.rotary[0].max_rad = deg_to_rad(30);
  std::vector<Vec3> n{tilted(20, 0), tilted(20, 0), tilted(50, 0), tilted(20, 0), tilted(20, 0)};
  PlannerSettings settings = PlannerSettings::from_profile(profile);
  settings.smoothing.iterations = 0;
  const PlanResult r = plan(one_toolpath(n, 0.5), profile, settings);
  ASSERT_EQ(r.summary.not_printed.size(), 1u);
  EXPECT_EQ(r.summary.not_printed[0].id, 2u);
  EXPECT_NE(r.summary.not_printed[0].reason.find("unreachable"), std::string::npos);
  ASSERT_EQ(r.trajectory.paths.size(), 2u);  // split around the unreachable waypoint
  EXPECT_EQ(r.trajectory.paths[0].points.size(), 2u);
  EXPECT_EQ(r.trajectory.paths[1].points.size(), 2u);
  EXPECT_FALSE(r.trajectory.paths[1].after_break);
}

TEST(Planner, BreaksWhereTheRotaryAxesCannotKeepUpAndResumesAtTheSameWaypoint) {
  MachineProfile profile = reference_profile();
  // Anchors 80 deg apart in C around one singular waypoint, 0.1 mm apart: even the minor arc needs
  // 40 deg of C per 0.1 mm, far below 1 mm/s at 50 deg/s.
  std::vector<Vec3> n{tilted(20, 0), tilted(20, 0), tilted(1, 40), tilted(20, 80), tilted(20, 80)};
  PlannerSettings settings = PlannerSettings::from_profile(profile);
  settings.smoothing.iterations = 0;
  const PlanResult r = plan(one_toolpath(n, 0.1), profile, settings);
  ASSERT_FALSE(r.summary.breaks.empty());
  EXPECT_TRUE(r.summary.not_printed.empty());
  EXPECT_EQ(r.summary.waypoints_planned, 5u);
  std::size_t segments = 0;
  for (std::size_t k = 0; k < r.trajectory.paths.size(); ++k) {
    const TrajectoryPath& p = r.trajectory.paths[k];
    segments += p.points.size() - 1;
    if (p.after_break) {
      ASSERT_GT(k, 0u);
      // Resumes exactly where the previous path stopped.
      EXPECT_EQ(p.points.front().waypoint.id, r.trajectory.paths[k - 1].points.back().waypoint.id);
    }
    for (std::size_t i = 1; i < p.points.size(); ++i) {
      const double length = (p.points[i].waypoint.position_mm - p.points[i - 1].waypoint.position_mm).norm();
      const double t = segment_time_s(p.points[i - 1].axes, p.points[i].axes, length, settings.target_speed_mm_s, profile);
      EXPECT_GE(length / t, profile.tip_speed_min_mm_s) << "segment " << i << " of path " << k;
    }
  }
  EXPECT_EQ(segments, 4u);  // every segment of the toolpath is printed
}

TEST(Planner, KeepsTheSingularAxisContinuousAcrossToolpaths) {
  MachineProfile profile = reference_profile();
  PrintJob job = one_toolpath(std::vector<Vec3>(5, tilted(20, 170)), 0.5);
  job.layers[0].toolpaths.push_back(job.layers[0].toolpaths[0]);
  for (auto& w : job.layers[0].toolpaths[1].waypoints) w.orientation = tilted(20, -170);
  const PlanResult r = plan(job, profile, PlannerSettings::from_profile(profile));
  ASSERT_EQ(r.trajectory.paths.size(), 2u);
  const double c_end = r.trajectory.paths[0].points.back().axes.rotary_rad[1];
  const double c_start = r.trajectory.paths[1].points.front().axes.rotary_rad[1];
  EXPECT_NEAR(std::abs(c_start - c_end), deg_to_rad(20), 1e-9);  // not 340 deg the long way round
}

TEST(Planner, HandsEachToolpathsPathsOverInPrintOrderAndKeepsNone) {
  MachineProfile profile = reference_profile();
  // Two toolpaths, the first with a break: three paths over two hand-overs.
  std::vector<Vec3> n{tilted(20, 0), tilted(20, 0), tilted(1, 40), tilted(20, 80), tilted(20, 80)};
  PrintJob job = one_toolpath(n, 0.1);
  job.layers[0].toolpaths.push_back(job.layers[0].toolpaths[0]);
  for (auto& w : job.layers[0].toolpaths[1].waypoints) w.id += 5, w.position_mm.y() += 3.0;
  PlannerSettings settings = PlannerSettings::from_profile(profile);
  settings.smoothing.iterations = 0;
  const PlanResult whole = plan(job, profile, settings);
  ASSERT_GE(whole.trajectory.paths.size(), 3u);
  std::vector<TrajectoryPath> handed;
  std::vector<std::size_t> per_call;
  settings.paths_planned = [&](std::vector<TrajectoryPath>& paths) {
    per_call.push_back(paths.size());
    for (TrajectoryPath& p : paths) handed.push_back(std::move(p));
  };
  const PlanResult streamed = plan(job, profile, settings);
  EXPECT_TRUE(streamed.trajectory.paths.empty());
  EXPECT_EQ(per_call.size(), 2u);  // one call per toolpath
  ASSERT_EQ(handed.size(), whole.trajectory.paths.size());
  for (std::size_t i = 0; i < handed.size(); ++i) {
    EXPECT_EQ(handed[i].toolpath, whole.trajectory.paths[i].toolpath);
    EXPECT_EQ(handed[i].after_break, whole.trajectory.paths[i].after_break);
    ASSERT_EQ(handed[i].points.size(), whole.trajectory.paths[i].points.size());
    for (std::size_t k = 0; k < handed[i].points.size(); ++k) {
      EXPECT_EQ(handed[i].points[k].waypoint.id, whole.trajectory.paths[i].points[k].waypoint.id);
      EXPECT_EQ(handed[i].points[k].axes.rotary_rad, whole.trajectory.paths[i].points[k].axes.rotary_rad);
    }
  }
  EXPECT_EQ(streamed.summary.breaks.size(), whole.summary.breaks.size());
  EXPECT_EQ(streamed.summary.waypoints_planned, whole.summary.waypoints_planned);
}

TEST(Planner, WrittenPosesMatchThePlanAcrossBreaksAndCloseNeighbours) {
  // A break resumes at the same waypoint in another orientation, and the path after it starts with
  // two waypoints 8 um apart: the pose check must pair each point with its own move.
  MachineProfile profile = reference_profile();
  std::vector<Vec3> n{tilted(20, 0), tilted(20, 0), tilted(1, 40), tilted(20, 80), tilted(20, 80)};
  PrintJob job = one_toolpath(n, 0.1);
  auto& w = job.layers[0].toolpaths[0].waypoints;
  w[3].position_mm = w[2].position_mm + Vec3(0.008, 0.0, 0.0);
  PlannerSettings settings = PlannerSettings::from_profile(profile);
  settings.smoothing.iterations = 0;
  const PlanResult r = plan(job, profile, settings);
  ASSERT_FALSE(r.summary.breaks.empty());
  std::ostringstream out;
  write_gcode(out, r.trajectory, profile, {});
  const PoseCheck c = check_written_poses(out.str(), r.trajectory, profile);
  EXPECT_EQ(c.matched, c.waypoints);
  EXPECT_LT(c.max_position_error_mm, 2e-3);
  EXPECT_LT(c.max_orientation_error_deg, 0.01);
}

}  // namespace
}  // namespace maam

namespace maam {
namespace {

// A stream planned layer by layer continues where the last layer ended: the winding of a
// continuous axis is kept, not unwound to [-pi, pi).
TEST(Planner, StartsFromTheGivenRotaryPoseWithItsWinding) {
  const MachineProfile profile = reference_profile();
  std::vector<Vec3> n;
  for (int i = 0; i < 12; ++i) n.push_back(tilted(30, 10.0 + 2.0 * i));
  const PrintJob job = one_toolpath(n, 0.5);
  PlannerSettings settings = PlannerSettings::from_profile(profile);
  const PlanResult from_zero = plan(job, profile, settings);
  settings.start_rotary_rad = {0.0, 4.0 * kPi};
  const PlanResult wound = plan(job, profile, settings);
  ASSERT_FALSE(from_zero.trajectory.paths.empty());
  ASSERT_FALSE(wound.trajectory.paths.empty());
  const double c0 = from_zero.trajectory.paths.front().points.front().axes.rotary_rad[1];
  const double c = wound.trajectory.paths.front().points.front().axes.rotary_rad[1];
  EXPECT_LT(std::abs(c - 4.0 * kPi), kPi) << "first C " << c << " is not next to 4 pi";
  EXPECT_NEAR(c - c0, 4.0 * kPi, 1e-9) << "the same orientation, two turns on";
}

// Free poses everywhere; the move from waypoint 5 into waypoint 6 collides while 6 keeps its own
// tilt, so both get variants and the stretch is searched again. Counts every move asked about.
class BlockedMoveChecker : public ValidityChecker, public MotionValidator {
 public:
  bool is_valid(const CandidatePose&) const override { return true; }
  double penetration_mm(const CandidatePose&, double) const override { return 0.0; }
  bool check_motion(const CandidatePose& from, const CandidatePose& to) const override {
    ++asked[{from.waypoint->id, from.axes.rotary_rad, to.axes.rotary_rad}];
    const bool own_tilt = std::abs(std::abs(to.axes.rotary_rad[0]) - deg_to_rad(30)) < 1e-9;
    return !(from.waypoint->id == 5 && own_tilt);
  }
  mutable std::map<std::tuple<std::size_t, std::array<double, 2>, std::array<double, 2>>, int> asked;
};

TEST(Planner, AStretchSearchedAgainAsksAboutNoMoveTwice) {
  const MachineProfile profile = reference_profile();
  const PrintJob job = one_toolpath(std::vector<Vec3>(12, tilted(30, 0)), 0.5);
  PlannerSettings settings = PlannerSettings::from_profile(profile);
  const BlockedMoveChecker checker;
  settings.validity = &checker;
  settings.motion = &checker;
  settings.check_travels = false;
  const PlanResult r = plan(job, profile, settings);
  const CollisionSummary& c = r.summary.collision;
  EXPECT_GE(c.waypoints_widened_for_moves, 1u) << "the blocked move gave its ends variants";
  EXPECT_EQ(c.breaks_for_collision, 0u) << "a variant of waypoint 6 is reached freely";
  std::size_t before_block = 0;
  for (const auto& [move, count] : checker.asked) {
    EXPECT_EQ(count, 1) << "the move out of waypoint " << std::get<0>(move) << " was checked " << count << " times";
    before_block += std::get<0>(move) < 5;
  }
  EXPECT_GE(before_block, 5u) << "the moves before the block were checked (once)";
}

}  // namespace
}  // namespace maam
