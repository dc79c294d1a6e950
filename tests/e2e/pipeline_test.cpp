// End to end on the project's own dome sample: read, plan, write, re-read as the firmware would.
#include <gtest/gtest.h>

#include <algorithm>

#include <fstream>
#include <nlohmann/json.hpp>
#include <fmt/format.h>
#include <sstream>

#include "e2e_support.hpp"
#include "maam/error.hpp"
#include "maam/fixtures/sample_shapes.hpp"
#include "maam/pipeline.hpp"

namespace maam {
namespace {

class DomePipeline : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    folder_ = new std::filesystem::path(test::scratch_dir("dome_e2e"));
    write_reference_model(make_dome({}), *folder_);
  }
  static void TearDownTestSuite() {
    std::filesystem::remove_all(*folder_);
    delete folder_;
  }
  static PipelineOptions options() {
    PipelineOptions o;
    o.input = *folder_ / "waypoint";
    o.machine = MAAM_SOURCE_DIR "/machine_profiles/reference_platform_bc.json";
    o.collision = false;
    return o;
  }
  static std::filesystem::path* folder_;
};
std::filesystem::path* DomePipeline::folder_ = nullptr;

TEST_F(DomePipeline, EveryWaypointPrintedAndEverySegmentWritten) {
  const PipelineResult r = run_pipeline(options());
  const auto report = nlohmann::json::parse(r.report_json);
  const std::size_t read = report["waypoints"]["read"];
  EXPECT_GT(read, 10000u);
  EXPECT_EQ(report["waypoints"]["not_printed"], 0);
  EXPECT_EQ(report["waypoints"]["printed"], read);
  EXPECT_EQ(report["collision"]["enabled"], false);
  EXPECT_GT(report["singular"]["runs"].get<int>(), 0);
  // The last check read every line written and range-checked the moves.
  EXPECT_EQ(report["output_check"]["problems"], 0);
  EXPECT_EQ(report["output_check"]["lines"].get<std::size_t>(), std::size_t(std::count(r.gcode.begin(), r.gcode.end(), '\n')));
  EXPECT_GT(report["output_check"]["moves_range_checked"].get<std::size_t>(), read / 2);

  const test::SegmentCheck check = test::check_segments(options(), r.gcode);
  EXPECT_EQ(check.missing, 0u) << "first missing segment ends at waypoint id " << check.first_missing_id;
  EXPECT_EQ(check.expected, check.found);
}

TEST_F(DomePipeline, GcodeWrittenToAStreamAsPlannedIsTheSameTextAndTheReportTheSameFigures) {
  PipelineOptions o = options();
  o.collision = true;
  o.threads = 2;
  const PipelineResult in_memory = run_pipeline(o);
  std::ostringstream out;
  o.gcode_out = &out;
  const PipelineResult streamed = run_pipeline(o);
  EXPECT_TRUE(streamed.gcode.empty());
  ASSERT_GT(in_memory.gcode.size(), 100000u);
  EXPECT_EQ(out.str(), in_memory.gcode);
  auto a = nlohmann::json::parse(in_memory.report_json), b = nlohmann::json::parse(streamed.report_json);
  for (auto* r : {&a, &b}) r->erase("timings_s"), r->erase("memory_mib");
  EXPECT_EQ(a, b);
  EXPECT_GT(a["pose_check"]["matched"].get<std::size_t>(), 10000u);
  EXPECT_EQ(a["gcode"]["extruding_segments_planned"], a["executed"]["extruding_segments"]);
}

TEST_F(DomePipeline, TheReportSaysWhatIsResidentAfterEachStage) {
  const auto report = nlohmann::json::parse(run_pipeline(options()).report_json);
  const auto& memory = report["memory_mib"];
  for (const char* stage : {"after_read", "after_thickness", "after_collision_setup", "after_plan_write_verify"}) {
    ASSERT_TRUE(memory.contains(stage)) << stage;
    EXPECT_GT(memory[stage].get<double>(), 1.0) << stage;
    EXPECT_LE(memory[stage].get<double>(), memory["peak"].get<double>()) << stage;
  }
}

TEST_F(DomePipeline, AFewWaypointsBelowThePlatformAreListedNotPlanned) {
  // Three waypoints of the first layer pushed under the platform top.
  const std::filesystem::path folder = test::scratch_dir("dome_below");
  std::filesystem::copy(*folder_, folder, std::filesystem::copy_options::recursive);
  const std::filesystem::path first = folder / "waypoint" / "0.txt";
  test::set_waypoint_z(first, 10, 3, -2.0);
  PipelineOptions o = options();
  o.input = folder / "waypoint";
  const PipelineResult r = run_pipeline(o);
  const auto report = nlohmann::json::parse(r.report_json);
  std::vector<int> lines;
  for (const auto& entry : report["waypoints"]["not_printed_list"]) {
    EXPECT_NE(entry["reason"].get<std::string>().find("below the platform top (z -2.000 mm"), std::string::npos);
    EXPECT_EQ(std::filesystem::path(entry["file"].get<std::string>()).filename(), "0.txt");
    lines.push_back(entry["line"]);
  }
  EXPECT_EQ(lines, (std::vector<int>{10, 11, 12}));
  EXPECT_EQ(report["waypoints"]["printed"].get<std::size_t>() + 3, report["waypoints"]["read"].get<std::size_t>());
  ASSERT_EQ(r.warnings.size(), 1u);
  EXPECT_NE(r.warnings[0].find("3 waypoints lie below the platform top (lowest z -2.000 mm"), std::string::npos)
      << r.warnings[0];
  EXPECT_EQ(report["warnings"][0], r.warnings[0]);
  // Read the right way up and untouched, nothing is below it.
  EXPECT_TRUE(run_pipeline(options()).warnings.empty());
  std::filesystem::remove_all(folder);
}

