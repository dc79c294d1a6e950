#include "maam/gcode/gcode_writer.hpp"

#include <gtest/gtest.h>

#include <charconv>
#include <algorithm>
#include <clocale>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <map>
#include <random>
#include <sstream>

#include "maam/gcode/gcode_executor.hpp"
#include "maam/machine/feed.hpp"
#include "test_machines.hpp"

namespace maam {
namespace {

using test::reference_machine;

//! Axis values already on the grid the writer writes (1e-4 mm, 1e-4 deg), so planned times can be
//! recomputed here exactly from the trajectory.
AxisConfig grid_config(double x, double y, double z, double b_deg, double c_deg) {
  const auto snap = [](double v) { return double(std::llround(v * 1e4)) / 1e4; };
  AxisConfig q;
  q.linear_mm = Vec3(snap(x), snap(y), snap(z));
  q.rotary_rad = {deg_to_rad(snap(b_deg)), deg_to_rad(snap(c_deg))};
  return q;
}

TrajectoryPoint point_at(const MachineProfile& m, const AxisConfig& q, int tool) {
  const ToolPose pose = m.chain().forward(q, m.tools[std::size_t(tool)].offset_mm);
  TrajectoryPoint p;
  p.axes = q;
  p.waypoint.position_mm = pose.tip_mm;
  p.waypoint.orientation = pose.axis;
  p.waypoint.thickness_mm = 0.3;
  p.waypoint.width_mm = 0.7;
  return p;
}

//! A random walk through machine axes: ordinary printing steps, rotary-only steps (the part turns
//! under a still nozzle) and large turns that the rotary speed limit governs.
MachineTrajectory random_walk(const MachineProfile& m, std::uint64_t seed, int paths, int points) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  MachineTrajectory traj;
  traj.layer_names = {"0", "1", "2S"};
  double x = 10, y = 5, z = 30, b = 20, c = 0;
  for (int k = 0; k < paths; ++k) {
    TrajectoryPath path;
    path.layer = std::size_t(k / 2);
    path.tool = k == 3 ? 1 : 0;
    path.after_break = k == 1;
    if (k > 0 && !path.after_break) {
      x += 15 * u(rng);
      c += 70;
    }
    if (path.after_break) {
      // Resume on the waypoint where the last path stopped, in the other IK solution (-B, C+180).
      const TrajectoryPoint& prev = traj.paths.back().points.back();
      b = -rad_to_deg(prev.axes.rotary_rad[0]);
      c = rad_to_deg(prev.axes.rotary_rad[1]) + 180.0;
      AxisConfig q;
      q.rotary_rad = {deg_to_rad(b), deg_to_rad(c)};
      const Vec3 lin = m.chain().linear_for(prev.waypoint.position_mm, q.rotary_rad,
                                            m.tools[std::size_t(path.tool)].offset_mm);
      x = lin.x();
      y = lin.y();
      z = lin.z();
      path.points.push_back(point_at(m, grid_config(x, y, z, b, c), path.tool));
    }
    for (int i = int(path.points.size()); i < points; ++i) {
      const double kind = 0.5 * (u(rng) + 1.0);
      if (kind < 0.7) {
        x += 1.5 * u(rng);
        y += 1.5 * u(rng);
        z += 0.2 * u(rng);
        b += 0.5 * u(rng);
        c += 0.5 * u(rng);
      } else if (kind < 0.9) {
        c += 5.0 + 3.0 * u(rng);
      } else {
        c += 60.0;
        x += 1.0;
      }
      path.points.push_back(point_at(m, grid_config(x, y, z, b, c), path.tool));
    }
    traj.paths.push_back(std::move(path));
  }
  return traj;
}

struct GLine {
  std::string command;            // "G0", "G1", "T1", ";..." or other first word
  std::map<char, double> words;
  std::string text;
};

//! A small independent reader for the lines this writer emits.
std::vector<GLine> read_lines(const std::string& gcode) {
  std::vector<GLine> out;
  std::istringstream in(gcode);
  std::string s;
  while (std::getline(in, s)) {
    GLine g;
    g.text = s;
    std::istringstream ws(s);
    ws >> g.command;
    if (!g.command.empty() && g.command[0] != ';') {
      std::string w;
      while (ws >> w) {
        double v = 0;
        const auto r = std::from_chars(w.data() + 1, w.data() + w.size(), v);
        EXPECT_EQ(r.ec, std::errc()) << s;
        g.words[w[0]] = v;
      }
    }
    out.push_back(std::move(g));
  }
  return out;
}

std::string write(const MachineTrajectory& t, const MachineProfile& m, WriteStats* stats = nullptr,
                  const std::vector<std::string>& header = {"maam test"}) {
  std::ostringstream out;
  const WriteStats s = write_gcode(out, t, m, header);
  if (stats) *stats = s;
  return out.str();
}

struct PlannedSegment {
  double time_s = 0;
  bool axis_limited = false;  //!< slower than the target speed because an axis cannot keep up
};

//! Planned time of every printed segment, recomputed from the trajectory.
std::vector<PlannedSegment> planned_segments(const MachineTrajectory& t, const MachineProfile& m) {
  std::vector<PlannedSegment> out;
  for (const auto& path : t.paths)
    for (std::size_t i = 1; i < path.points.size(); ++i) {
      const auto& a = path.points[i - 1];
      const auto& b = path.points[i];
      double length = (b.waypoint.position_mm - a.waypoint.position_mm).norm();
      // tcp writes the tip itself, rounded to 1e-4 mm: below 0.1 mm the writer plans on the longer
      // of the waypoint path and the written tip path (the axes here are on the grid already).
      if (m.dialect == Dialect::tcp && length < 0.1) {
        const auto snap = [](const Vec3& v) { return Vec3((v * 1e4).array().round() / 1e4); };
        length = std::max(length, (snap(b.waypoint.position_mm) - snap(a.waypoint.position_mm)).norm());
      }
      const double time = segment_time_s(a.axes, b.axes, length, m.target_speed_mm_s, m);
      out.push_back({time, time > 1.001 * length / m.target_speed_mm_s});
    }
  return out;
}

//! The firmware rules, written out again independently of feed.cpp. Values as written: mm, deg.
struct SimFirmware {
  Dialect dialect;
  const MachineProfile* machine = nullptr;  // tcp: the controller's own kinematics
  std::array<double, 5> pos{};    // X Y Z B C as written (tcp: X Y Z are the part-frame tip)
  Vec3 machine_linear_mm = Vec3::Zero();
  int tool = 0;
  double marlin_floor_mm_s = 0, marlin_travel_floor_mm_s = 0;  // Marlin's M205 S, T (default 0)
  static constexpr std::array<char, 5> kLetters{'X', 'Y', 'Z', 'B', 'C'};
  static constexpr std::array<double, 5> kMaxSpeed{133.33, 100, 100, 50, 50};  // mm/s, deg/s

