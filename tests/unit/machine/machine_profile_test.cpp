#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <functional>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "maam/error.hpp"
#include "maam/machine/machine_profile.hpp"

namespace fs = std::filesystem;
using nlohmann::json;

namespace {

const fs::path kSourceDir = MAAM_SOURCE_DIR;
const fs::path kShipped = kSourceDir / "machine_profiles" / "reference_platform_bc.json";

json shipped_json() {
  std::ifstream in(kShipped);
  return json::parse(in);
}

// A scratch folder per test; profiles written there point at the shipped meshes by absolute path.
fs::path scratch_dir() {
  const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
  std::string name = std::string(info->test_suite_name()) + "_" + info->name();
  for (char& c : name)
    if (c == '/') c = '_';
  const fs::path dir = fs::temp_directory_path() / ("maam_profile_" + std::to_string(::getpid())) / name;
  fs::create_directories(dir);
  return dir;
}

fs::path write_text(const std::string& text, const std::string& file_name = "profile.json") {
  const fs::path file = scratch_dir() / file_name;
  std::ofstream(file, std::ios::binary) << text;
  return file;
}

json valid_json() {
  json j = shipped_json();
  const fs::path meshes = kSourceDir / "machine_profiles" / "meshes";
  j["head"]["mesh"] = (meshes / "reference_head.obj").string();
  j["platform"]["mesh"] = (meshes / "reference_platform.obj").string();
  return j;
}

// The InputError message of loading `text`, or "" when it loads.
std::string load_error(const std::string& text) {
  try {
    maam::load_machine_profile(write_text(text));
  } catch (const maam::InputError& e) {
    return e.what();
  }
  return "";
}

}  // namespace

TEST(MachineProfile, ShippedReferenceProfileValues) {
  const maam::MachineProfile m = maam::load_machine_profile(kShipped);
  EXPECT_EQ(m.name, "reference_platform_bc");
  EXPECT_EQ(m.source, kShipped.lexically_normal());
  EXPECT_NE(m.configuration.find("III B/C"), std::string::npos);
  EXPECT_EQ(m.part_origin_mm, maam::Vec3(0, 0, 40.5));

  EXPECT_EQ(m.linear[0].letter, 'X');
  EXPECT_EQ(m.linear[1].letter, 'Y');
  EXPECT_EQ(m.linear[2].letter, 'Z');
  EXPECT_DOUBLE_EQ(m.linear[0].max_speed_mm_s, 133.33);
  EXPECT_DOUBLE_EQ(m.linear[1].max_speed_mm_s, 100.0);
  EXPECT_DOUBLE_EQ(m.linear[2].max_speed_mm_s, 100.0);
  EXPECT_DOUBLE_EQ(m.linear[0].max_accel_mm_s2, 1000.0);
  EXPECT_LT(m.linear[2].min_mm, 0.0);  // the tilted part reaches below the pivot
  EXPECT_GE(m.linear[2].max_mm, m.travel.safe_z_mm);

  const maam::RotaryAxis& b = m.rotary[0];
  const maam::RotaryAxis& c = m.rotary[1];
  EXPECT_EQ(b.letter, 'B');
  EXPECT_EQ(b.side, maam::AxisSide::table);
  EXPECT_EQ(b.direction, maam::Vec3::UnitY());
  EXPECT_EQ(b.pivot_mm, maam::Vec3::Zero());
  EXPECT_FALSE(b.continuous);
  EXPECT_NEAR(b.min_rad, -maam::deg_to_rad(100.0), 1e-15);
  EXPECT_NEAR(b.max_rad, maam::deg_to_rad(100.0), 1e-15);
  EXPECT_NEAR(b.max_speed_rad_s, 50.0 * M_PI / 180.0, 1e-15);
  EXPECT_NEAR(b.max_accel_rad_s2, 500.0 * M_PI / 180.0, 1e-15);
  EXPECT_EQ(c.letter, 'C');
  EXPECT_EQ(c.side, maam::AxisSide::table);
  EXPECT_EQ(c.direction, maam::Vec3::UnitZ());
  EXPECT_TRUE(c.continuous);
  EXPECT_NEAR(c.max_speed_rad_s, 50.0 * M_PI / 180.0, 1e-15);

  ASSERT_EQ(m.tools.size(), 2u);
  EXPECT_EQ(m.tools[0].name, "model");
  EXPECT_EQ(m.tools[0].offset_mm, maam::Vec3::Zero());
  EXPECT_EQ(m.tools[1].name, "support");
  EXPECT_EQ(m.support_tool, 1);

  EXPECT_NEAR(m.singular_angle_rad, 6.0 * M_PI / 180.0, 1e-15);
  EXPECT_DOUBLE_EQ(m.tip_speed_min_mm_s, 1.0);
  EXPECT_DOUBLE_EQ(m.tip_speed_max_mm_s, 25.0);
  EXPECT_DOUBLE_EQ(m.target_speed_mm_s, 20.0);
  EXPECT_DOUBLE_EQ(m.tip_clearance_mm, 1.0);
  EXPECT_DOUBLE_EQ(m.filament_diameter_mm, 1.75);
  EXPECT_DOUBLE_EQ(m.extrusion_multiplier, 1.0);
  EXPECT_DOUBLE_EQ(m.default_width_mm, 0.7);
  EXPECT_DOUBLE_EQ(m.thickness_min_mm, 0.1);
  EXPECT_DOUBLE_EQ(m.thickness_max_mm, 1.5);
  EXPECT_DOUBLE_EQ(m.platform_top_z_mm, 40.0);
  EXPECT_DOUBLE_EQ(m.platform_top_part_z_mm(), -0.5);  // the dataset README's z = -0.5

  EXPECT_EQ(m.dialect, maam::Dialect::rs274);
  EXPECT_EQ(m.precision_linear, 4);
  EXPECT_EQ(m.precision_rotary, 4);
  EXPECT_EQ(m.precision_extrusion, 5);
  ASSERT_FALSE(m.start_gcode.empty());
  EXPECT_EQ(m.start_gcode.front().rfind("G21", 0), 0u);
  EXPECT_FALSE(m.end_gcode.empty());

  EXPECT_DOUBLE_EQ(m.travel.retract_mm, 1.0);
  EXPECT_DOUBLE_EQ(m.travel.retract_speed_mm_s, 40.0);
  EXPECT_DOUBLE_EQ(m.travel.lift_mm, 2.0);
  EXPECT_DOUBLE_EQ(m.travel.travel_speed_mm_s, 80.0);
  EXPECT_NEAR(m.travel.reorient_threshold_rad, 5.0 * M_PI / 180.0, 1e-15);
}