TEST_F(DomePipeline, AMisnamedLayerFileIsAWarningAndListed) {
  const std::filesystem::path folder = test::scratch_dir("dome_misnamed");
  std::filesystem::copy(*folder_, folder, std::filesystem::copy_options::recursive);
  std::filesystem::rename(folder / "waypoint" / "3.txt", folder / "waypoint" / "layer 3.txt");
  PipelineOptions o = options();
  o.input = folder / "waypoint";
  const PipelineResult r = run_pipeline(o);
  const auto report = nlohmann::json::parse(r.report_json);
  EXPECT_EQ(report["input"]["files_not_read"], (std::vector<std::string>{"layer 3.txt"}));
  ASSERT_EQ(r.warnings.size(), 1u);
  EXPECT_NE(r.warnings[0].find("1 .txt file(s) in " + o.input.string() + " are not named as layer files and were not read "
                               "(first: layer 3.txt)"), std::string::npos) << r.warnings[0];
  EXPECT_EQ(report["input"]["layers"], make_dome({}).job.layers.size() - 1);
  std::filesystem::remove_all(folder);
}

TEST_F(DomePipeline, AModelMostlyBelowThePlatformIsRefused) {
  // The Z-up dome read as Y-up lies on its side, half of it below the platform top.
  PipelineOptions o = options();
  o.up_axis = UpAxis::y;
  EXPECT_THROW(
      {
        try {
          run_pipeline(o);
        } catch (const InputError& e) {
          EXPECT_NE(std::string(e.what()).find("waypoints ("), std::string::npos) << e.what();
          EXPECT_NE(std::string(e.what()).find("lie below the platform top"), std::string::npos) << e.what();
          EXPECT_NE(std::string(e.what()).find("move the model onto the platform"), std::string::npos) << e.what();
          throw;
        }
      },
      InputError);
}

TEST_F(DomePipeline, TipSpeedStaysInTheBandAndBreaksAreRare) {
  const PipelineResult r = run_pipeline(options());
  ASSERT_GT(r.executed.extruding_segments, 0u);
  EXPECT_LE(r.executed.out_of_band_share(), 0.005);
  EXPECT_LE(double(r.summary.breaks.size()), 1e-3 * double(r.waypoints_read) + 1.0);
  ASSERT_TRUE(r.baseline.has_value());
  // The sample crosses the singular cone on every layer above the first: the baseline must be worse.
  EXPECT_GT(r.baseline->out_of_band_share(), r.executed.out_of_band_share());
}

TEST_F(DomePipeline, OutputIsByteIdenticalAcrossRunsAndThreadCounts) {
  PipelineOptions one = options();
  one.threads = 1;
  PipelineOptions two = options();
  two.threads = 2;
  const std::string a = run_pipeline(one).gcode;
  const std::string b = run_pipeline(two).gcode;
  const std::string c = run_pipeline(two).gcode;
  EXPECT_EQ(a, b);
  EXPECT_EQ(b, c);
}

TEST_F(DomePipeline, CollisionCheckingIsOnByDefaultAndReported) {
  PipelineOptions o = options();
  o.collision = PipelineOptions{}.collision;
  ASSERT_TRUE(o.collision);
  const PipelineResult r = run_pipeline(o);
  const auto report = nlohmann::json::parse(r.report_json);
  EXPECT_EQ(report["collision"]["enabled"], true);
  EXPECT_GT(report["collision"]["pose_checks"].get<std::size_t>(), report["waypoints"]["read"].get<std::size_t>());
  EXPECT_EQ(report["waypoints"]["printed"], report["waypoints"]["read"]);
  EXPECT_NE(r.gcode.find("collision checking: on"), std::string::npos);
  const PipelineResult off = run_pipeline(options());
  EXPECT_NE(off.gcode.find("collision checking: off"), std::string::npos);
  // Deterministic with collision checking too, whatever the thread count.
  PipelineOptions one = o;
  one.threads = 1;
  EXPECT_EQ(run_pipeline(one).gcode, r.gcode);
}

TEST_F(DomePipeline, BaselineOutputIsTheComparisonStrategyWrittenTheSameWay) {
  PipelineOptions o = options();
  o.baseline_output = true;
  const PipelineResult baseline = run_pipeline(o);
  const PipelineResult planned = run_pipeline(options());
  const auto report = nlohmann::json::parse(baseline.report_json);
  EXPECT_EQ(report["settings"]["strategy"], "baseline");
  EXPECT_NE(baseline.gcode.find("; strategy: baseline"), std::string::npos);
  // Both reports carry the same before/after pair, whichever strategy was written.
  const auto other = nlohmann::json::parse(planned.report_json);
  EXPECT_EQ(report["before_after"]["baseline"]["below_band"], other["before_after"]["baseline"]["below_band"]);
  EXPECT_EQ(report["before_after"]["planned"]["below_band"], other["before_after"]["planned"]["below_band"]);
  EXPECT_GT(baseline.executed.below_band, planned.executed.below_band);
  // The baseline loses no waypoint either.
  EXPECT_EQ(report["waypoints"]["not_printed"], 0);
  EXPECT_EQ(test::check_segments(o, baseline.gcode).missing, 0u);
}

}  // namespace
}  // namespace maam