  SimFirmware(Dialect d, const MachineProfile& m) : dialect(d), machine(&m) {
    // The machine starts at the zero pose; a tcp controller reports that as its tip.
    if (dialect == Dialect::tcp) {
      const Vec3 tip = m.chain().forward(AxisConfig{}, m.tools[0].offset_mm).tip_mm;
      for (int i = 0; i < 3; ++i) pos[std::size_t(i)] = tip[i];
    }
  }

  //! Non-motion lines that change what the firmware does.
  void other(const GLine& g) {
    if (g.command[0] == 'T') tool = std::stoi(g.command.substr(1));
    if (g.command == "M205" && dialect == Dialect::marlin) {
      if (g.words.count('S')) marlin_floor_mm_s = g.words.at('S');
      if (g.words.count('T')) marlin_travel_floor_mm_s = g.words.at('T');
    }
  }

  //! Time of one G0/G1 line [s]; updates the position.
  double run(const GLine& g) {
    std::array<double, 5> to = pos;
    for (int i = 0; i < 5; ++i)
      if (g.words.count(kLetters[i])) to[i] = g.words.at(kLetters[i]);
    std::array<double, 5> d{};
    for (int i = 0; i < 5; ++i) d[i] = to[i] - pos[i];
    // Axis limits act on machine axes: for tcp the controller's IK gives them from the tip.
    Vec3 linear_to(to[0], to[1], to[2]);
    if (dialect == Dialect::tcp)
      linear_to = machine->chain().linear_for(linear_to, {deg_to_rad(to[3]), deg_to_rad(to[4])},
                                              machine->tools[std::size_t(tool)].offset_mm);
    double axis_t = 0;
    for (int i = 0; i < 5; ++i) {
      const double delta = i < 3 ? linear_to[i] - machine_linear_mm[i] : d[i];
      axis_t = std::max(axis_t, std::abs(delta) / kMaxSpeed[i]);
    }
    pos = to;
    machine_linear_mm = linear_to;
    const double f = g.words.count('F') ? g.words.at('F') : 0.0;
    const double e = g.words.count('E') ? g.words.at('E') : 0.0;
    if (axis_t == 0.0) return dialect == Dialect::inverse_time ? 60.0 / f : std::abs(e) * 60.0 / f;
    const double lin = std::sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]);
    const double rot = std::sqrt(d[3] * d[3] + d[4] * d[4]);
    switch (dialect) {
      case Dialect::rs274:
        if (g.command == "G0") return axis_t;  // rapid
        return std::max((lin > 0 ? lin : rot) * 60.0 / f, axis_t);
      case Dialect::inverse_time:
        return std::max(60.0 / f, axis_t);
      case Dialect::rrf_combined:
        return std::max(std::sqrt(lin * lin + rot * rot) * 60.0 / f, axis_t);
      case Dialect::marlin: {
        // G0 moves at F like G1; feeds below the floor run at the floor.
        const double floor = e != 0.0 ? marlin_floor_mm_s : marlin_travel_floor_mm_s;
        return std::max((lin > 0 ? lin : rot) / std::max(f / 60.0, floor), axis_t);
      }
      case Dialect::tcp:
        // The tip path in the part frame is what F measures ("lin" is the tip here).
        if (g.command == "G0") return axis_t;
        return std::max((lin > 0 ? lin : rot) * 60.0 / f, axis_t);
    }
    return 0;
  }
};