TEST(MachineProfile, ShippedMeshPathsAreAbsoluteAndExist) {
  const maam::MachineProfile m = maam::load_machine_profile(kShipped);
  for (const fs::path& mesh : {m.head_mesh, m.platform_mesh}) {
    EXPECT_TRUE(mesh.is_absolute()) << mesh;
    EXPECT_TRUE(fs::is_regular_file(mesh)) << mesh;
  }
  EXPECT_EQ(m.head_mesh, (kSourceDir / "machine_profiles/meshes/reference_head.obj").lexically_normal());
  EXPECT_EQ(m.platform_mesh, (kSourceDir / "machine_profiles/meshes/reference_platform.obj").lexically_normal());
}

TEST(MachineProfile, RelativeProfilePathStillGivesAbsoluteMeshes) {
  const fs::path old = fs::current_path();
  fs::current_path(kSourceDir);
  const maam::MachineProfile m = maam::load_machine_profile("machine_profiles/reference_platform_bc.json");
  fs::current_path(old);
  EXPECT_TRUE(m.source.is_absolute());
  EXPECT_TRUE(m.head_mesh.is_absolute());
  EXPECT_TRUE(fs::is_regular_file(m.head_mesh));
}

TEST(MachineProfile, DialectNames) {
  EXPECT_STREQ(maam::to_string(maam::Dialect::rs274), "rs274");
  EXPECT_STREQ(maam::to_string(maam::Dialect::inverse_time), "inverse_time");
  EXPECT_STREQ(maam::to_string(maam::Dialect::rrf_combined), "rrf_combined");
  EXPECT_STREQ(maam::to_string(maam::Dialect::marlin), "marlin");
  EXPECT_STREQ(maam::to_string(maam::Dialect::tcp), "tcp");
}

