// Collision checking through the G-code input: the collision fixtures written in the dialect, planned
// by the converter (maam-plan --input FILE.gcode) and by the plugin through maam-host, with and
// without collision checking, and the output re-checked with the brute-force exact checker.
#include <gtest/gtest.h>

#include <cstdlib>
#include <fstream>
#include <iterator>
#include <nlohmann/json.hpp>

#include "collision_support.hpp"
#include "e2e_support.hpp"
#include "maam/fixtures/collision_fixtures.hpp"
#include "maam/io/toolpath_gcode_reader.hpp"
#include "maam/toolpath_gcode_converter.hpp"

namespace maam {
namespace {

MachineProfile reference_profile() {
  return load_machine_profile(MAAM_SOURCE_DIR "/machine_profiles/reference_platform_bc.json");
}

constexpr double kFixtureThickness_mm = 0.4;

std::string fixture_dialect(const SampleModel& model, const MachineProfile& profile) {
  PrintJob job = model.job;
  for (Layer& l : job.layers)
    for (Toolpath& p : l.toolpaths)
      for (Waypoint& w : p.waypoints) {
        w.thickness_mm = kFixtureThickness_mm;
        w.width_mm = profile.default_width_mm;
      }
  return write_toolpath_gcode(job, profile.filament_diameter_mm, 1200.0);
}

//! The beads as the converter takes them from the dialect: the profile's width, and the thickness
//! the host's E gives over it (the fixtures' own).
PrintJob converter_job(const std::string& text, const MachineProfile& profile) {
  ToolpathGcodeJobOptions o;
  o.width_mm = profile.default_width_mm;
  o.thickness_mm = kFixtureThickness_mm;
  o.support_tool = profile.support_tool;
  return read_toolpath_gcode(text, o);
}

std::string read_text(const std::filesystem::path& file) {
  std::ifstream in(file, std::ios::binary);
  return std::string((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
}

class DialectCollisionFixture : public ::testing::TestWithParam<test::CollisionFixtureCase> {};

TEST_P(DialectCollisionFixture, CollisionCheckingFreesTheLeaningLayerAndKeepsChunkingIrrelevant) {
  const MachineProfile profile = reference_profile();
  const PlannerSettings settings = PlannerSettings::from_profile(profile);
  const std::string text = fixture_dialect(GetParam().make(), profile);
  const ToolpathGcodeRun on = convert_toolpath_gcode_file(text, profile, settings, "fixture.gcode",
                                                          load_collision_meshes(profile));
  const ToolpathGcodeRun off = convert_toolpath_gcode_file(text, profile, settings, "fixture.gcode");
  const auto report = nlohmann::json::parse(on.report_json);
  const auto& c = report["collision"];
  ASSERT_TRUE(c["enabled"].get<bool>());
  EXPECT_FALSE(nlohmann::json::parse(off.report_json)["collision"]["enabled"].get<bool>());
  EXPECT_GT(c["pose_checks"].get<std::size_t>(), 0u);
  EXPECT_GT(c["waypoints_needing_variants"].get<std::size_t>(), 0u) << "the fixture provokes no collision";
  EXPECT_EQ(c["beads"].get<std::size_t>(), on.report.waypoints - on.report.toolpaths);
  EXPECT_EQ(on.report.skipped_segments, 0u);
  EXPECT_EQ(report["executed"]["extruding_segments"], on.report.printed_segments);
  EXPECT_NE(on.gcode.find("collision checking on"), std::string::npos);
  EXPECT_NE(off.gcode.find("collision checking off"), std::string::npos);

  const PrintJob job = converter_job(text, profile);
  const test::CollisionRecheck with = test::recheck_collisions(job, profile, on.gcode);
  const test::CollisionRecheck without = test::recheck_collisions(job, profile, off.gcode);
  std::printf("%s: colliding poses %zu of %zu with collision checking, %zu of %zu without; edges %zu / %zu; %zu variants drawn\n",
              GetParam().name, with.colliding_poses, with.poses, without.colliding_poses, without.poses,
              with.colliding_edges, without.colliding_edges, c["variants_drawn"].get<std::size_t>());
  EXPECT_EQ(with.unmatched, 0u);
  EXPECT_EQ(without.unmatched, 0u);
  EXPECT_GT(without.colliding_poses, 0u) << "without checking the fixture must collide";
  EXPECT_EQ(with.colliding_poses, 0u) << "first at G-code line " << with.first_colliding_line;

  // Cut at every layer, as the engine sends it, with empty flushes between: the same bytes.
  ToolpathGcodeConverter chunked(profile, settings, load_collision_meshes(profile));
  std::string joined;
  std::size_t from = 0;
  for (std::size_t p = text.find("\n;LAYER:"); p != std::string::npos; p = text.find("\n;LAYER:", p + 1)) {
    joined += chunked.convert(std::string_view(text).substr(from, p + 1 - from));
    joined += chunked.convert("");
    from = p + 1;
  }
  joined += chunked.convert(std::string_view(text).substr(from));
  EXPECT_EQ(joined, on.gcode);
}

INSTANTIATE_TEST_SUITE_P(Analytic, DialectCollisionFixture, ::testing::ValuesIn(test::collision_fixture_cases()),
                         [](const auto& param_info) { return std::string(param_info.param.name); });

TEST(DialectCollision, ThroughThePluginAsTheEngineCallsIt) {
  const MachineProfile profile = reference_profile();
  const std::filesystem::path dir = test::scratch_dir("dialect_collision_host");
  const std::string text = fixture_dialect(make_wall_and_leaning_path(), profile);
  std::ofstream(dir / "wall.gcode", std::ios::binary) << text;
  std::ofstream(dir / "on.json") << R"({"maam_enable": true, "maam_machine": "reference_platform_bc"})";
  std::ofstream(dir / "off.json") << R"({"maam_enable": true, "maam_machine": "reference_platform_bc", "maam_collision": false})";
  auto host = [&](const std::string& settings, const std::string& output) {
    const std::string command =
        std::string(MAAM_BINARY_DIR "/maam-host --plugin " MAAM_BINARY_DIR "/maam-plugin --plugin-arg=--profiles ") +
        "--plugin-arg=" MAAM_SOURCE_DIR "/machine_profiles --style per-layer --input " + (dir / "wall.gcode").string() +
        " --settings " + (dir / settings).string() + " --output " + (dir / output).string() +
        " --summary " + (dir / (output + ".json")).string() + " 2>>" +
        (dir / "host.log").string();
    return std::system(command.c_str());
  };
  ASSERT_EQ(host("on.json", "on.gcode"), 0) << read_text(dir / "host.log");
  ASSERT_EQ(host("off.json", "off.gcode"), 0) << read_text(dir / "host.log");
  const std::string on = read_text(dir / "on.gcode"), off = read_text(dir / "off.gcode");
  EXPECT_NE(on.find("collision checking on"), std::string::npos);
  EXPECT_NE(off.find("collision checking off"), std::string::npos);
  // Collision on by default, and the same plan maam-plan --input makes; the plugin alone notes in
  // the engine's header, which came after the last layer, what had been planned by then.
  const PlannerSettings settings = PlannerSettings::from_profile(profile);
  const std::size_t note_at = on.rfind('\n', on.find("): planned print time ")) + 1;
  ASSERT_TRUE(on.substr(note_at).starts_with("; maam ")) << on.substr(note_at, 200);
  std::string on_without_note = on;
  on_without_note.erase(note_at, on.find('\n', note_at) + 1 - note_at);
  EXPECT_EQ(on_without_note,
            convert_toolpath_gcode_file(text, profile, settings, "wall.gcode", load_collision_meshes(profile)).gcode);

  const PrintJob job = converter_job(text, profile);
  const test::CollisionRecheck with = test::recheck_collisions(job, profile, on);
  const test::CollisionRecheck without = test::recheck_collisions(job, profile, off);
  std::printf("through maam-host: colliding poses %zu of %zu with collision checking, %zu of %zu without\n",
              with.colliding_poses, with.poses, without.colliding_poses, without.poses);
  EXPECT_GT(without.colliding_poses, 0u);
  EXPECT_EQ(with.colliding_poses, 0u);
  EXPECT_EQ(with.unmatched, 0u);
  EXPECT_GT(with.travel_moves, 0u);
  EXPECT_EQ(with.colliding_travel_moves, 0u) << "first at G-code line " << with.first_colliding_travel_line;
  std::filesystem::remove_all(dir);
}

TEST(DialectCollision, TheHostsTravelAcrossAWallIsReRouted) {
  const MachineProfile profile = reference_profile();
  const PlannerSettings settings = PlannerSettings::from_profile(profile);
  for (const bool tall : {false, true}) {
    const std::string text = fixture_dialect(tall ? make_wall_between_paths(25, 12.0) : make_wall_between_paths(10, 6.0), profile);
    const ToolpathGcodeRun on = convert_toolpath_gcode_file(text, profile, settings, "wall.gcode",
                                                            load_collision_meshes(profile));
    const ToolpathGcodeRun off = convert_toolpath_gcode_file(text, profile, settings, "wall.gcode");
    const auto c = nlohmann::json::parse(on.report_json)["collision"];
    EXPECT_GE(c["travels_checked"].get<std::size_t>(), 1u);
    EXPECT_EQ(c["travels_colliding"], 1) << (tall ? "tall" : "low");
    EXPECT_EQ(c["travels_rerouted"], 1);
    EXPECT_EQ(c["travels_unavoidable"], 0);
    const PrintJob job = converter_job(text, profile);
    const test::CollisionRecheck with = test::recheck_collisions(job, profile, on.gcode);
    const test::CollisionRecheck without = test::recheck_collisions(job, profile, off.gcode);
    EXPECT_EQ(with.unmatched + without.unmatched, 0u);
    EXPECT_GT(with.travel_moves, 0u);
    EXPECT_EQ(with.colliding_travel_moves, 0u) << "first at G-code line " << with.first_colliding_travel_line << (tall ? " (tall wall)" : " (low wall)");
    EXPECT_GT(without.colliding_travel_moves, 0u) << "the host's straight travel crosses the wall";
    EXPECT_EQ(with.colliding_poses + with.colliding_edges, 0u);
  }
}

}  // namespace
}  // namespace maam