void expect_firmware_runs_planned_times(Dialect dialect) {
  const MachineProfile m = reference_machine(dialect);
  const MachineTrajectory traj = random_walk(m, 7 + std::uint64_t(dialect), 5, 120);
  WriteStats stats;
  const std::string gcode = write(traj, m, &stats);
  const std::vector<PlannedSegment> planned = planned_segments(traj, m);

  SimFirmware fw(dialect, m);
  std::size_t seg = 0;
  double total = 0;
  std::size_t axis_limited = 0;
  std::size_t rotary_only = 0;
  for (const GLine& g : read_lines(gcode)) {
    if (g.command.empty() || g.command[0] == ';') continue;
    if (g.command != "G0" && g.command != "G1") {
      fw.other(g);
      continue;
    }
    const auto before = fw.pos;
    const double t = fw.run(g);
    total += t;
    const bool extruding = g.words.count('E') && g.words.at('E') > 0 && before != fw.pos;
    if (!extruding) continue;
    ASSERT_LT(seg, planned.size());
    // F has three decimals: the only difference allowed is what rounding F by 0.0005 makes.
    const double f_rounding = 0.0005 / g.words.at('F');
    EXPECT_NEAR(t, planned[seg].time_s, 1.01 * f_rounding * planned[seg].time_s + 1e-12)
        << "segment " << seg << ": " << g.text;
    if (planned[seg].axis_limited) ++axis_limited;
    if (before[0] == fw.pos[0] && before[1] == fw.pos[1] && before[2] == fw.pos[2]) ++rotary_only;
    ++seg;
  }
  EXPECT_EQ(seg, planned.size());
  EXPECT_EQ(seg, stats.extruding_segments);
  // The walk must exercise the special cases, or the test proves little.
  EXPECT_GT(axis_limited, 10u);
  // With tcp words the tip moves whenever the part turns under the nozzle: no rotary-only lines.
  if (dialect != Dialect::tcp) {
    EXPECT_GT(rotary_only, 10u);
  }
  EXPECT_NEAR(total, stats.planned_time_s, 1e-4 * stats.planned_time_s);
}