TEST(MachineProfile, EveryDialectNameLoads) {
  for (maam::Dialect d : {maam::Dialect::rs274, maam::Dialect::inverse_time, maam::Dialect::rrf_combined,
                          maam::Dialect::marlin, maam::Dialect::tcp}) {
    json j = valid_json();
    j["gcode"]["dialect"] = maam::to_string(d);
    if (d == maam::Dialect::rrf_combined) {  // RepRapFirmware counts only U-W rotaries in F
      j["kinematics"]["rotary_axes"][0]["letter"] = "U";
      j["kinematics"]["rotary_axes"][1]["letter"] = "V";
    }
    EXPECT_EQ(maam::load_machine_profile(write_text(j.dump())).dialect, d) << maam::to_string(d);
  }
}

TEST(MachineProfile, OptionalSectionsTakeStructDefaults) {
  json j = valid_json();
  j.erase("planner");
  j.erase("extrusion");
  j.erase("travel");
  j.erase("support_tool");
  j.erase("description");
  j["gcode"].erase("precision");
  j["gcode"].erase("start");
  j["gcode"].erase("end");
  const maam::MachineProfile m = maam::load_machine_profile(write_text(j.dump()));
  const maam::MachineProfile defaults;
  EXPECT_EQ(m.singular_angle_rad, defaults.singular_angle_rad);
  EXPECT_EQ(m.tip_speed_max_mm_s, defaults.tip_speed_max_mm_s);
  EXPECT_EQ(m.target_speed_mm_s, defaults.target_speed_mm_s);
  EXPECT_EQ(m.filament_diameter_mm, defaults.filament_diameter_mm);
  EXPECT_EQ(m.thickness_max_mm, defaults.thickness_max_mm);
  EXPECT_EQ(m.travel.safe_z_mm, defaults.travel.safe_z_mm);
  EXPECT_EQ(m.travel.reorient_threshold_rad, defaults.travel.reorient_threshold_rad);
  EXPECT_EQ(m.precision_extrusion, defaults.precision_extrusion);
  EXPECT_EQ(m.support_tool, 1);
  EXPECT_TRUE(m.start_gcode.empty());
  EXPECT_TRUE(m.description.empty());
}

TEST(MachineProfile, SingleToolDefaultsSupportToTheModelTool) {
  json j = valid_json();
  j["tools"].erase(1);
  j.erase("support_tool");
  EXPECT_EQ(maam::load_machine_profile(write_text(j.dump())).support_tool, 0);
}

TEST(MachineProfile, DirectionIsNormalised) {
  json j = valid_json();
  j["kinematics"]["rotary_axes"][0]["direction"] = {0, 2.5, 0};
  j["kinematics"]["rotary_axes"][1]["direction"] = {0, 1, 1};
  const maam::MachineProfile m = maam::load_machine_profile(write_text(j.dump()));
  EXPECT_NEAR((m.rotary[0].direction - maam::Vec3::UnitY()).norm(), 0.0, 1e-15);
  EXPECT_NEAR(m.rotary[1].direction.norm(), 1.0, 1e-15);
  EXPECT_NEAR(m.rotary[1].direction.z(), std::sqrt(0.5), 1e-15);
}

TEST(MachineProfile, CommentKeysAreAccepted) {
  json j = valid_json();
  j["_comment"] = "vendor notes";
  j["kinematics"]["linear_axes"][0]["_note"] = 3;
  EXPECT_EQ(load_error(j.dump()), "");
}

// ---- rejected profiles: each message names the file and the JSON field, and says what to fix ----

struct BrokenProfile {
  std::string label;
  std::function<std::string()> text;      //!< the profile text to load
  std::vector<std::string> expected;      //!< substrings the message must contain
};

std::string mutated(const std::function<void(json&)>& change) {
  json j = valid_json();
  change(j);
  return j.dump(2);
}

class MachineProfileRejects : public ::testing::TestWithParam<BrokenProfile> {};

TEST_P(MachineProfileRejects, WithFieldPathInMessage) {
  const BrokenProfile& c = GetParam();
  const std::string message = load_error(c.text());
  ASSERT_FALSE(message.empty()) << c.label << " was accepted";
  EXPECT_NE(message.find("profile.json"), std::string::npos) << message;
  for (const std::string& part : c.expected) EXPECT_NE(message.find(part), std::string::npos) << message;
}

