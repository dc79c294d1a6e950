// The seven shipped machines end to end: each profile validates, the bundled dome sample plans on
// it, and the written G-code re-read with that machine's FK puts every waypoint within 2 um of its
// input position and the nozzle within 0.01 deg of the orientation the plan chose.
#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <set>
#include <string>

#include "e2e_support.hpp"
#include "maam/machine/machine_profile.hpp"
#include "maam/pipeline.hpp"

namespace maam {
namespace {

namespace fs = std::filesystem;

const char* const kMachines[] = {"reference_platform_bc",   "linuxcnc_table_c_head_b", "head_cb_rs274",
                                 "trunnion_ac_linuxcnc",    "rrf_table_c_head_a",      "marlin_head_ca_limited",
                                 "linuxcnc_tcp_trunnion_ac"};

TEST(ShippedMachines, SevenProfilesCoverSixChainsAndFiveDialects) {
  std::set<std::string> files;
  for (const auto& entry : fs::directory_iterator(fs::path(MAAM_SOURCE_DIR) / "machine_profiles"))
    if (entry.path().extension() == ".json") files.insert(entry.path().stem().string());
  EXPECT_EQ(files, std::set<std::string>(std::begin(kMachines), std::end(kMachines)));

  std::set<std::string> chains;
  std::set<Dialect> dialects;
  for (const char* name : kMachines) {
    const MachineProfile m = load_machine_profile(resolve_machine_profile(MAAM_SOURCE_DIR "/machine_profiles/" +
                                                                          std::string(name) + ".json"));
    EXPECT_EQ(m.name, name);
    dialects.insert(m.dialect);
    // Configuration from the sides (I: table + head, II: head + head, III: table + table); B/C or
    // A/C from the tilt axis direction (the one that is not the singular C).
    const bool t0 = m.rotary[0].side == AxisSide::table, t1 = m.rotary[1].side == AxisSide::table;
    const std::string configuration = t0 && t1 ? "III" : t0 ? "I" : "II";
    const int tilt = m.chain().singular_axis() == 0 ? 1 : 0;
    const std::string variant = std::abs(m.rotary[std::size_t(tilt)].direction.y()) > 0.9 ? "B/C" : "A/C";
    chains.insert(configuration + " " + variant);
  }
  EXPECT_EQ(chains, (std::set<std::string>{"I A/C", "I B/C", "II A/C", "II B/C", "III A/C", "III B/C"}));
  EXPECT_EQ(dialects.size(), 5u);
}

class ShippedMachinePlans : public ::testing::TestWithParam<const char*> {};

TEST_P(ShippedMachinePlans, BundledSampleRoundTripsThroughTheMachinesFK) {
  const fs::path sample = fs::path(MAAM_BINARY_DIR) / "samples" / "dome" / "waypoint";
  ASSERT_TRUE(fs::is_directory(sample)) << "the build generates " << sample;
  PipelineOptions options;
  options.input = sample;
  options.machine = MAAM_SOURCE_DIR "/machine_profiles/" + std::string(GetParam()) + ".json";
  options.collision = false;
  options.compare_baseline = false;
  const PipelineResult r = run_pipeline(options);
  const auto report = nlohmann::json::parse(r.report_json);

  EXPECT_EQ(report["waypoints"]["read"], report["waypoints"]["printed"]);
  const auto& pose = report["pose_check"];
  // LinuxCNC profiles join stop-bound rotary segments: the waypoints inside lie on the line.
  EXPECT_EQ(pose["matched"].get<std::size_t>() + pose["on_joined_lines"]["waypoints"].get<std::size_t>(),
            pose["waypoints"].get<std::size_t>());
  EXPECT_LE(pose["on_joined_lines"]["max_position_error_um"].get<double>(), 25.0);
  EXPECT_GE(pose["waypoints"].get<std::size_t>(), report["waypoints"]["printed"].get<std::size_t>());
  EXPECT_LE(pose["max_position_error_um"].get<double>(), 2.0);
  EXPECT_LE(pose["max_orientation_error_deg"].get<double>(), 0.01);
  EXPECT_TRUE(pose["within_limits"].get<bool>());
  // Independently of the report: every input segment is written, in order, within 2 um.
  const test::SegmentCheck segments = test::check_segments(options, r.gcode);
  EXPECT_EQ(segments.missing, 0u) << "first missing waypoint " << segments.first_missing_id;
  EXPECT_LE(segments.max_position_error_mm, 0.002);
  EXPECT_EQ(r.executed.above_band, 0u);
  // Limited rotary axes stay inside their ranges in the written text.
  const MachineProfile m = load_machine_profile(options.machine);
  std::size_t words = 0;
  std::size_t start = 0;
  while (start < r.gcode.size()) {
    std::size_t end = r.gcode.find('\n', start);
    if (end == std::string::npos) end = r.gcode.size();
    const std::string line = r.gcode.substr(start, end - start);
    start = end + 1;
    if (line.empty() || line[0] != 'G') continue;
    for (const RotaryAxis& axis : m.rotary) {
      const std::size_t at = line.find(std::string(" ") + axis.letter);
      if (axis.continuous || at == std::string::npos) continue;
      const double deg = std::stod(line.substr(at + 2));
      ++words;
      ASSERT_GE(deg, rad_to_deg(axis.min_rad) - 1e-3) << axis.letter << " in " << line;
      ASSERT_LE(deg, rad_to_deg(axis.max_rad) + 1e-3) << axis.letter << " in " << line;
    }
  }
  EXPECT_GT(words, 0u);
}

INSTANTIATE_TEST_SUITE_P(AllSeven, ShippedMachinePlans, ::testing::ValuesIn(kMachines),
                         [](const auto& test) { return std::string(test.param); });

}  // namespace
}  // namespace maam
