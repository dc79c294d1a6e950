// A print written and checked as it is planned must give what writing and re-reading it whole
// gives: the same bytes, the same executed figures, the same pose and output checks.
#include <gtest/gtest.h>

#include <random>
#include <sstream>
#include <string>
#include <vector>

#include "dome_plans.hpp"
#include "maam/gcode/gcode_executor.hpp"
#include "maam/gcode/gcode_writer.hpp"
#include "maam/gcode/output_check.hpp"
#include "maam/io/memory_streams.hpp"
#include "maam/report/pose_check.hpp"

namespace maam {
namespace {

std::vector<std::string> lines_of(const std::string& text) {
  std::vector<std::string> lines;
  for_each_line(text, [&](std::string_view l) { lines.emplace_back(l); });
  return lines;
}

TEST(LineSink, HandsOverEveryLineAndPassesEveryByteWhateverTheWrites) {
  const std::string text = "G1 X1\n\nG1 Y2 ; a comment\nM104 S200\nG1 Z3";  // no newline at the end
  std::mt19937 random(7);
  for (int round = 0; round < 50; ++round) {
    std::string lines;
    std::ostringstream downstream;
    LineSink sink([&](std::string_view block) { lines += block; }, downstream.rdbuf());
    std::ostream out(&sink);
    for (std::size_t pos = 0; pos < text.size();) {
      const std::size_t n = std::min<std::size_t>(text.size() - pos, 1 + random() % 9);
      if (n == 1) out.put(text[pos]);
      else out.write(text.data() + pos, std::streamsize(n));
      pos += n;
    }
    out.flush();
    // Only whole lines before finish(): the last one has no newline yet.
    EXPECT_EQ(lines, text.substr(0, text.rfind('\n') + 1));
    sink.finish();
    EXPECT_EQ(lines, text);
    EXPECT_EQ(lines_of(lines), lines_of(text));
    EXPECT_EQ(downstream.str(), text);
    EXPECT_TRUE(sink.passed_on());
  }
}

class StreamedOutput : public ::testing::TestWithParam<const char*> {};

TEST_P(StreamedOutput, PathByPathEqualsTheWholeWriteAndItsChecks) {
  const test::WrittenPlan w = test::plan_and_write_dome(GetParam(), 3, {"a header line"});
  ASSERT_GE(w.trajectory.paths.size(), 3u);

  ExecutionOptions options;
  options.keep_segments = true;
  std::vector<MoveEnd> moves;
  options.on_move_end = [&](const MoveEnd& m) { moves.push_back(m); };
  LineExecutor executor(w.profile, options);
  OutputChecker output(w.profile);
  std::ostringstream file;
  LineSink sink(
      [&](std::string_view block) {
        for_each_line(block, [&](std::string_view line) {
          executor.line(line);
          output.line(line);
        });
      },
      file.rdbuf());
  std::ostream text(&sink);
  GcodeWriter writer(text, w.profile, w.trajectory.layer_names, {"a header line"});
  for (const TrajectoryPath& path : w.trajectory.paths) writer.path(path);
  const WriteStats written = writer.finish();
  sink.finish();
  EXPECT_EQ(file.str(), w.gcode);
  EXPECT_GT(written.extruding_segments, 1000u);

  std::istringstream whole(w.gcode);
  ExecutionOptions batch_options;
  batch_options.keep_segments = true;
  batch_options.keep_move_ends = true;
  const ExecutionStats batch = execute_gcode(whole, w.profile, batch_options);
  const ExecutionStats streamed = executor.finish();
  EXPECT_EQ(streamed.lines, batch.lines);
  EXPECT_EQ(streamed.moves, batch.moves);
  EXPECT_EQ(streamed.extruding_segments, batch.extruding_segments);
  EXPECT_EQ(streamed.below_band + streamed.above_band, batch.below_band + batch.above_band);
  EXPECT_EQ(streamed.print_time_s, batch.print_time_s);
  EXPECT_EQ(streamed.filament_mm, batch.filament_mm);
  EXPECT_EQ(streamed.segments.size(), batch.segments.size());
  EXPECT_TRUE(streamed.move_ends.empty());  // handed over, not kept
  ASSERT_EQ(moves.size(), batch.move_ends.size());

  const OutputCheck whole_check = check_output_gcode(w.gcode, w.profile);
  const OutputCheck streamed_check = output.finish();
  EXPECT_EQ(streamed_check.lines, whole_check.lines);
  EXPECT_EQ(streamed_check.moves, whole_check.moves);
  EXPECT_GT(streamed_check.moves, 1000u);
  EXPECT_EQ(streamed_check.problem_count, whole_check.problem_count);

  // The pose check, fed paths and moves in any interleaving, gives the whole check's figures.
  const PoseCheck expected = check_written_poses(w.gcode, w.trajectory, w.profile);
  EXPECT_GT(expected.matched, 1000u);
  std::mt19937 random(11);
  for (int round = 0; round < 4; ++round) {
    PoseChecker poses(w.profile);
    std::size_t path = 0, move = 0;
    while (path < w.trajectory.paths.size() || move < moves.size()) {
      const bool take_path = move == moves.size() || (path < w.trajectory.paths.size() && random() % 3 == 0);
      if (take_path) poses.add_path(w.trajectory.paths[path++]);
      else
        for (int k = int(random() % 40); k >= 0 && move < moves.size(); --k) poses.add_move(moves[move++]);
    }
    const PoseCheck got = poses.finish();
    EXPECT_EQ(got.waypoints, expected.waypoints);
    EXPECT_EQ(got.matched, expected.matched);
    EXPECT_EQ(got.on_joined_lines, expected.on_joined_lines);
    EXPECT_EQ(got.max_position_error_mm, expected.max_position_error_mm);
    EXPECT_EQ(got.max_orientation_error_deg, expected.max_orientation_error_deg);
    EXPECT_EQ(got.worst_position_point, expected.worst_position_point);
    EXPECT_EQ(got.max_joined_position_error_mm, expected.max_joined_position_error_mm);
  }
}

INSTANTIATE_TEST_SUITE_P(Dialects, StreamedOutput,
                         ::testing::Values("reference_platform_bc", "trunnion_ac_linuxcnc", "rrf_table_c_head_a",
                                           "marlin_head_ca_limited", "linuxcnc_tcp_trunnion_ac"));

TEST(StreamedOutput, AShiftedWordIsFoundAsTheTextGoesOut) {
  test::WrittenPlan w = test::plan_and_write_dome("head_cb_rs274", 3);
  const std::size_t line = w.gcode.find("\nG1 X", w.gcode.size() / 2);
  ASSERT_NE(line, std::string::npos);
  const std::size_t x = line + 5, end = w.gcode.find(' ', x);
  w.gcode.replace(x, end - x, std::to_string(std::stod(w.gcode.substr(x, end - x)) + 0.005));
  PoseChecker poses(w.profile);
  for (const TrajectoryPath& path : w.trajectory.paths) poses.add_path(path);
  ExecutionOptions options;
  options.on_move_end = [&](const MoveEnd& m) { poses.add_move(m); };
  LineExecutor executor(w.profile, options);
  for_each_line(w.gcode, [&](std::string_view l) { executor.line(l); });
  executor.finish();
  EXPECT_NEAR(poses.finish().max_position_error_mm, 0.005, 0.0002);
}

}  // namespace
}  // namespace maam