const BrokenProfile kBroken[] = {
    {"WrongTypeString",
     [] { return mutated([](json& j) { j["kinematics"]["rotary_axes"][1]["max_speed_deg_s"] = "fast"; }); },
     {"/kinematics/rotary_axes/1/max_speed_deg_s: expected a number [deg/s], got a string"}},
    {"NaNString",
     [] { return mutated([](json& j) { j["kinematics"]["linear_axes"][0]["max_speed_mm_s"] = "NaN"; }); },
     {"/kinematics/linear_axes/0/max_speed_mm_s: expected a number [mm/s]", "NaN"}},
    {"OverflowingNumber",
     [] {
       std::string t = mutated([](json& j) { j["kinematics"]["rotary_axes"][0]["max_speed_deg_s"] = 12345; });
       t.replace(t.find("12345"), 5, "1e999");
       return t;
     },
     {"/kinematics/rotary_axes/0/max_speed_deg_s", "1e999"}},
    {"MissingRequiredField",
     [] { return mutated([](json& j) { j["kinematics"]["linear_axes"][2].erase("max_accel_mm_s2"); }); },
     {"/kinematics/linear_axes/2/max_accel_mm_s2: required field is missing", "[mm/s^2]"}},
    {"MissingName", [] { return mutated([](json& j) { j.erase("name"); }); }, {"/name: required field is missing"}},
    {"MissingDialect", [] { return mutated([](json& j) { j["gcode"].erase("dialect"); }); },
     {"/gcode/dialect: required field is missing"}},
    {"MissingPlatformTop", [] { return mutated([](json& j) { j["platform"].erase("top_z_mm"); }); },
     {"/platform/top_z_mm: required field is missing"}},
    {"NegativeSpeed",
     [] { return mutated([](json& j) { j["kinematics"]["rotary_axes"][0]["max_speed_deg_s"] = -50; }); },
     {"/kinematics/rotary_axes/0/max_speed_deg_s: must be greater than zero [deg/s], got -50"}},
    {"ZeroAcceleration",
     [] { return mutated([](json& j) { j["kinematics"]["linear_axes"][1]["max_accel_mm_s2"] = 0; }); },
     {"/kinematics/linear_axes/1/max_accel_mm_s2: must be greater than zero"}},
    {"ReversedRange",
     [] { return mutated([](json& j) { j["kinematics"]["linear_axes"][0]["range_mm"] = {200, -200}; }); },
     {"/kinematics/linear_axes/0/range_mm: reversed range [200, -200] [mm]", "[-200, 200]"}},
    {"ReversedRotaryRange",
     [] { return mutated([](json& j) { j["kinematics"]["rotary_axes"][0]["range_deg"] = {90, -90}; }); },
     {"/kinematics/rotary_axes/0/range_deg: reversed range"}},
    {"UnknownSide",
     [] { return mutated([](json& j) { j["kinematics"]["rotary_axes"][1]["side"] = "bed"; }); },
     {"/kinematics/rotary_axes/1/side: unknown side \"bed\"", "\"table\"", "\"head\""}},
    {"UnknownDialect", [] { return mutated([](json& j) { j["gcode"]["dialect"] = "grbl"; }); },
     {"/gcode/dialect: unknown dialect \"grbl\"", "rs274", "inverse_time", "tcp"}},
    {"DuplicateLetters",
     [] { return mutated([](json& j) { j["kinematics"]["rotary_axes"][1]["letter"] = "B"; }); },
     {"/kinematics/rotary_axes/1/letter: duplicate axis letter \"B\"", "/kinematics/rotary_axes/0/letter"}},
    {"LinearAxisOutOfOrder",
     [] { return mutated([](json& j) { j["kinematics"]["linear_axes"][0]["letter"] = "Y"; }); },
     {"/kinematics/linear_axes/0/letter", "X, Y, Z"}},
    {"BadRotaryLetter",
     [] { return mutated([](json& j) { j["kinematics"]["rotary_axes"][0]["letter"] = "E"; }); },
     {"/kinematics/rotary_axes/0/letter: unknown axis letter \"E\""}},
    {"ZeroDirection",
     [] { return mutated([](json& j) { j["kinematics"]["rotary_axes"][0]["direction"] = {0, 0, 0}; }); },
     {"/kinematics/rotary_axes/0/direction: zero direction"}},
    {"ParallelAxes",
     [] { return mutated([](json& j) { j["kinematics"]["rotary_axes"][0]["direction"] = {0, 0, -2}; }); },
     {"/kinematics/rotary_axes/1/direction: parallel"}},
    {"ShortVector",
     [] { return mutated([](json& j) { j["kinematics"]["part_origin_mm"] = {0, 40.5}; }); },
     {"/kinematics/part_origin_mm: expected 3 numbers [x, y, z] [mm], got 2"}},
    {"HeadAxisBeforeTableAxis",
     [] { return mutated([](json& j) { j["kinematics"]["rotary_axes"][0]["side"] = "head"; }); },
     {"/kinematics/rotary_axes/0/side", "list table axes first"}},
    {"ContinuousWithRange",
     [] { return mutated([](json& j) { j["kinematics"]["rotary_axes"][1]["range_deg"] = {-180, 180}; }); },
     {"/kinematics/rotary_axes/1/range_deg: a continuous axis has no range"}},
    {"LimitedAxisWithoutRange",
     [] { return mutated([](json& j) { j["kinematics"]["rotary_axes"][0].erase("range_deg"); }); },
     {"/kinematics/rotary_axes/0/range_deg: required field is missing", "continuous"}},
    {"MissingMesh", [] { return mutated([](json& j) { j["head"]["mesh"] = "meshes/no_such_head.obj"; }); },
     {"/head/mesh: mesh file not found", "no_such_head.obj"}},
    {"NonJsonBytes", [] { return std::string("\x7f\x45LF\x01\x02\xff\xfe not json"); },
     {"profile.json:1:", "not valid JSON at byte"}},
    {"TruncatedJson",
     [] {
       const std::string t = mutated([](json&) {});
       return t.substr(0, t.find("\"tools\""));
     },
     {"profile.json:", "not valid JSON"}},
    {"DuplicateKey",
     [] {
       std::string t = mutated([](json&) {});
       t.insert(t.find("\"name\""), "\"name\": \"first\",\n  ");
       return t;
     },
     {"/name: duplicate key \"name\""}},
    {"TargetOutsideBand", [] { return mutated([](json& j) { j["planner"]["target_speed_mm_s"] = 30; }); },
     {"/planner/target_speed_mm_s: 30 mm/s is outside the tip speed band [1, 25] mm/s"}},
    {"SupportToolOutOfRange", [] { return mutated([](json& j) { j["support_tool"] = 2; }); },
     {"/support_tool: tool index 2 is out of range", "0..1"}},
    {"SupportToolNotInteger", [] { return mutated([](json& j) { j["support_tool"] = 1.5; }); },
     {"/support_tool: expected an integer"}},
    {"UnknownKeyTypo",
     [] {
       return mutated([](json& j) {
         auto& axis = j["kinematics"]["rotary_axes"][1];
         axis["max_sped_deg_s"] = axis["max_speed_deg_s"];
       });
     },
     {"/kinematics/rotary_axes/1/max_sped_deg_s: unknown field", "max_speed_deg_s"}},
    {"UnsupportedSchema", [] { return mutated([](json& j) { j["schema_version"] = 2; }); },
     {"/schema_version: schema version 2 is not supported"}},
    {"NoTools", [] { return mutated([](json& j) { j["tools"] = json::array(); }); },
     {"/tools: expected at least 1 tools, got 0"}},
    {"DuplicateToolName", [] { return mutated([](json& j) { j["tools"][1]["name"] = "model"; }); },
     {"/tools/1/name: duplicate tool name"}},
    {"NegativeIdleLift", [] { return mutated([](json& j) { j["tools"][1]["idle_lift_mm"] = -5; }); },
     {"/tools/1/idle_lift_mm: must not be negative"}},
    {"KinematicsNotObject", [] { return mutated([](json& j) { j["kinematics"] = "III B/C"; }); },
     {"/kinematics: expected an object, got a string"}},
    {"SingularAngleTooLarge", [] { return mutated([](json& j) { j["planner"]["singular_angle_deg"] = 95; }); },
     {"/planner/singular_angle_deg: must be below 90"}},
    {"SingularAxisToleranceTooLarge",
     [] { return mutated([](json& j) { j["planner"]["singular_axis_tolerance_deg"] = 60; }); },
     {"/planner/singular_axis_tolerance_deg: must be at most 45", "the singular angle"}},
    {"BandReversed", [] { return mutated([](json& j) { j["planner"]["tip_speed_band_mm_s"] = {25, 1}; }); },
     {"/planner/tip_speed_band_mm_s: reversed range"}},
    {"SafeZUnreachable", [] { return mutated([](json& j) { j["travel"]["safe_z_mm"] = 900; }); },
     {"/travel/safe_z_mm: 900 mm is outside the Z range"}},
    {"MultiLineGcodeString", [] { return mutated([](json& j) { j["gcode"]["start"][0] = "G21\nG90"; }); },
     {"/gcode/start/0: one G-code line per string"}},
    {"PrecisionOutOfRange", [] { return mutated([](json& j) { j["gcode"]["precision"]["rotary"] = 12; }); },
     {"/gcode/precision/rotary: must be between 0 and 9"}},
};

