// LinuxCNC's trajectory planner as the executor models it: the cases its rules decide in closed form.
#include <gtest/gtest.h>

#include <cmath>
#include <numeric>

#include "dome_plans.hpp"
#include "maam/gcode/controller_timing.hpp"
#include "test_machines.hpp"

#include <algorithm>
#include <sstream>

namespace maam {
namespace {

//! `n` lines, each moving X by `dx_mm` and C by `dc_deg`, taking `time_s` at the programmed feed.
std::vector<ExecutedMove> rotary_run(std::size_t n, double dx_mm, double dc_deg, double time_s) {
  std::vector<ExecutedMove> moves;
  AxisConfig q;
  for (std::size_t i = 0; i < n; ++i) {
    ExecutedMove m;
    m.line = i + 1;
    m.from = q;
    q.linear_mm.x() += dx_mm;
    q.rotary_rad[1] += deg_to_rad(dc_deg);
    m.to = q;
    m.words_from_mm = m.from.linear_mm;
    m.words_to_mm = m.to.linear_mm;
    m.time_s = time_s;
    moves.push_back(m);
  }
  return moves;
}

MachineProfile machine(double c_accel_deg_s2) {
  MachineProfile p = test::reference_machine();
  for (LinearAxis& a : p.linear) {
    a.max_speed_mm_s = 1e6;
    a.max_accel_mm_s2 = 1e9;
  }
  for (RotaryAxis& a : p.rotary) {
    a.max_speed_rad_s = deg_to_rad(1e6);
    a.max_accel_rad_s2 = deg_to_rad(1e9);
  }
  p.rotary[1].max_accel_rad_s2 = deg_to_rad(c_accel_deg_s2);
  return p;
}

double mean_inner(const std::vector<double>& t) {  // without the run's first and last lines
  return std::accumulate(t.begin() + 10, t.end() - 10, 0.0) / double(t.size() - 20);
}

TEST(ControllerTiming, ShortRotaryLinesTakeTheTimeTheirRotaryAccelerationNeedsWhateverTheirLength) {
  // 0.05 mm of X while C turns 1.8 deg: every line accelerates and brakes C once (parabolic blends
  // only), so a line takes about sqrt(2 dC / a_C) at any feed above that.
  const auto moves = rotary_run(200, 0.05, 1.8, 1e-4);
  const double t1 = mean_inner(linuxcnc_move_times(moves, machine(75000.0)));
  EXPECT_NEAR(t1, std::sqrt(2.0 * 1.8 / 75000.0), 0.15 * t1);
  const double t4 = mean_inner(linuxcnc_move_times(moves, machine(300000.0)));
  EXPECT_LT(t4, 0.65 * t1) << "four times the acceleration: about half the time";
  EXPECT_GT(t4, 0.45 * t1);
  // Twice the length, the same rotary step: the same time (the XYZ speed doubles).
  EXPECT_NEAR(mean_inner(linuxcnc_move_times(rotary_run(200, 0.1, 1.8, 1e-4), machine(75000.0))), t1, 0.1 * t1);
}

TEST(ControllerTiming, AFeedBelowTheAccelerationLimitIsTheLinesTime) {
  const auto moves = rotary_run(200, 0.05, 1.8, 0.01);  // 5 mm/s programmed
  EXPECT_NEAR(mean_inner(linuxcnc_move_times(moves, machine(1e9))), 0.01, 0.05 * 0.01);
}

TEST(ControllerTiming, ALongLineToAStopAcceleratesAndBrakesAtTheAxisLimit) {
  MachineProfile p = machine(1e9);
  p.linear[0].max_speed_mm_s = 50.0;
  p.linear[0].max_accel_mm_s2 = 1000.0;
  ExecutedMove m;
  m.to.linear_mm.x() = 100.0;
  m.words_to_mm = m.to.linear_mm;
  m.time_s = 1.0;  // programmed 100 mm/s: the axis's 50 mm/s wins
  const std::vector<double> t = linuxcnc_move_times({m}, p);
  EXPECT_NEAR(t[0], 100.0 / 50.0 + 50.0 / 1000.0, 0.005);  // cruise plus one ramp
}

TEST(ControllerTiming, ZeroLengthMovesTakeNoTime) {
  ExecutedMove m;  // nothing moves
  m.time_s = 1.0;
  EXPECT_EQ(linuxcnc_move_times({m}, machine(1e4)), std::vector<double>{0.0});
}

TEST(ControllerTiming, LinuxcncProfilesWriteFeedsTheirControllerHolds) {
  // The dome's top layers turn C fast near the pole: the lines LinuxCNC plans to stop after. Their
  // feed must be one it can hold, so that the planned time is the machine's.
  for (const char* name : {"trunnion_ac_linuxcnc", "linuxcnc_tcp_trunnion_ac", "linuxcnc_table_c_head_b"}) {
    const test::WrittenPlan w = test::plan_and_write_dome(name, 6);
    const MachineProfile& profile = w.profile;
    std::istringstream in(w.gcode);
    ExecutionOptions keep;
    keep.keep_moves = true;
    const ExecutionStats stats = execute_gcode(in, profile, keep);
    const std::vector<double> controller = linuxcnc_move_times(stats.executed_moves, profile);
    ASSERT_EQ(controller.size(), stats.executed_moves.size());
    double planned = 0.0, machine = 0.0;
    std::vector<double> ratio;
    for (std::size_t i = 0; i < controller.size(); ++i) {
      const ExecutedMove& m = stats.executed_moves[i];
      if (!m.extruding) continue;
      planned += m.time_s;
      machine += controller[i];
      ratio.push_back(controller[i] / m.time_s);
    }
    ASSERT_GT(ratio.size(), 1000u) << name;
    std::sort(ratio.begin(), ratio.end());
    EXPECT_LE(machine / planned, 1.05) << name << ": " << machine << " s on the controller, " << planned << " s planned";
    // Lines next to a travel start or end at rest, and a line beside a much shorter one waits for
    // it: the closed form is a steady state, so a tail of lines runs longer than planned.
    EXPECT_LE(ratio[ratio.size() * 90 / 100], 1.10) << name;
    EXPECT_GE(ratio[ratio.size() / 20], 0.90) << name << ": lines planned slower than the controller runs them";
  }
}

//! The 5th percentile of the extruding lines' tip speeds on LinuxCNC's planner (the model).
double controller_tip_speed_p5(const test::WrittenPlan& w) {
  std::istringstream in(w.gcode);
  ExecutionOptions keep;
  keep.keep_moves = true;
  const ExecutionStats stats = execute_gcode(in, w.profile, keep);
  const std::vector<double> controller = linuxcnc_move_times(stats.executed_moves, w.profile);
  std::vector<double> speed;
  for (std::size_t i = 0; i < controller.size(); ++i)
    if (stats.executed_moves[i].extruding && controller[i] > 0.0)
      speed.push_back(stats.executed_moves[i].tip_length_mm / controller[i]);
  EXPECT_GT(speed.size(), 1000u);
  if (speed.empty()) return 0.0;
  std::sort(speed.begin(), speed.end());
  return speed[speed.size() / 20];
}

TEST(ControllerTiming, LinuxcncProfilesHoldThreeQuartersOfTheTargetSpeedNearThePole) {
  // Near the pole C would turn faster than LinuxCNC holds at the target speed; the profiles let
  // the planner turn nozzles about the C axis within a tolerance so that C's turn is spread out.
  for (const char* name : {"trunnion_ac_linuxcnc", "linuxcnc_tcp_trunnion_ac", "linuxcnc_table_c_head_b"}) {
    const MachineProfile profile = test::shipped_profile(name);
    ASSERT_GT(profile.singular_axis_tolerance_rad, 0.0) << name;
    const double shaped = controller_tip_speed_p5(test::plan_and_write_dome(profile, 8));
    EXPECT_GE(shaped, 0.75 * profile.target_speed_mm_s) << name;
    MachineProfile unshaped = profile;
    unshaped.singular_axis_tolerance_rad = 0.0;
    const double before = controller_tip_speed_p5(test::plan_and_write_dome(unshaped, 8));
    EXPECT_LT(before, 0.75 * profile.target_speed_mm_s) << name << ": the dome no longer tests the shaping";
    EXPECT_GT(shaped, before) << name;
  }
}

}  // namespace
}  // namespace maam