TEST(GcodeWriter, Rs274FirmwareRunsEachSegmentInPlannedTime) { expect_firmware_runs_planned_times(Dialect::rs274); }
TEST(GcodeWriter, InverseTimeFirmwareRunsEachSegmentInPlannedTime) {
  expect_firmware_runs_planned_times(Dialect::inverse_time);
}
TEST(GcodeWriter, RrfCombinedFirmwareRunsEachSegmentInPlannedTime) {
  expect_firmware_runs_planned_times(Dialect::rrf_combined);
}
TEST(GcodeWriter, MarlinFirmwareRunsEachSegmentInPlannedTime) { expect_firmware_runs_planned_times(Dialect::marlin); }
TEST(GcodeWriter, TcpControllerRunsEachSegmentInPlannedTime) { expect_firmware_runs_planned_times(Dialect::tcp); }

// A high Marlin floor: segments whose feed falls below it run faster than the target allows, and
// the writer's planned time says so instead of claiming the slower plan.
TEST(GcodeWriter, MarlinFloorIsWrittenAndPlannedWith) {
  MachineProfile m = reference_machine(Dialect::marlin);
  m.min_feedrate_mm_s = 19.0;
  m.min_travel_feedrate_mm_s = 30.0;
  const MachineTrajectory traj = random_walk(m, 11, 3, 150);
  WriteStats stats;
  const std::string gcode = write(traj, m, &stats);
  EXPECT_NE(gcode.find("\nM205 S19.000 T30.000\n"), std::string::npos);
  const std::vector<PlannedSegment> planned = planned_segments(traj, m);
  SimFirmware fw(Dialect::marlin, m);
  double total = 0;
  std::size_t seg = 0, floored = 0;
  for (const GLine& g : read_lines(gcode)) {
    if (g.command.empty() || g.command[0] == ';') continue;
    if (g.command != "G0" && g.command != "G1") {
      fw.other(g);
      continue;
    }
    const auto before = fw.pos;
    const double t = fw.run(g);
    total += t;
    if (!(g.words.count('E') && g.words.at('E') > 0 && before != fw.pos)) continue;
    ASSERT_LT(seg, planned.size());
    EXPECT_LE(t, planned[seg].time_s * (1 + 1e-4)) << g.text;  // the floor only ever speeds up
    if (t < planned[seg].time_s * (1 - 1e-3)) ++floored;
    ++seg;
  }
  EXPECT_DOUBLE_EQ(fw.marlin_floor_mm_s, 19.0);
  EXPECT_GT(floored, 10u);
  EXPECT_NEAR(total, stats.planned_time_s, 1e-4 * stats.planned_time_s);
}

TEST(GcodeWriter, SegmentFilamentIsBeadVolumeOverFilamentSection) {
  MachineProfile m = reference_machine(Dialect::rs274);
  m.extrusion_multiplier = 1.1;
  Waypoint a, b;
  a.position_mm = Vec3(0, 0, 0);
  b.position_mm = Vec3(3, 4, 0);
  a.thickness_mm = 0.2;
  b.thickness_mm = 0.4;
  a.width_mm = 0.6;
  b.width_mm = 0.8;
  const double volume = 1.1 / 4 * 0.6 * 1.4 * 5;
  EXPECT_NEAR(segment_filament_mm(a, b, m), volume / (kPi * 1.75 * 1.75 / 4), 1e-12);
  EXPECT_EQ(segment_filament_mm(a, a, m), 0.0);
}

TEST(GcodeWriter, PreambleOrderAndDialectModes) {
  MachineProfile m = reference_machine(Dialect::rs274);
  m.start_gcode = {"G28", "M104 S210"};
  m.end_gcode = {"M104 S0", "M2"};
  const MachineTrajectory traj = random_walk(m, 1, 1, 5);
  const auto lines = read_lines(write(traj, m, nullptr, {"first", "second"}));
  ASSERT_GT(lines.size(), 10u);
  EXPECT_EQ(lines[0].text, "; first");
  EXPECT_EQ(lines[1].text, "; second");
  EXPECT_EQ(lines[2].text, "G28");
  EXPECT_EQ(lines[3].text, "M104 S210");
  EXPECT_EQ(lines[4].text, "G90");
  EXPECT_EQ(lines[5].text, "M83");
  EXPECT_EQ(lines[6].text, "G94");
  EXPECT_EQ(lines[lines.size() - 2].text, "M104 S0");
  EXPECT_EQ(lines.back().text, "M2");

  m.dialect = Dialect::inverse_time;
  const auto g93 = read_lines(write(traj, m));
  EXPECT_EQ(g93[5].text, "G93");
  for (const auto& g : g93) {
    EXPECT_NE(g.command, "G0") << "G93 output travels with G1";
    if (g.command == "G1") {
      EXPECT_TRUE(g.words.count('F')) << g.text;
    }
  }
}