INSTANTIATE_TEST_SUITE_P(Broken, MachineProfileRejects, ::testing::ValuesIn(kBroken),
                         [](const auto& test) { return test.param.label; });

TEST(MachineProfile, ParseErrorReportsTheLine) {
  const std::string message = load_error("{\n  \"schema_version\": 1,\n  \"name\": oops\n}\n");
  EXPECT_NE(message.find("profile.json:3:"), std::string::npos) << message;
}

TEST(MachineProfile, MissingFileIsAnInputError) {
  EXPECT_THROW(maam::load_machine_profile(scratch_dir() / "absent.json"), maam::InputError);
}

TEST(MachineProfile, MeshPathsAreRelativeToTheProfileFolder) {
  json j = valid_json();
  j["head"]["mesh"] = "parts/head.obj";
  const fs::path dir = scratch_dir();
  fs::create_directories(dir / "parts");
  fs::copy_file(kSourceDir / "machine_profiles/meshes/reference_head.obj", dir / "parts/head.obj",
                fs::copy_options::overwrite_existing);
  const maam::MachineProfile m = maam::load_machine_profile(write_text(j.dump()));
  EXPECT_EQ(m.head_mesh, (dir / "parts/head.obj").lexically_normal());
}

// ---- resolving names ----

class CurrentDir {
 public:
  explicit CurrentDir(const fs::path& dir) : old_(fs::current_path()) { fs::current_path(dir); }
  ~CurrentDir() { fs::current_path(old_); }

