// The written G-code's last check: it must stop what a firmware cannot run, and pass what it can.
#include "maam/gcode/output_check.hpp"

#include <gtest/gtest.h>

#include <string>

#include "dome_plans.hpp"

namespace maam {
namespace {

using test::shipped_profile;

//! The problem of a one-line program after a valid start, or "" when there is none.
std::string problem_of(const std::string& line, const MachineProfile& profile) {
  const OutputCheck c = check_output_gcode("G90\nG1 X0 Y0 Z10 F600\n" + line + "\n", profile);
  return c.ok() ? std::string() : c.problems.front().what;
}

TEST(OutputCheck, EveryShippedProfilesPlanPasses) {
  for (const char* name : {"reference_platform_bc", "trunnion_ac_linuxcnc", "linuxcnc_tcp_trunnion_ac",
                           "linuxcnc_table_c_head_b", "head_cb_rs274", "rrf_table_c_head_a", "marlin_head_ca_limited"}) {
    const test::WrittenPlan w = test::plan_and_write_dome(name, 3, {"a header comment (with parentheses) is not read"});
    const OutputCheck c = check_output_gcode(w.gcode, w.profile);
    EXPECT_TRUE(c.ok()) << name << ": " << c.summary();
    EXPECT_GT(c.moves, 1000u) << name;
  }
}

TEST(OutputCheck, NumbersAFirmwareCannotReadAreFound) {
  const MachineProfile p = shipped_profile("reference_platform_bc");
  EXPECT_EQ(problem_of("G1 X1 Y2 E0.1", p), "");
  EXPECT_EQ(problem_of("G1 Xnan Y2 E0.1", p), "Xnan is not a finite number");
  EXPECT_EQ(problem_of("G1 X1 Y-inf", p), "Y-inf is not a finite number");
  EXPECT_EQ(problem_of("G1 X1 E-nan", p), "E-nan is not a finite number");
  EXPECT_EQ(problem_of("G1 X1 E", p), "E is not a finite number");
  EXPECT_EQ(problem_of("G1 X1 F0", p), "feed F0 is not positive");
  EXPECT_EQ(problem_of("G1 X1 F-60", p), "feed F-60 is not positive");
  EXPECT_EQ(problem_of("G1 X1 (unclosed comment", p), "a comment in parentheses does not close");
  EXPECT_EQ(problem_of("G1 X1 (Xnan in a comment) ; Fnan after a semicolon", p), "");
  EXPECT_EQ(problem_of("M117 Printing at 1 F0 in a message", p), "");
  EXPECT_EQ(problem_of("G28 X Y", p), "") << "homing names axes without numbers";
  EXPECT_EQ(problem_of("M84 X Y E", p), "") << "motors off by axis, a host's end code";
  EXPECT_EQ(problem_of("M18 E", p), "");
}

TEST(OutputCheck, AxisWordsMustStayWithinTheMachinesTravel) {
  const MachineProfile p = shipped_profile("trunnion_ac_linuxcnc");
  ASSERT_FALSE(p.rotary[0].continuous);
  ASSERT_TRUE(p.rotary[1].continuous);
  const double x_max = p.linear[0].max_mm;
  EXPECT_EQ(problem_of("G1 X" + std::to_string(x_max) + " A0 C0", p), "");
  EXPECT_NE(problem_of("G1 X" + std::to_string(x_max + 0.01) + " A0 C0", p).find("outside the axis's travel"),
            std::string::npos);
  EXPECT_NE(problem_of("G1 A31 C0", p).find("A31 is outside the axis's range [-120, 30] deg"), std::string::npos)
      << problem_of("G1 A31 C0", p);
  EXPECT_EQ(problem_of("G1 A30.00004 C7200", p), "") << "half a written unit of slack; C turns without limit";
  EXPECT_EQ(problem_of("G1 B99999.5", p), "") << "the extruder axis B has no travel to keep";
  // Relative moves and offsets are not positions.
  EXPECT_EQ(problem_of("G91\nG1 X900\nG90", p), "");
  EXPECT_EQ(problem_of("G92 X900", p), "");
  // A line of axis words alone is a move in the modal G1.
  EXPECT_NE(problem_of("X900", p).find("outside"), std::string::npos);
}

// A host's start code sets the firmware's limits with axis letters (the converter passes it on):
// they are not positions.
TEST(OutputCheck, AxisLettersOfMCodesAndG10AreParameters) {
  const MachineProfile p = shipped_profile("reference_platform_bc");
  EXPECT_EQ(problem_of("M92 X80 Y80 Z400 E93", p), "") << "steps per mm";
  EXPECT_EQ(problem_of("M201 X3000 Y3000 Z100", p), "") << "accelerations";
  EXPECT_EQ(problem_of("G10 P0 X900 Y0 Z-5", p), "") << "tool offsets";
  EXPECT_NE(problem_of("G1 X900", p).find("outside the axis's travel"), std::string::npos);
  EXPECT_NE(problem_of("X900", p).find("outside the axis's travel"), std::string::npos);
}

TEST(OutputCheck, ToolsMustBeTheMachines) {
  const MachineProfile p = shipped_profile("reference_platform_bc");
  ASSERT_EQ(p.tools.size(), 2u);
  EXPECT_EQ(problem_of("T1", p), "");
  EXPECT_EQ(problem_of("T2", p), "tool T2: the machine has tools 0 to 1");
  EXPECT_EQ(problem_of("T-1", p), "tool T-1: the machine has tools 0 to 1");
  EXPECT_EQ(problem_of("M205 S0 T5", p), "") << "a parameter T, not a tool change";
}

TEST(OutputCheck, TipWordsOfATcpDialectAreNotMachineAxes) {
  const MachineProfile p = shipped_profile("linuxcnc_tcp_trunnion_ac");
  ASSERT_EQ(p.dialect, Dialect::tcp);
  EXPECT_EQ(problem_of("G1 X900 A0 C0", p), "");
  EXPECT_NE(problem_of("G1 X1 A-121 C0", p).find("outside the axis's range"), std::string::npos);
}

TEST(OutputCheck, TheSummaryNamesTheFirstLineAndCountsTheRest) {
  const MachineProfile p = shipped_profile("reference_platform_bc");
  const OutputCheck c = check_output_gcode("G90\nG1 X1 Fnan\nG1 X2 F0\nT7\n", p);
  EXPECT_EQ(c.problem_count, 3u);
  EXPECT_EQ(c.summary(), "line 2 (G1 X1 Fnan): Fnan is not a finite number (and 2 more problems)");
  EXPECT_THROW(require_valid_output("G1 X1 Fnan\n", p), OutputRejected);
  EXPECT_EQ(require_valid_output("G1 X1 F60\n", p).problem_count, 0u);
}

}  // namespace
}  // namespace maam
