#include "maam/gcode/gcode_executor.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <sstream>

#include "maam/error.hpp"
#include "maam/gcode/gcode_writer.hpp"
#include "test_machines.hpp"

namespace maam {
namespace {

//! The reference machine with a safe Z for reorienting travels.
MachineProfile reference_machine(Dialect dialect) {
  MachineProfile m = test::reference_machine(dialect);
  m.travel.safe_z_mm = 90.0;
  return m;
}

//! The IK solution nearest `previous` (C unwrapped next to it), with the linear axes for the tip.
TrajectoryPoint solve(const MachineProfile& m, const Vec3& p, const Vec3& n, int tool,
                      const std::array<double, 2>& previous) {
  const KinematicChain chain = m.chain();
  const OrientationSolutions sol = chain.inverse_orientation(n, previous[1]);
  EXPECT_GT(sol.count, 0);
  std::array<double, 2> best{};
  double best_cost = 1e300;
  for (int k = 0; k < sol.count; ++k) {
    std::array<double, 2> r = sol.rotary_rad[std::size_t(k)];
    r[1] = unwrap_near(r[1], previous[1]);
    const double cost = std::abs(r[0] - previous[0]) + std::abs(r[1] - previous[1]);
    if (cost < best_cost) best_cost = cost, best = r;
  }
  TrajectoryPoint tp;
  tp.axes.rotary_rad = best;
  tp.axes.linear_mm = chain.linear_for(p, best, m.tools[std::size_t(tool)].offset_mm);
  tp.waypoint.position_mm = p;
  tp.waypoint.orientation = n.normalized();
  tp.waypoint.thickness_mm = 0.3;
  tp.waypoint.width_mm = 0.6;
  return tp;
}

//! Rings on a dome, the nozzle tilted outwards up to 40 deg; one path resumes after a break in
//! the other IK solution, one is printed by the support tool.
MachineTrajectory dome(const MachineProfile& m) {
  MachineTrajectory traj;
  traj.layer_names = {"1", "2", "3S"};
  std::array<double, 2> prev{0.0, 0.0};
  for (int k = 0; k < 4; ++k) {
    TrajectoryPath path;
    path.layer = std::size_t(std::min(k, 2));
    path.tool = k == 3 ? 1 : 0;
    const double radius = 12.0 + 3.0 * k;
    const double tilt = deg_to_rad(10.0 + 10.0 * k);
    for (int i = 0; i <= 80; ++i) {
      const double a = 2.0 * kPi * i / 80.0;
      const Vec3 p(radius * std::cos(a), radius * std::sin(a), 2.0 + 0.5 * k + 0.3 * std::sin(3 * a));
      const Vec3 n(std::sin(tilt) * std::cos(a), std::sin(tilt) * std::sin(a), std::cos(tilt));
      path.points.push_back(solve(m, p, n, path.tool, prev));
      prev = path.points.back().axes.rotary_rad;
    }
    traj.paths.push_back(path);
    if (k == 1) {
      // Break here and resume on the same waypoint with the other solution (-B, C + 180).
      TrajectoryPath resume;
      resume.layer = path.layer;
      resume.after_break = true;
      const TrajectoryPoint& last = path.points.back();
      std::array<double, 2> other{-last.axes.rotary_rad[0], last.axes.rotary_rad[1] + kPi};
      resume.points.push_back(solve(m, last.waypoint.position_mm, last.waypoint.orientation, 0, other));
      for (int i = 1; i <= 20; ++i) {
        const Vec3 p = last.waypoint.position_mm + Vec3(0.4 * i, 0.2 * i, 0.0);
        resume.points.push_back(solve(m, p, last.waypoint.orientation, 0, resume.points.back().axes.rotary_rad));
      }
      prev = resume.points.back().axes.rotary_rad;
      traj.paths.push_back(resume);
    }
  }
  return traj;
}

ExecutionStats run(const std::string& gcode, const MachineProfile& m, bool keep = false) {
  std::istringstream in(gcode);
  ExecutionOptions options;
  options.keep_segments = keep;
  return execute_gcode(in, m, options);
}

std::string message_of(const std::string& gcode, const MachineProfile& m) {
  try {
    run(gcode, m);
  } catch (const InputError& e) {
    return e.what();
  }
  return "no error";
}

class GcodeRoundTrip : public testing::TestWithParam<Dialect> {};

TEST_P(GcodeRoundTrip, ExecutorReproducesEveryWaypoint) {
  const MachineProfile m = reference_machine(GetParam());
  const MachineTrajectory traj = dome(m);
  std::ostringstream out;
  const WriteStats written = write_gcode(out, traj, m, {"round trip"});
  const ExecutionStats ex = run(out.str(), m, true);

  std::size_t expected_segments = 0;
  for (const auto& path : traj.paths) expected_segments += path.points.size() - 1;
  ASSERT_EQ(written.extruding_segments, expected_segments);
  ASSERT_EQ(ex.extruding_segments, expected_segments);
  ASSERT_EQ(ex.segments.size(), expected_segments);
  EXPECT_EQ(ex.lines, written.lines);

  std::size_t s = 0;
  double worst_mm = 0.0;
  for (const auto& path : traj.paths) {
    EXPECT_LT((ex.segments[s].from_mm - path.points.front().waypoint.position_mm).norm(), 2e-3);
    for (std::size_t i = 1; i < path.points.size(); ++i, ++s) {
      const ExecutedSegment& seg = ex.segments[s];
      const Waypoint& w = path.points[i].waypoint;
      worst_mm = std::max(worst_mm, (seg.to_mm - w.position_mm).norm());
      EXPECT_LT((seg.to_mm - w.position_mm).norm(), 2e-3) << "segment " << s;
      EXPECT_LT((seg.axis_to - w.orientation).norm(), 1e-5) << "segment " << s;
      EXPECT_EQ(seg.tool, path.tool);
    }
  }
  std::printf("worst tip error %.3g um\n", worst_mm * 1e3);
  EXPECT_NEAR(ex.filament_mm, written.filament_mm, 1e-9 * written.filament_mm);
  EXPECT_NEAR(ex.print_time_s, written.planned_time_s, 1e-4 * written.planned_time_s);
  EXPECT_GE(ex.print_time_accel_s, ex.print_time_s);
  // Printing at the 20 mm/s target inside [1, 25]: the rings keep the axes well within limits.
  EXPECT_EQ(ex.above_band, 0u);
  EXPECT_LT(ex.below_band, expected_segments / 20);
}

INSTANTIATE_TEST_SUITE_P(AllDialects, GcodeRoundTrip,
                         testing::Values(Dialect::rs274, Dialect::inverse_time, Dialect::rrf_combined,
                                         Dialect::marlin, Dialect::tcp));

TEST(GcodeRoundTripShort, RoundingOfTinySegmentsDoesNotSpeedTheTipUp) {
  const MachineProfile m = reference_machine(Dialect::rs274);
  // 0.12 mm of waypoint path is written as 0.2 um of X: planned on the waypoints alone, the
  // firmware would move the tip at 33 mm/s.
  MachineTrajectory traj;
  TrajectoryPath path;
  for (double x : {10.0, 10.00004, 10.00016, 12.0}) {
    TrajectoryPoint p;
    p.axes.linear_mm = Vec3(x, 0.0, 20.0);
    p.waypoint.position_mm = m.chain().forward(p.axes, Vec3::Zero()).tip_mm;
    p.waypoint.thickness_mm = 0.3;
    path.points.push_back(p);
  }
  traj.paths.push_back(path);
  std::ostringstream out;
  write_gcode(out, traj, m, {});
  const ExecutionStats s = run(out.str(), m, true);
  EXPECT_EQ(s.above_band, 0u);
  for (const auto& seg : s.segments) EXPECT_LE(seg.tip_speed_mm_s, 20.0 * (1 + 1e-6)) << seg.line;
}

TEST(GcodeExecutor, CountsSegmentsOutsideTheBand) {
  const MachineProfile m = reference_machine(Dialect::rs274);
  // At the zero pose the part frame is the machine frame shifted by the part origin.
  const std::string gcode =
      "G90\nM83\nG94\n"
      "G1 X10 E1 F30\n"     // 0.5 mm/s: below
      "G1 X20 E1 F600\n"    // 10 mm/s
      "G1 X40 E1 F1800\n"   // 30 mm/s: above
      "G1 X41 E1 F60\n"     // exactly 1 mm/s: on the band's edge, inside
      "G1 X66 E1 F1500\n"   // exactly 25 mm/s: inside
      "G1 X70 F6000\n";     // no E: not printing
  const ExecutionStats s = run(gcode, m, true);
  EXPECT_EQ(s.moves, 6u);
  EXPECT_EQ(s.extruding_segments, 5u);
  EXPECT_EQ(s.below_band, 1u);
  EXPECT_EQ(s.above_band, 1u);
  EXPECT_DOUBLE_EQ(s.out_of_band_share(), 0.4);
  EXPECT_NEAR(s.filament_mm, 5.0, 1e-12);
  EXPECT_NEAR(s.extruding_time_s, 20.0 + 1.0 + 1.0 / 1.5 + 1.0 + 1.0, 1e-9);
  EXPECT_NEAR(s.print_time_s, s.extruding_time_s + 0.04, 1e-9);
  ASSERT_EQ(s.segments.size(), 5u);
  EXPECT_NEAR(s.segments[0].tip_speed_mm_s, 0.5, 1e-9);
  EXPECT_EQ(s.segments[2].line, 6u);
  EXPECT_NEAR(s.segments[4].to_mm.x(), 66.0, 1e-9);
  EXPECT_NEAR(s.segments[4].to_mm.z(), -40.5, 1e-9);
}

TEST(GcodeExecutor, RotaryOnlyMoveFeedsInDegrees) {
  const MachineProfile m = reference_machine(Dialect::rs274);
  // 30 deg of C at 600 deg/min: 3 s; the tip at X10 circles the part's C axis.
  const ExecutionStats s = run("G1 X10 F600\nG1 C30 E1 F600\n", m, true);
  ASSERT_EQ(s.segments.size(), 1u);
  EXPECT_NEAR(s.segments[0].time_s, 3.0, 1e-12);
  const double chord = 2 * 10 * std::sin(deg_to_rad(15));
  EXPECT_NEAR(s.segments[0].tip_speed_mm_s, chord / 3.0, 1e-9);
  EXPECT_EQ(s.below_band, 0u);
}

TEST(GcodeExecutor, AcceleratedTimingIsRestToRest) {
  MachineProfile m = reference_machine(Dialect::rs274);
  // 10 mm at 10 mm/s under 1000 mm/s^2: 1 s cruise plus 0.01 s lost accelerating and braking.
  const ExecutionStats a = run("G1 X10 E1 F600\n", m);
  EXPECT_NEAR(a.print_time_s, 1.0, 1e-12);
  EXPECT_NEAR(a.print_time_accel_s, 1.01, 1e-12);
  EXPECT_EQ(a.below_band_accel, 0u);
  // 0.01 mm at 10 mm/s under 10 mm/s^2 never reaches speed: 2 sqrt(d / a) = 0.0632 s, 0.16 mm/s.
  m.linear[0].max_accel_mm_s2 = 10.0;
  const ExecutionStats b = run("G1 X0.01 E0.01 F600\n", m);
  EXPECT_NEAR(b.print_time_accel_s, 2.0 * std::sqrt(0.01 / 10.0), 1e-12);
  EXPECT_EQ(b.below_band, 0u);
  EXPECT_EQ(b.below_band_accel, 1u);
}

TEST(GcodeExecutor, BadNumberNamesTheLine) {
  const MachineProfile m = reference_machine(Dialect::rs274);
  const std::string msg = message_of("G90\nG1 X1 F600\nG1 X1.0 Yabc E1\n", m);
  EXPECT_NE(msg.find("line 3"), std::string::npos) << msg;
  EXPECT_NE(msg.find("Y"), std::string::npos) << msg;
  EXPECT_NE(message_of("G1 X1.2.3 F600\n", m).find("line 1"), std::string::npos);
  EXPECT_NE(message_of("G1 X1 F\n", m).find("line 1"), std::string::npos);
  EXPECT_NE(message_of("M83\nG1 X Y1 E1 F600\n", m).find("line 2"), std::string::npos);
  EXPECT_NE(message_of("G28XY\n", m).find("line 1"), std::string::npos);
}

TEST(GcodeExecutor, RejectsWhatItCannotModel) {
  const MachineProfile m = reference_machine(Dialect::rs274);
  const std::string g91 = message_of("G90\nM83\nG91\nG1 X1 F600\n", m);
  EXPECT_NE(g91.find("line 3"), std::string::npos) << g91;
  EXPECT_NE(g91.find("G91"), std::string::npos) << g91;
  EXPECT_NE(message_of("G1 X1 F600\nT5\n", m).find("line 2"), std::string::npos);
  EXPECT_NE(message_of("G1 X1 E1 F0\n", m).find("line 1"), std::string::npos);
  EXPECT_NE(message_of("G1 X1 F600\nG92 E0\nG2 X2 Y1 I1 F600\n", m).find("line 3"), std::string::npos);
  const MachineProfile g93 = reference_machine(Dialect::inverse_time);
  EXPECT_NE(message_of("G93\nG1 X1 E1\n", g93).find("line 2"), std::string::npos);
}

TEST(GcodeExecutor, CommentsAndUnknownCommandsAreIgnored) {
  const MachineProfile m = reference_machine(Dialect::rs274);
  const std::string gcode =
      "; G1 X100 E100\n"
      "M83\n"
      "M117 Printing, 5 axes: E=mc2\n"
      "M104 S210 ; nozzle\n"
      "G28 X Y ; home two axes\n"
      "S1000 M3\n"
      "G1 X5 E1 F600 ; E9\n"
      "(E7) G1 X10 E1 (F1) F600\r\n"
      "N12 G1 X15 E1 F600*57\n";
  const ExecutionStats s = run(gcode, m);
  EXPECT_EQ(s.lines, 9u);
  EXPECT_EQ(s.moves, 3u);
  EXPECT_EQ(s.extruding_segments, 3u);
  EXPECT_NEAR(s.filament_mm, 3.0, 1e-12);
  EXPECT_NEAR(s.print_time_s, 1.5, 1e-12);
}

// Fuzzing (fuzz/gcode_executor_fuzz) found the M number read into an int that overflowed.
TEST(GcodeExecutor, LongMCodeNumbersDoNotOverflow) {
  const MachineProfile m = reference_machine(Dialect::rs274);
  const ExecutionStats s =
      run("M82\nG1 X1 E1 F600\nM1400000000000086789368819015420\nM830000000000000000083\nG1 X5 E1\n", m);
  EXPECT_EQ(s.extruding_segments, 1u);
  EXPECT_NEAR(s.filament_mm, 1.0, 1e-12) << "the long code is not M83: E stays absolute";
}

TEST(GcodeExecutor, ModalStateAndAbsentWords) {
  const MachineProfile m = reference_machine(Dialect::rs274);
  // Absolute E until M83; F and the untouched axes are modal; lines of axis words alone continue
  // the last motion (LinuxCNC).
  const std::string gcode =
      "G1 X1 Y2 E1 F600\n"
      "G1 X2 E1.5\n"
      "G1 X3 E1.5\n"
      "M83\n"
      "X4 E0.25\n";
  const ExecutionStats s = run(gcode, m, true);
  EXPECT_EQ(s.moves, 4u);
  EXPECT_EQ(s.extruding_segments, 3u);
  EXPECT_NEAR(s.filament_mm, 1.75, 1e-12);
  ASSERT_EQ(s.segments.size(), 3u);
  EXPECT_NEAR(s.segments[1].to_mm.y(), 2.0, 1e-12);
  EXPECT_NEAR(s.segments[2].to_mm.x(), 4.0, 1e-12);
  EXPECT_NEAR(s.segments[2].time_s, 0.1, 1e-12);
}

TEST(GcodeExecutor, PackedWordsAreNotExponents) {
  const MachineProfile m = reference_machine(Dialect::rs274);
  // "X10E0.5": X 10 and E 0.5, not 10e0; lower case and '+' signs are G-code too.
  const ExecutionStats s = run("M83\nG1X10E0.5F600\ng1 x+12.5 e.25 f600\n", m, true);
  ASSERT_EQ(s.segments.size(), 2u);
  EXPECT_NEAR(s.segments[0].to_mm.x(), 10.0, 1e-12);
  EXPECT_DOUBLE_EQ(s.segments[0].filament_mm, 0.5);
  EXPECT_NEAR(s.segments[1].to_mm.x(), 12.5, 1e-12);
  EXPECT_DOUBLE_EQ(s.segments[1].filament_mm, 0.25);
  // Long numbers take the general parser and must agree with it to the last bit.
  const ExecutionStats l = run("M83\nG1 X1.23456789012345678 E0.1000000000000000055511 F600\n", m, true);
  ASSERT_EQ(l.segments.size(), 1u);
  EXPECT_EQ(l.segments[0].filament_mm, 0.1);
}

TEST(GcodeExecutor, ToolOffsetMovesTheTip) {
  const MachineProfile m = reference_machine(Dialect::rs274);
  const ExecutionStats s = run("T1 M6\nG1 X1 E1 F600\n", m, true);
  ASSERT_EQ(s.segments.size(), 1u);
  EXPECT_EQ(s.segments[0].tool, 1);
  EXPECT_NEAR(s.segments[0].from_mm.x(), 40.0, 1e-12);
  EXPECT_NEAR(s.segments[0].to_mm.x(), 41.0, 1e-12);
}

TEST(GcodeExecutor, ReadsEveryLineOfALongFile) {
  // Its speed is measured by bench/kernels_bench.cpp (BM_ExecuteGcode), not here.
  const MachineProfile m = reference_machine(Dialect::rs274);
  std::string gcode = "G90\nM83\nG94\n";
  gcode.reserve(300000 * 80);
  char line[160];
  for (int i = 0; i < 300000; ++i) {
    const double a = 1e-3 * i;
    const int n = std::snprintf(line, sizeof line, "G1 X%.4f Y%.4f Z%.4f B%.4f C%.4f E0.01234 F1200.000\n",
                                20 * std::cos(a), 20 * std::sin(a), 30.0 + 1e-4 * i, 10 * std::sin(a), 57.3 * a);
    gcode.append(line, std::size_t(n));
  }
  std::istringstream in(gcode);
  const ExecutionStats s = execute_gcode(in, m);
  EXPECT_EQ(s.lines, 300003u);
  EXPECT_EQ(s.extruding_segments, 300000u);
  EXPECT_NEAR(s.filament_mm, 300000 * 0.01234, 1e-6);
}

TEST(GcodeExecutor, IgnoresHomingWordsWithoutNumbers) {
  const ExecutionStats s = run("G1 X1 F600\nG28 X Y ; park\nG4 P100\n", reference_machine(Dialect::rs274));
  EXPECT_EQ(s.lines, 3u);
  EXPECT_EQ(s.moves, 1u);
}

TEST(GcodeExecutor, LastLineWithoutNewlineIsReadOnce) {
  // Found by fuzzing: a final line without '\n' used to be sliced past the end of the buffer.
  const MachineProfile m = reference_machine(Dialect::rs274);
  EXPECT_EQ(run("$", m).lines, 1u);
  const ExecutionStats s = run("G1 X1 F600\nG1 X2 F600", m);
  EXPECT_EQ(s.lines, 2u);
  EXPECT_EQ(s.moves, 2u);
}

}  // namespace
}  // namespace maam