 private:
  fs::path old_;
};

TEST(MachineProfileResolve, BareNameFromRepoRoot) {
  CurrentDir here(kSourceDir);
  const fs::path found = maam::resolve_machine_profile("reference_platform_bc");
  EXPECT_TRUE(fs::equivalent(found, kShipped)) << found;
  EXPECT_EQ(maam::load_machine_profile(found).name, "reference_platform_bc");
}

TEST(MachineProfileResolve, BareNameFromASubfolderOfTheCheckout) {
  CurrentDir here(kSourceDir / "planner" / "src");
  EXPECT_TRUE(fs::equivalent(maam::resolve_machine_profile("reference_platform_bc"), kShipped));
}

TEST(MachineProfileResolve, PathIsUsedAsGiven) {
  EXPECT_TRUE(fs::equivalent(maam::resolve_machine_profile(kShipped.string()), kShipped));
  EXPECT_THROW(maam::resolve_machine_profile("no/such/profile.json"), maam::InputError);
  EXPECT_THROW(maam::resolve_machine_profile("absent.json"), maam::InputError);
}

TEST(MachineProfileResolve, UnknownNameListsWhereItLookedAndWhatExists) {
  CurrentDir here(kSourceDir);
  try {
    maam::resolve_machine_profile("no_such_machine");
    FAIL() << "an unknown name resolved";
  } catch (const maam::InputError& e) {
    const std::string message = e.what();
    EXPECT_NE(message.find("no_such_machine"), std::string::npos) << message;
    EXPECT_NE(message.find((kSourceDir / "machine_profiles").string()), std::string::npos) << message;
    // The checkout's folder, every parent's and the installed one are all listed.
    std::size_t listed = 0;
    for (auto at = message.find("/machine_profiles\n"); at != std::string::npos;
         at = message.find("/machine_profiles\n", at + 1))
      ++listed;
    EXPECT_GE(listed, 3u) << message;
    EXPECT_NE(message.find("reference_platform_bc"), std::string::npos) << message;
  }
}