TEST(GcodeWriter, EveryMoveCarriesAllAxesAndF) {
  const MachineProfile m = reference_machine(Dialect::rs274);
  WriteStats stats;
  const std::string gcode = write(random_walk(m, 3, 5, 40), m, &stats);
  std::size_t lines = 0, extruding = 0;
  for (const auto& g : read_lines(gcode)) {
    ++lines;
    if (g.command != "G0" && g.command != "G1") continue;
    ASSERT_TRUE(g.words.count('F')) << g.text;
    EXPECT_GT(g.words.at('F'), 0.0) << g.text;
    const bool e_only = g.words.size() == 2 && g.words.count('E');
    if (!e_only) {
      for (char c : {'X', 'Y', 'Z', 'B', 'C'}) EXPECT_TRUE(g.words.count(c)) << g.text;
    }
    if (g.words.count('E') && g.words.at('E') > 0 && !e_only) ++extruding;
  }
  EXPECT_EQ(lines, stats.lines);
  EXPECT_EQ(extruding, stats.extruding_segments);
  EXPECT_EQ(stats.extruding_segments, 5u * 39u);
}

TEST(GcodeWriter, LayersToolsAndTravels) {
  const MachineProfile m = reference_machine(Dialect::rs274);
  WriteStats stats;
  const auto lines = read_lines(write(random_walk(m, 5, 5, 10), m, &stats));
  std::vector<std::string> marks;
  for (const auto& g : lines)
    if (g.text.rfind(";LAYER", 0) == 0 || (!g.command.empty() && g.command[0] == 'T')) marks.push_back(g.text);
  // Paths: layer 0 (two, the second after a break), layer 1 (tool 0, then tool 1), layer 2.
  const std::vector<std::string> expected = {";LAYER:0", ";LAYER_NAME:0", "T0 M6", ";LAYER:1", ";LAYER_NAME:1",
                                             "T1 M6", ";LAYER:2", ";LAYER_NAME:2S", "T0 M6"};
  EXPECT_EQ(marks, expected);
  EXPECT_EQ(stats.tool_changes, 2u);
  EXPECT_EQ(stats.travels, 5u);

  MachineProfile rrf = reference_machine(Dialect::rrf_combined);
  const std::string text = write(random_walk(rrf, 5, 5, 10), rrf);
  EXPECT_NE(text.find("\nT1\n"), std::string::npos);  // RepRapFirmware changes tools on T alone
}

TEST(GcodeWriter, RelativeExtrusionEqualsSegmentFilament) {
  const MachineProfile m = reference_machine(Dialect::rs274);
  const MachineTrajectory traj = random_walk(m, 11, 3, 200);
  WriteStats stats;
  const auto lines = read_lines(write(traj, m, &stats));
  std::vector<double> written;
  for (const auto& g : lines)
    if (g.command == "G1" && g.words.count('E') && g.words.count('X')) written.push_back(g.words.at('E'));
  std::vector<double> expected;
  for (const auto& path : traj.paths)
    for (std::size_t i = 1; i < path.points.size(); ++i)
      expected.push_back(segment_filament_mm(path.points[i - 1].waypoint, path.points[i].waypoint, m));
  ASSERT_EQ(written.size(), expected.size());
  double sum_written = 0, sum_expected = 0;
  for (std::size_t i = 0; i < written.size(); ++i) {
    // Within one unit of the last written digit; rounding remainders carry to the next move.
    EXPECT_NEAR(written[i], expected[i], 1.0001e-5) << i;
    sum_written += written[i];
    sum_expected += expected[i];
  }
  EXPECT_NEAR(sum_written, sum_expected, 1e-5);
  EXPECT_NEAR(stats.filament_mm, sum_written, 1e-9);
}

