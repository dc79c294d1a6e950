// The tool-vector G-code dialect: the reader's modal state, and the converter's promises — the
// output does not depend on the chunking, bad lines become comments, nothing is lost.
#include <gtest/gtest.h>

#include <fmt/format.h>

#include <array>
#include <cmath>
#include <random>
#include <sstream>

#include "maam/fixtures/sample_shapes.hpp"
#include "maam/gcode/gcode_executor.hpp"
#include "maam/gcode/output_check.hpp"
#include "maam/io/toolpath_gcode_reader.hpp"
#include "maam/toolpath_gcode_converter.hpp"
#include "test_machines.hpp"

namespace maam {
namespace {

std::string dome_dialect() {
  SampleModel dome = make_dome({});
  for (Layer& l : dome.job.layers)
    for (Toolpath& p : l.toolpaths)
      for (Waypoint& w : p.waypoints) w.thickness_mm = 0.3;
  return write_toolpath_gcode(dome.job, 1.75, 1200.0);
}

std::vector<std::size_t> layer_starts(const std::string& text) {
  std::vector<std::size_t> cuts;
  for (std::size_t p = text.find(";LAYER:"); p != std::string::npos; p = text.find(";LAYER:", p + 1))
    if (p == 0 || text[p - 1] == '\n') cuts.push_back(p);
  return cuts;
}

//! The dome's text with every position moved by `shift` (a host writing bed coordinates).
std::string shifted_dome_dialect(const Vec3& shift) {
  SampleModel dome = make_dome({});
  for (Layer& l : dome.job.layers)
    for (Toolpath& p : l.toolpaths)
      for (Waypoint& w : p.waypoints) {
        w.thickness_mm = 0.3;
        w.position_mm += shift;
      }
  return write_toolpath_gcode(dome.job, 1.75, 1200.0);
}

TEST(ToolpathGcodeConverter, BedCoordinatesArePrintedWhereThePartFrameWouldBe) {
  const MachineProfile profile = test::reference_machine();
  const HostSettings bed = read_host_settings({{"machine_width", "200"}, {"machine_depth", "180"}});
  const Vec3 offset = host_offset_mm(bed, profile);
  ToolpathGcodeConverter c(profile, PlannerSettings::from_profile(profile), std::nullopt, bed);
  const std::string out = c.convert(shifted_dome_dialect(-offset));
  EXPECT_NE(out.find("\n; maam: the host's bed coordinates X100.000 Y90.000 Z0"), std::string::npos);
  EXPECT_EQ(c.report().skipped_segments, 0u);
  // Re-read under the profile, every segment ends where the part-frame dome puts it.
  const PrintJob dome = read_toolpath_gcode(dome_dialect());
  std::istringstream in(out);
  ExecutionOptions keep;
  keep.keep_segments = true;
  const ExecutionStats e = execute_gcode(in, profile, keep);
  std::size_t k = 0;
  double worst = 0.0;
  for (const Layer& l : dome.layers)
    for (const Toolpath& p : l.toolpaths)
      for (std::size_t i = 1; i < p.waypoints.size(); ++i, ++k) {
        ASSERT_LT(k, e.segments.size());
        worst = std::max(worst, (e.segments[k].to_mm - p.waypoints[i].position_mm).norm());
      }
  EXPECT_EQ(k, e.extruding_segments);
  EXPECT_LT(worst, 2e-3);
}

TEST(ToolpathGcodeConverter, ACallPastItsDeadlineIsAbandonedAndTheNextStartsFromAnUnknownPose) {
  const std::string text = dome_dialect();
  const MachineProfile profile = test::reference_machine();
  const PlannerSettings settings = PlannerSettings::from_profile(profile);
  const std::vector<std::size_t> cuts = layer_starts(text);
  ASSERT_GT(cuts.size(), 3u);
  ToolpathGcodeConverter c(profile, settings);
  const std::string first = c.convert(std::string_view(text).substr(0, cuts[1]));
  EXPECT_THROW(c.convert(std::string_view(text).substr(cuts[1], cuts[2] - cuts[1]), deadline_in(0.0)), BudgetExceeded);
  EXPECT_EQ(c.report().budget_exceeded, 1u);
  EXPECT_EQ(c.layer(), 1) << "the abandoned chunk's lines were read on";
  const std::string third = c.convert(std::string_view(text).substr(cuts[2], cuts[3] - cuts[2]));
  std::istringstream in(third);
  std::string line;
  while (std::getline(in, line) && !line.starts_with("G0") && !line.starts_with("G1")) {}
  for (const char* axis : {"X", "Y", "Z", "B", "C"})
    EXPECT_NE(line.find(std::string(" ") + axis), std::string::npos) << "the first move after it, " << line << ", lacks " << axis;
  EXPECT_NO_THROW(c.convert(std::string_view(text).substr(cuts[3]), deadline_in(600.0)));
}

TEST(ToolpathGcodeConverter, ThePlannedPrintTimeFollowsTheHostsLastLine) {
  const MachineProfile profile = test::reference_machine();
  ToolpathGcodeConverter c(profile, PlannerSettings::from_profile(profile));
  std::string text = dome_dialect();  // the dialect's file has Cura's header and last line
  const std::size_t time_line = text.find("\n;TIME:0\n");
  ASSERT_NE(time_line, std::string::npos);
  text.replace(time_line, 9, "\n;TIME:42\n");
  const std::string out = c.convert(text);
  const double planned = c.report().planned_time_s;
  ASSERT_GT(planned, 0.0);
  ASSERT_TRUE(c.report().host_estimate_s.has_value());
  EXPECT_DOUBLE_EQ(*c.report().host_estimate_s, 42.0);
  EXPECT_NE(out.find(fmt::format(";End of Gcode\n; maam: planned print time {:.0f} s (the host's estimate for its own "
                                 "motion: 42 s)\n", planned)),
            std::string::npos);
  // Planned feeds, re-read without acceleration: the executor's time is of the same motion.
  std::istringstream again(out);
  const ExecutionStats e = execute_gcode(again, profile);
  EXPECT_NEAR(e.print_time_s, planned, 0.05 * planned);
}

TEST(ToolpathGcodeReader, KeepsModalOrientationAndExtrusionAmounts) {
  ToolpathGcodeReader r;
  EXPECT_EQ(r.read(";LAYER:4").layer, 4);
  ToolpathLine a = r.read("G1 X1 Y0 Z0 I0 J0 K2 E1.5 F600");
  EXPECT_EQ(a.kind, ToolpathLineKind::move);
  EXPECT_TRUE(a.has_orientation_word);
  EXPECT_NEAR(a.orientation.z(), 1.0, 1e-12);
  EXPECT_DOUBLE_EQ(a.e_amount_mm, 1.5);  // M82 from the start: absolute
  ToolpathLine b = r.read("G1 X2 I1 E2");
  EXPECT_NEAR(b.orientation.x(), 1.0, 1e-12) << "absent components of a written vector are zero";
  EXPECT_DOUBLE_EQ(b.e_amount_mm, 0.5);
  EXPECT_EQ(b.e_text, "2");
  ToolpathLine c = r.read("G1 X3 E2.25");
  EXPECT_NEAR(c.orientation.x(), 1.0, 1e-12) << "I J K are modal";
  EXPECT_DOUBLE_EQ(c.e_amount_mm, 0.25);
  r.read("M83");
  r.read("G92 E0");
  EXPECT_DOUBLE_EQ(r.read("G1 X4 E0.25").e_amount_mm, 0.25);
  EXPECT_DOUBLE_EQ(r.read("G1 X4 Y0").feed_mm_min, 600.0);
  EXPECT_EQ(r.read("M104 S200 ; heat").kind, ToolpathLineKind::other);
  EXPECT_EQ(r.read("G1 Xabc").kind, ToolpathLineKind::malformed);
  EXPECT_EQ(r.read("G1 X1 I0 J0 K0").kind, ToolpathLineKind::malformed);
  EXPECT_EQ(r.read("G2 X1 Y1 I1 J0").kind, ToolpathLineKind::malformed);
  EXPECT_NEAR(r.position().x(), 4.0, 1e-12) << "a malformed line does not move the tip";
  r.read("G91");
  EXPECT_EQ(r.read("G1 Z5").kind, ToolpathLineKind::relative_move);
}

// Fuzzing (fuzz/toolpath_gcode_converter_fuzz) found a line of axis words alone, the modal G1,
// passed on unchanged: a firmware would move the machine axes by its part-frame numbers.
TEST(ToolpathGcodeReader, LinesAFirmwareRunsAsMovesAreNotPassedOn) {
  ToolpathGcodeReader r;
  for (const char* line : {" X2.5111 Y-13.25 Z0.) E0.10231", "X10 Y10", "E5", "G1 X5 (a comment)", "(first) G0 X1",
                           "G90 G1 X5", "N10 G1 X5"})
    EXPECT_EQ(r.read(line).kind, ToolpathLineKind::malformed) << line;
  for (const char* line : {"G53 G0 Z0", "M104 S200 (heat)", "F1200", "G28 X0 Y0", "M201 X3000 Y3000", "T1 ; tool",
                           "; X10 Y10"})
    EXPECT_EQ(r.read(line).kind, ToolpathLineKind::other) << line;
  EXPECT_NEAR(r.position().norm(), 0.0, 1e-12) << "none of them moves the tip";
}

TEST(ToolpathGcode, WriterAndReaderRoundTrip) {
  const SampleModel dome = make_dome({});
  const PrintJob back = read_toolpath_gcode(dome_dialect());
  std::size_t toolpaths = 0;
  for (const Layer& l : dome.job.layers) toolpaths += l.toolpaths.size();
  ASSERT_EQ(back.waypoint_count(), dome.job.waypoint_count());
  EXPECT_EQ(back.layers.size(), toolpaths);
  EXPECT_LT((back.layers.back().toolpaths.back().waypoints.back().position_mm -
             dome.job.layers.back().toolpaths.back().waypoints.back().position_mm).norm(), 1e-4);
}

TEST(ToolpathGcodeConverter, OutputDoesNotDependOnTheChunking) {
  const std::string text = dome_dialect();
  const MachineProfile profile = test::reference_machine();
  const PlannerSettings settings = PlannerSettings::from_profile(profile);
  const std::string whole = ToolpathGcodeConverter(profile, settings).convert(text);
  const std::vector<std::size_t> cuts = layer_starts(text);
  ASSERT_GT(cuts.size(), 3u);
  std::mt19937 rng(7);
  for (int trial = 0; trial < 4; ++trial) {
    ToolpathGcodeConverter c(profile, settings);
    std::string joined;
    std::size_t from = 0;
    for (std::size_t cut : cuts) {
      if (cut == 0 || rng() % 3 == 0) continue;  // merge some layers into one chunk
      joined += c.convert(std::string_view(text).substr(from, cut - from));
      if (rng() % 2) joined += c.convert("");   // engines send empty flushes
      from = cut;
    }
    joined += c.convert(std::string_view(text).substr(from));
    EXPECT_EQ(joined, whole) << "trial " << trial;
  }
}

TEST(ToolpathGcodeConverter, EverySegmentIsPrintedWhereTheInputPutIt) {
  const std::string text = dome_dialect();
  const MachineProfile profile = test::reference_machine();
  ToolpathGcodeConverter c(profile, PlannerSettings::from_profile(profile));
  const std::string out = c.convert(text);
  const PrintJob job = read_toolpath_gcode(text);
  std::istringstream in(out);
  ExecutionOptions keep;
  keep.keep_segments = true;
  const ExecutionStats e = execute_gcode(in, profile, keep);
  std::size_t expected = 0;
  for (const Layer& l : job.layers)
    for (const Toolpath& p : l.toolpaths) expected += p.waypoints.size() - 1;
  EXPECT_EQ(c.report().skipped_segments, 0u);
  ASSERT_EQ(e.extruding_segments, expected);
  std::size_t k = 0;
  double worst = 0.0;
  for (const Layer& l : job.layers)
    for (const Toolpath& p : l.toolpaths)
      for (std::size_t i = 1; i < p.waypoints.size(); ++i, ++k)
        worst = std::max(worst, (e.segments[k].to_mm - p.waypoints[i].position_mm).norm());
  EXPECT_LT(worst, 2e-3);
  EXPECT_LE(e.out_of_band_share(), 0.005);
}

TEST(ToolpathGcodeConverter, VerticalInputGivesValidMachineGcodeAndSaysSo) {
  std::string text = "M83\n;LAYER:0\nG0 X0 Y0 Z0.2\n";
  for (int i = 1; i < 30; ++i) text += "G1 X" + std::to_string(i) + " Y" + std::to_string(i % 4) + " E0.04 F1500\n";
  const MachineProfile profile = test::reference_machine();
  ToolpathGcodeConverter c(profile, PlannerSettings::from_profile(profile));
  const std::string out = c.convert(text);
  EXPECT_NE(out.find("vertical nozzle"), std::string::npos);
  std::istringstream in(out);
  const ExecutionStats e = execute_gcode(in, profile);
  EXPECT_EQ(e.extruding_segments, 29u);
  EXPECT_NEAR(e.filament_mm, 29 * 0.04, 1e-9) << "E is the host's amount, unchanged";
}

TEST(ToolpathGcodeConverter, BadLinesBecomeCommentsAndTheRestIsConverted) {
  const std::string text = "M83\n;LAYER:0\nG0 X0 Y0 Z0.2\nG1 X1 E0.1\nG1 Xnope E0.1\nG1 X2 I0 J0 K0\nG1 X3 E0.1\n";
  const MachineProfile profile = test::reference_machine();
  ToolpathGcodeConverter c(profile, PlannerSettings::from_profile(profile));
  std::string out;
  ASSERT_NO_THROW(out = c.convert(text));
  EXPECT_NE(out.find("; maam: layer 0: not used (word X needs a number, got 'nope'): G1 Xnope E0.1"), std::string::npos);
  EXPECT_NE(out.find("zero-length nozzle vector"), std::string::npos);
  std::istringstream in(out);
  EXPECT_NO_THROW(execute_gcode(in, profile)) << out;
  EXPECT_EQ(c.report().notes.size(), 3u);  // two bad lines and the vertical-nozzle note
}

// Fuzzing found host lines the output check refuses (here a chunk cut inside a move line) passed on,
// so the whole chunk failed as a planner bug: they become notes, what the converter writes passes.
TEST(ToolpathGcodeConverter, HostLinesTheOutputCheckRefusesBecomeNotes) {
  const MachineProfile profile = test::reference_machine();
  ToolpathGcodeConverter c(profile, PlannerSettings::from_profile(profile));
  std::string out = c.convert("M83\n;LAYER:0\nG0 X0 Y0 Z0.2\nG1 X1 E0.1\nG1");
  out += c.convert(" X2.5111 Y-13.25 Z0.) E0.10231\nT5\nG4 P1 (unclosed\nhello\nM92 Z400\nG91\nG1 Xinf\nG1 Z1\nG90\nM84 X Y E\n");
  const OutputCheck check = check_output_gcode(out, c.profile());
  EXPECT_TRUE(check.ok()) << check.summary() << "\n" << out;
  EXPECT_NE(out.find("; maam: layer 0: not passed on (tool T5: the machine has tools 0 to 1): T5\n"), std::string::npos);
  EXPECT_NE(out.find("not passed on (a comment in parentheses does not close): G4 P1 (unclosed"), std::string::npos);
  EXPECT_NE(out.find("\nM92 Z400\n"), std::string::npos) << "M92's Z is a parameter: passed on";
  EXPECT_NE(out.find("\nG1 Z1\n"), std::string::npos) << "a relative move passes through";
  EXPECT_NE(out.find("\nM84 X Y E\n"), std::string::npos) << "motors off by axis: flags, passed on";
  std::size_t not_passed = 0, not_used = 0;
  for (const ConverterNote& n : c.report().notes) {
    not_passed += n.message.starts_with("not passed on");
    not_used += n.message.starts_with("not used");
  }
  EXPECT_EQ(not_passed, 3u) << "T5, the unclosed comment, hello";
  EXPECT_EQ(not_used, 2u) << "the cut line's second half, G1 Xinf";
}

TEST(ToolpathGcodeConverter, AbsoluteExtrusionIsKeptAndSkippedSegmentsResetTheCounter) {
  // Y beyond the reference machine's travel: unreachable, so those segments are skipped.
  const std::string text = "M82\n;LAYER:0\nG0 X0 Y0 Z0.2\nG1 X1 E1\nG1 X1 Y900 E2\nG1 X2 Y900 E3\nG0 X0 Y0\nG1 X1 E4\n";
  const MachineProfile profile = test::reference_machine();
  ToolpathGcodeConverter c(profile, PlannerSettings::from_profile(profile));
  const std::string out = c.convert(text);
  EXPECT_GE(c.report().skipped_segments, 2u);
  EXPECT_NE(out.find("segment not printed"), std::string::npos);
  EXPECT_NE(out.find("G92 E3"), std::string::npos) << out;
  EXPECT_NE(out.find(" E4"), std::string::npos);
}

// G90 makes E absolute again on Marlin and the firmwares that follow it: after the G90 of our
// preamble the host's extrusion mode is restated, so a relative-E slice still extrudes everywhere.
// And the machine is not assumed to stand at B0 C0: the first move names every axis.
TEST(ToolpathGcodeConverter, PreambleRestatesTheExtrusionModeAndTheFirstMoveNamesEveryAxis) {
  for (const char* mode : {"M83", "M82"}) {
    const bool relative = std::string_view(mode) == "M83";
    const std::string text = std::string(mode) + "\nG92 E0\n;LAYER:0\nG0 X10 Y10 Z0.2\nG1 X20 Y10 E" + (relative ? "0.5" : "0.5") +
                             "\nG1 X20 Y20 E" + (relative ? "0.5" : "1") + "\n";
    const MachineProfile profile = test::reference_machine(Dialect::marlin);
    ToolpathGcodeConverter c(profile, PlannerSettings::from_profile(profile));
    const std::string out = c.convert(text);
    EXPECT_NE(out.find(std::string("G90\n") + mode + "\n"), std::string::npos) << mode << ":\n" << out;
    std::istringstream lines(out);
    std::string first_move;
    for (std::string line; std::getline(lines, line);)
      if ((line.starts_with("G0 ") || line.starts_with("G1 ")) && line.find(" X") != std::string::npos) {
        first_move = line;
        break;
      }
    for (const char* word : {" X", " Y", " Z", " B", " C"})
      EXPECT_NE(first_move.find(word), std::string::npos) << mode << ": " << word << " missing from " << first_move;
    std::istringstream in(out);
    const ExecutionStats e = execute_gcode(in, profile);
    EXPECT_EQ(e.extruding_segments, 2u) << mode;
    EXPECT_NEAR(e.filament_mm, 1.0, 1e-9) << mode;
  }
}

// Through a LinuxCNC profile the host's E becomes the extruder axis, absolute; the host's
// M82/M83/G92 E lines go (with one note), and the machine extrudes what the host asked for.
TEST(ToolpathGcodeConverter, LinuxcncGetsTheExtruderAxisAbsoluteFromEitherHostMode) {
  for (const char* mode : {"M83", "M82"}) {
    const bool relative = std::string_view(mode) == "M83";
    // Absolute host E restarts at 0 after G92 E0: the axis must not.
    const std::string text = std::string(mode) + "\nG92 E0\n;LAYER:0\nG0 X0 Y0 Z0.2\nG1 X1 E" + (relative ? "0.5" : "0.5") +
                             "\nG1 X2 E" + (relative ? "0.5" : "1") + "\nG92 E0\nG1 X3 E0.5\n;LAYER:1\nG0 X0 Y1 Z0.4\nG1 X2 Y1 E" +
                             (relative ? "1" : "1.5") + "\n";
    MachineProfile profile = test::reference_machine(Dialect::inverse_time);
    profile.controller = Controller::linuxcnc;
    profile.extruder_letter = 'A';
    ToolpathGcodeConverter c(profile, PlannerSettings::from_profile(profile));
    const std::string out = c.convert(text);
    std::istringstream lines(out);
    double a_last = 0.0;
    std::size_t notes = 0;
    for (std::string line; std::getline(lines, line);) {
      const std::string code = line.substr(0, line.find(';'));
      EXPECT_EQ(code.find('E'), std::string::npos) << mode << ": " << line;
      EXPECT_EQ(code.find("M8"), std::string::npos) << mode << ": " << line;
      if (line.find("M82/M83/G92 E left out") != std::string::npos) ++notes;
      if (const std::size_t p = code.find(" A"); p != std::string::npos) a_last = std::stod(code.substr(p + 2));
    }
    EXPECT_EQ(notes, 1u) << mode;
    EXPECT_NEAR(a_last, 2.5, 1e-9) << mode << ":\n" << out;  // 0.5 + 0.5 + 0.5 + 1
    std::istringstream in(out);
    const ExecutionStats e = execute_gcode(in, profile);
    EXPECT_EQ(e.extruding_segments, 4u) << mode;
    EXPECT_NEAR(e.filament_mm, 2.5, 1e-9) << mode;
  }
}

//! B and C as a firmware holds them (compact output leaves unchanged words out) after each line.
std::vector<std::array<double, 2>> rotary_state(const std::string& gcode, std::vector<std::string>& lines) {
  std::vector<std::array<double, 2>> state;
  std::array<double, 2> bc{0.0, 0.0};
  std::istringstream in(gcode);
  for (std::string line; std::getline(in, line);) {
    if (line.rfind("G0", 0) == 0 || line.rfind("G1", 0) == 0)
      for (int a = 0; a < 2; ++a)
        if (const std::size_t p = line.find(a == 0 ? " B" : " C"); p != std::string::npos)
          bc[std::size_t(a)] = std::stod(line.substr(p + 2));
    lines.push_back(line);
    state.push_back(bc);
  }
  return state;
}

TEST(ToolpathGcodeConverter, EachLayerStartsFromThePoseThePreviousOneEndedIn) {
  // Layer 0 turns the nozzle's azimuth from 0 to 180 deg, so C winds half a turn; layer 1 keeps
  // the last orientation. Planned from rotary zero, layer 1 would take the other IK solution
  // (B mirrored, C half a turn back) and start with a reorientation.
  auto n = [](double azimuth_deg) {
    const double t = deg_to_rad(30.0), a = deg_to_rad(azimuth_deg);
    return fmt::format("I{:.6f} J{:.6f} K{:.6f}", std::sin(t) * std::cos(a), std::sin(t) * std::sin(a), std::cos(t));
  };
  std::string text = "M83\n;LAYER:0\nG0 X-50 Y0 Z0.2 " + n(0) + "\n";
  for (int i = 1; i <= 100; ++i) text += fmt::format("G1 X{} Y0 Z0.2 {} E0.03 F1200\n", i - 50, n(1.8 * i));
  text += ";LAYER:1\nG0 X-50 Y5 Z0.4\n";
  for (int i = 1; i <= 20; ++i) text += fmt::format("G1 X{} Y5 Z0.4 E0.03\n", i - 50);
  const MachineProfile profile = test::reference_machine();
  ToolpathGcodeConverter c(profile, PlannerSettings::from_profile(profile));
  const std::string out = c.convert(text);
  EXPECT_EQ(c.report().skipped_segments, 0u);
  std::vector<std::string> lines;
  const auto bc = rotary_state(out, lines);
  std::size_t marker = 0;
  while (marker < lines.size() && lines[marker] != ";LAYER:1") ++marker;
  ASSERT_LT(marker, lines.size());
  ASSERT_GT(std::abs(bc[marker][1]), 170.0) << "layer 0 did not wind C half a turn";
  std::size_t first = marker + 1;
  while (first < lines.size() && lines[first].rfind("G", 0) != 0) ++first;
  ASSERT_LT(first, lines.size());
  for (int a = 0; a < 2; ++a)
    EXPECT_LT(std::abs(bc[first][std::size_t(a)] - bc[marker][std::size_t(a)]), 2.0)
        << "layer 1's first move " << lines[first] << " does not continue from the last pose";
}

}  // namespace
}  // namespace maam