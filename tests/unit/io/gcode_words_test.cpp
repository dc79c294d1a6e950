// The shared word parser and move writer: what the dialect reader, the firmware re-reader, the
// trajectory writer and the converter all rely on.
#include <gtest/gtest.h>

#include "maam/gcode/gcode_move_writer.hpp"
#include "maam/io/gcode_words.hpp"
#include "test_machines.hpp"

namespace maam {
namespace {

TEST(GcodeWords, ValuesTextFlagsRepeatsAndSeveralGWords) {
  GcodeWords w;
  ASSERT_EQ(parse_gcode_words("G17 g90 X+1.50 y-2 E.5 F1200 X3 Z", w), "");
  EXPECT_EQ(w.g_count, 2);
  EXPECT_DOUBLE_EQ(w.g[1], 90.0);
  EXPECT_FALSE(w.has('G')) << "G words are kept apart";
  EXPECT_DOUBLE_EQ(w.get('X'), 3.0) << "a repeated letter keeps its last value";
  EXPECT_EQ(w.repeated, 'X');
  EXPECT_DOUBLE_EQ(w.get('Y'), -2.0);
  EXPECT_EQ(w.text['E' - 'A'], ".5");
  EXPECT_TRUE(w.is_flag('Z'));
  GcodeWords m;
  ASSERT_EQ(parse_gcode_words("M205 S0 M83", m), "");
  EXPECT_EQ(m.repeated, 0) << "M may repeat";
  GcodeWords f;
  ASSERT_EQ(parse_gcode_words("G28 X Y", f), "");
  EXPECT_TRUE(f.is_flag('X') && f.is_flag('Y'));
  GcodeWords bad;
  EXPECT_EQ(parse_gcode_words("G1 Xnope", bad), "word X needs a number, got 'nope'");
  EXPECT_EQ(parse_gcode_words("G1 X10E0.5", bad), "") << "two words, not an exponent";
  EXPECT_DOUBLE_EQ(bad.get('E'), 0.5);
  GcodeWords odd;
  EXPECT_EQ(parse_gcode_words("G1 #X1", odd), "unexpected character '#' where a word letter was expected");
  EXPECT_EQ(parse_gcode_words("G1 Xinf", odd), "word X is not finite");
}

TEST(GcodeMoveWriter, FullWritesEveryWordCompactOnlyWhatChanged) {
  const MachineProfile profile = test::reference_machine();
  GcodeMoveWriter full(profile, false), compact(profile, true);
  AxisConfig q;
  q.linear_mm = Vec3(1.5, -2.0, 10.0);
  q.rotary_rad = {deg_to_rad(30.0), 0.0};
  const Vec3 offset = profile.tools.front().offset_mm;
  std::string a, b;
  full.move(a, "G1", full.pose(q, offset), "0.01000", 1200.0);
  compact.move(b, "G1", compact.pose(q, offset), "0.01", 1200.0);
  EXPECT_EQ(a, "G1 X1.5000 Y-2.0000 Z10.0000 B30.0000 C0.0000 E0.01000 F1200.000");
  EXPECT_EQ(b, "G1 X1.5 Y-2 Z10 B30 E0.01 F1200") << "C stays 0, the start pose";
  q.linear_mm.x() = 2.0;
  a.clear();
  b.clear();
  full.move(a, "G1", full.pose(q, offset), "0.01000", 1200.0);
  compact.move(b, "G1", compact.pose(q, offset), "0.01", 1200.0);
  EXPECT_EQ(a, "G1 X2.0000 Y-2.0000 Z10.0000 B30.0000 C0.0000 E0.01000 F1200.000");
  EXPECT_EQ(b, "G1 X2 E0.01") << "unchanged words and F left out";
  compact.forget_pose();
  compact.forget_feed();
  b.clear();
  compact.move(b, "G0", compact.pose(q, offset), {}, 600.0);
  EXPECT_EQ(b, "G0 X2 Y-2 Z10 B30 C0 F600") << "an unknown pose writes every word";
}

TEST(GcodeMoveWriter, InverseTimeWritesFOnEveryMove) {
  const MachineProfile profile = test::reference_machine(Dialect::inverse_time);
  GcodeMoveWriter compact(profile, true);
  AxisConfig q;
  q.linear_mm = Vec3(1.0, 0.0, 0.0);
  std::string out;
  compact.move(out, "G1", compact.pose(q, Vec3::Zero()), {}, 60.0);
  out += '\n';
  q.linear_mm.x() = 2.0;
  compact.move(out, "G1", compact.pose(q, Vec3::Zero()), {}, 60.0);
  EXPECT_EQ(out, "G1 X1 F60\nG1 X2 F60");
}

}  // namespace
}  // namespace maam