// LinuxCNC drives the extruder as an axis of its own: the same extrusion as absolute positions of
// that axis, no M82/M83 and no E word, and no line longer than it reads.
TEST(GcodeWriter, LinuxcncWritesTheExtruderAsAnAbsoluteAxis) {
  const MachineProfile generic = reference_machine(Dialect::inverse_time);
  MachineProfile lcnc = generic;
  lcnc.controller = Controller::linuxcnc;
  lcnc.extruder_letter = 'A';
  const MachineTrajectory traj = random_walk(generic, 17, 4, 150);
  const std::vector<std::string> header{"maam test", "command: " + std::string(600, 'x')};
  const std::string g_text = write(traj, generic, nullptr, header);
  const std::string l_text = write(traj, lcnc, nullptr, header);
  std::vector<double> amounts;  // the generic file's relative E, line by line
  for (const GLine& g : read_lines(g_text))
    if (g.words.count('E')) amounts.push_back(g.words.at('E'));
  std::vector<double> positions;  // the LinuxCNC file's A, line by line
  std::size_t comment_lines = 0;
  for (const GLine& g : read_lines(l_text)) {
    EXPECT_LE(g.text.size(), 252u) << g.text.substr(0, 40);
    EXPECT_EQ(g.words.count('E'), 0u) << g.text;
    EXPECT_NE(g.command, "M83");
    EXPECT_NE(g.command, "M82");
    if (g.text.starts_with("; ")) ++comment_lines;
    if (g.words.count('A')) positions.push_back(g.words.at('A'));
  }
  EXPECT_EQ(comment_lines, 4u);  // the 600 characters take three lines
  ASSERT_GT(amounts.size(), 400u);
  // Every extruder position is where the generic file's E has summed to by then (the LinuxCNC file
  // may join segments into one line, never split or reorder them), and both end at the same total.
  std::size_t k = 0;
  double sum = 0.0;
  for (double p : positions) {
    while (k < amounts.size() && std::abs(sum - p) > 1e-9) sum += amounts[k++];
    EXPECT_NEAR(sum, p, 1e-9) << "extruder position " << p << " is no sum of the generic file's E";
  }
  while (k < amounts.size()) sum += amounts[k++];
  ASSERT_FALSE(positions.empty());
  EXPECT_NEAR(positions.back(), sum, 1e-9);
  std::istringstream g_in(g_text), l_in(l_text);
  const ExecutionStats g_run = execute_gcode(g_in, generic), l_run = execute_gcode(l_in, lcnc);
  EXPECT_LE(l_run.extruding_segments, g_run.extruding_segments);
  EXPECT_NEAR(l_run.filament_mm, g_run.filament_mm, 1e-6);
  // Lines LinuxCNC plans to stop after get the feed it holds there: never faster than the other's.
  EXPECT_GE(l_run.print_time_s, g_run.print_time_s * (1.0 - 1e-6));
  EXPECT_LT(l_run.print_time_s, 2.0 * g_run.print_time_s);
  EXPECT_GT(l_run.filament_mm, 10.0);
}

TEST(GcodeWriter, ByteIdenticalAndLocaleIndependent) {
  const MachineProfile m = reference_machine(Dialect::tcp);
  const MachineTrajectory traj = random_walk(m, 13, 4, 100);
  const std::string a = write(traj, m);
  const std::string b = write(traj, m);
  EXPECT_EQ(a, b);
  EXPECT_EQ(a.find(','), std::string::npos);
  // A comma-decimal locale, where installed, must not change a byte.
  if (std::setlocale(LC_ALL, "de_DE.UTF-8") != nullptr) {
    EXPECT_EQ(write(traj, m), a);
    std::setlocale(LC_ALL, "C");
  }
}

TEST(GcodeWriter, NoNegativeZero) {
  const MachineProfile m = reference_machine(Dialect::rs274);
  MachineTrajectory traj;
  TrajectoryPath path;
  for (int i = 0; i < 4; ++i) {
    AxisConfig q;
    q.linear_mm = Vec3(-1e-7, -4e-5, 10.0 + i);
    q.rotary_rad = {-1e-9, -deg_to_rad(4e-5)};
    path.points.push_back(point_at(m, q, 0));
  }
  traj.paths.push_back(path);
  const std::string text = write(traj, m);
  EXPECT_EQ(text.find("-0.0000 "), std::string::npos) << text;
  EXPECT_EQ(text.find("-0.0000\n"), std::string::npos) << text;
  EXPECT_NE(text.find("X0.0000 Y0.0000"), std::string::npos) << text;
  for (const auto& g : read_lines(text))
    for (const auto& [letter, v] : g.words)
      if (v == 0.0) {
        EXPECT_EQ(g.text.find(std::string(1, letter) + "-"), std::string::npos) << g.text;
      }
}

