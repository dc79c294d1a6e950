// maam-profile's library side: the derived quantities, pose parsing and the picture.
#include "maam/machine/profile_tools.hpp"

#include <gtest/gtest.h>

#include <regex>
#include <sstream>
#include <string>

#include "maam/error.hpp"
#include "maam/gcode/gcode_executor.hpp"

namespace maam {
namespace {

MachineProfile shipped(const std::string& name) {
  return load_machine_profile(std::string(MAAM_SOURCE_DIR) + "/machine_profiles/" + name + ".json");
}

TEST(ProfileTools, ShowListsResolvedAndDerivedValues) {
  const std::string text = describe_profile(shipped("trunnion_ac_linuxcnc"));
  for (const char* part : {"A: table side, direction [1, 0, 0]", "range [-120, 30] deg", "C: table side",
                           "continuous", "dialect inverse_time", "tip-speed range: [1, 25] mm/s",
                           // part origin 60 mm above the machine origin: z range shifts down by 60
                           "z [-210, 240] mm in the part frame", "singular cone: half angle 6 deg about [0, 0, 1]",
                           "axis C is undetermined"})
    EXPECT_NE(text.find(part), std::string::npos) << part << " missing from\n" << text;
}

TEST(ProfileTools, PoseUsesTheMachinesLetters) {
  const MachineProfile m = shipped("rrf_table_c_head_a");
  const AxisConfig q = parse_pose(m, "X=10,z=-5.5,U=90,V=-30");
  EXPECT_EQ(q.linear_mm, Vec3(10, 0, -5.5));
  EXPECT_NEAR(q.rotary_rad[0], kPi / 2, 1e-15);
  EXPECT_NEAR(q.rotary_rad[1], -kPi / 6, 1e-15);
  EXPECT_THROW(parse_pose(m, "C=30"), InputError);     // no C on this machine
  EXPECT_THROW(parse_pose(m, "U=fast"), InputError);
  EXPECT_THROW(parse_pose(m, "U30"), InputError);
  try {
    parse_pose(m, "B=1");
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("its axes are XYZUV"), std::string::npos) << e.what();
  }
}

TEST(ProfileTools, PictureFollowsThePose) {
  const MachineProfile m = shipped("head_cb_rs274");
  const std::string still = render_profile_svg(m, AxisConfig{});
  const std::string tilted = render_profile_svg(m, parse_pose(m, "B=40,Z=30"));
  EXPECT_EQ(still, render_profile_svg(m, AxisConfig{}));  // deterministic
  EXPECT_NE(still, tilted);
  EXPECT_GT(std::count(still.begin(), still.end(), '\n'), 200);
  EXPECT_NE(still.find("<polygon"), std::string::npos);
  EXPECT_NE(still.find(">B</text>"), std::string::npos);
  EXPECT_NE(still.find(">C</text>"), std::string::npos);
  // The tip marker: one per view. Tilting B about a pivot 55 mm up swings the tip sideways.
  const std::regex tip("<circle cx=\"([0-9.]+)\"");
  std::smatch a, b;
  ASSERT_TRUE(std::regex_search(still, a, tip));
  ASSERT_TRUE(std::regex_search(tilted, b, tip));
  EXPECT_NE(a[1].str(), b[1].str());
}

// The re-reader honours Marlin's M205 floor the way the firmware does.
TEST(ProfileTools, ReReaderAppliesMarlinFloor) {
  MachineProfile m = shipped("marlin_head_ca_limited");
  const std::string slow = "G90\nM83\nG1 X1 Y0 Z0 C0 A0 E0.1 F6\n";  // 0.1 mm/s on a 1 mm move
  std::istringstream plain(slow);
  EXPECT_NEAR(execute_gcode(plain, m).print_time_s, 10.0, 1e-9);
  std::istringstream floored("M205 S2 T4\n" + slow);
  EXPECT_NEAR(execute_gcode(floored, m).print_time_s, 0.5, 1e-9);  // raised to 2 mm/s
  std::istringstream travel("M205 S2 T4\nG90\nG0 X1 Y0 Z0 F6\n");
  EXPECT_NEAR(execute_gcode(travel, m).print_time_s, 0.25, 1e-9);  // travels use T
}

}  // namespace
}  // namespace maam