TEST(GcodeWriter, TravelRetractsLiftsAlongTheNozzleAndReturns) {
  MachineProfile m = reference_machine(Dialect::rs274);
  m.travel.lift_mm = 3.0;
  m.travel.retract_mm = 0.8;
  const MachineTrajectory traj = random_walk(m, 17, 2, 20);  // path 1 resumes after a break
  const auto lines = read_lines(write(traj, m));
  const KinematicChain chain = m.chain();
  const auto& last = traj.paths[0].points.back();
  // Locate the retraction after the first path.
  std::size_t i = 0;
  int retracts = 0;
  for (; i < lines.size(); ++i)
    if (lines[i].command == "G1" && lines[i].words.count('E') && lines[i].words.at('E') < 0 && ++retracts == 1) break;
  ASSERT_LT(i + 1, lines.size());
  EXPECT_DOUBLE_EQ(lines[i].words.at('E'), -0.8);
  const GLine& lift = lines[i + 1];
  ASSERT_EQ(lift.command, "G0");
  AxisConfig q;
  q.linear_mm = Vec3(lift.words.at('X'), lift.words.at('Y'), lift.words.at('Z'));
  q.rotary_rad = {deg_to_rad(lift.words.at('B')), deg_to_rad(lift.words.at('C'))};
  const Vec3 expected = last.waypoint.position_mm + 3.0 * last.waypoint.orientation;
  EXPECT_LT((chain.forward(q, Vec3::Zero()).tip_mm - expected).norm(), 1e-3);
  // The break resumes on the same waypoint: the last travel lands on it and unretracts.
  std::size_t unretract = i + 2;
  while (unretract < lines.size() && !(lines[unretract].words.count('E') && lines[unretract].words.size() == 2))
    ++unretract;
  ASSERT_LT(unretract, lines.size());
  EXPECT_DOUBLE_EQ(lines[unretract].words.at('E'), 0.8);
  const GLine& landing = lines[unretract - 1];
  const auto& resume = traj.paths[1].points.front();
  EXPECT_NEAR(landing.words.at('X'), resume.axes.linear_mm.x(), 1e-9);
  EXPECT_NEAR(landing.words.at('C'), rad_to_deg(resume.axes.rotary_rad[1]), 1e-9);
}

TEST(GcodeWriter, LargeReorientationRisesToSafeZ) {
  MachineProfile m = reference_machine(Dialect::rs274);
  m.travel.safe_z_mm = 120.0;
  const MachineTrajectory traj = random_walk(m, 19, 3, 10);  // path 2 starts 70 deg further in C
  const auto lines = read_lines(write(traj, m));
  const double c_end = rad_to_deg(traj.paths[1].points.back().axes.rotary_rad[1]);
  const double c_next = rad_to_deg(traj.paths[2].points.front().axes.rotary_rad[1]);
  bool rose = false, turned_high = false;
  for (std::size_t i = 1; i < lines.size(); ++i) {
    const GLine& g = lines[i];
    if (g.command != "G0" || g.words.at('Z') != 120.0) continue;
    if (std::abs(g.words.at('C') - c_end) < 1e-3) rose = true;
    if (rose && std::abs(g.words.at('C') - c_next) < 1e-3) turned_high = true;
  }
  EXPECT_TRUE(rose);
  EXPECT_TRUE(turned_high);
}

TEST(GcodeWriter, WritesEverySegmentOfALargeTrajectory) {
  // Its speed is measured by bench/kernels_bench.cpp (BM_WriteGcode), not here.
  const MachineProfile m = reference_machine(Dialect::rs274);
  const MachineTrajectory traj = random_walk(m, 23, 30, 10000);
  std::ostringstream out;
  const WriteStats stats = write_gcode(out, traj, m, {});
  EXPECT_EQ(stats.extruding_segments, 30u * 9999u);
  const std::string text = out.str();
  EXPECT_EQ(stats.lines, std::size_t(std::count(text.begin(), text.end(), '\n')));
}

}  // namespace
}  // namespace maam
