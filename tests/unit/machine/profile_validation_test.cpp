// Profile validation beyond single fields: the schema pass lists every problem, every numeric
// field of the reference profile is type-checked by name, meshes must be closed, and the
// dialect-specific rules hold.
#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <functional>
#include <random>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "maam/error.hpp"
#include "maam/io/mesh.hpp"
#include "maam/machine/machine_meshes.hpp"
#include "maam/machine/machine_profile.hpp"

namespace fs = std::filesystem;
using nlohmann::json;

namespace {

const fs::path kProfiles = fs::path(MAAM_SOURCE_DIR) / "machine_profiles";

fs::path scratch() {
  const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
  const fs::path dir = fs::temp_directory_path() / ("maam_validation_" + std::to_string(::getpid())) /
                       (std::string(info->test_suite_name()) + "_" + info->name());
  fs::create_directories(dir);
  return dir;
}

json reference() {
  std::ifstream in(kProfiles / "reference_platform_bc.json");
  json j = json::parse(in);
  j["head"]["mesh"] = (kProfiles / "meshes" / "reference_head.obj").string();
  j["platform"]["mesh"] = (kProfiles / "meshes" / "reference_platform.obj").string();
  return j;
}

std::string load_error(const json& j, const fs::path& dir) {
  const fs::path file = dir / "profile.json";
  std::ofstream(file) << j.dump(2);
  try {
    maam::load_machine_profile(file);
  } catch (const maam::InputError& e) {
    return e.what();
  }
  return "";
}

//! JSON pointers of every number in `j`.
void numeric_pointers(const json& j, const std::string& at, std::vector<std::string>& out) {
  if (j.is_number()) out.push_back(at);
  else if (j.is_object())
    for (const auto& [key, value] : j.items()) numeric_pointers(value, at + "/" + key, out);
  else if (j.is_array())
    for (std::size_t i = 0; i < j.size(); ++i) numeric_pointers(j[i], at + "/" + std::to_string(i), out);
}

}  // namespace

TEST(ProfileValidation, EveryNumericFieldAsAStringIsRejectedByName) {
  const json base = reference();
  std::vector<std::string> pointers;
  numeric_pointers(base, "", pointers);
  ASSERT_GT(pointers.size(), 50u);  // axes, vectors, ranges, speeds, precisions, travel ...
  const fs::path dir = scratch();
  for (const std::string& p : pointers) {
    json j = base;
    const json::json_pointer ptr(p);
    j[ptr] = j[ptr].dump();  // 40 becomes "40"
    const std::string message = load_error(j, dir);
    ASSERT_FALSE(message.empty()) << p << " accepted as a string";
    EXPECT_NE(message.find(p + ": "), std::string::npos) << p << " not named in:\n" << message;
    EXPECT_NE(message.find("string"), std::string::npos) << message;
  }
}

TEST(ProfileValidation, SeveralProblemsAreAllListed) {
  json j = reference();
  j["kinematics"]["rotary_axes"][1]["max_speed_deg_s"] = "fast";
  j["gcode"]["dialect"] = "grbl";
  j["platform"].erase("top_z_mm");
  j["travel"]["lift_mmm"] = 2;
  j["tools"][0]["offset_mm"] = {0, 0};
  const std::string message = load_error(j, scratch());
  for (const char* field : {"/kinematics/rotary_axes/1/max_speed_deg_s: ", "/gcode/dialect: ", "/platform/top_z_mm: ",
                            "/travel/lift_mmm: ", "/tools/0/offset_mm: "})
    EXPECT_NE(message.find(field), std::string::npos) << field << " missing from:\n" << message;
  EXPECT_NE(message.find("5 problems"), std::string::npos) << message;
  // Every line names the file.
  std::size_t lines = 0, named = 0, pos = 0;
  while (pos < message.size()) {
    const std::size_t end = std::min(message.find('\n', pos), message.size());
    const std::string line = message.substr(pos, end - pos);
    ++lines;
    named += line.find("profile.json") != std::string::npos ? 1 : 0;
    pos = end + 1;
  }
  EXPECT_EQ(lines, named);
}

TEST(ProfileValidation, SeveralSemanticProblemsAreAllListed) {
  json j = reference();
  j["kinematics"]["linear_axes"][0]["range_mm"] = {200, -200};  // valid for the schema, reversed
  j["planner"]["target_speed_mm_s"] = 30;                        // outside the band
  j["head"]["mesh"] = "meshes/no_such_head.obj";
  j["gcode"]["precision"]["rotary"] = 12;
  const std::string message = load_error(j, scratch());
  for (const char* field : {"/kinematics/linear_axes/0/range_mm: reversed range", "/planner/target_speed_mm_s: 30 mm/s",
                            "/head/mesh: mesh file not found", "/gcode/precision/rotary: "})
    EXPECT_NE(message.find(field), std::string::npos) << field << " missing from:\n" << message;
  EXPECT_NE(message.find("4 problems"), std::string::npos) << message;
}

//! The reference machine behind a LinuxCNC controller with the extruder on `axis`.
static void linuxcnc(json& j, const char* axis, const std::vector<std::string>& start) {
  j["gcode"]["controller"] = "linuxcnc";
  j["gcode"]["extruder_axis"] = axis;
  j["gcode"]["start"] = start;
}

struct Broken {
  std::string label;
  std::function<void(json&, const fs::path&)> change;
  std::vector<std::string> expected;
};

class ProfileValidationRejects : public ::testing::TestWithParam<Broken> {};

TEST_P(ProfileValidationRejects, NamingTheField) {
  const fs::path dir = scratch();
  json j = reference();
  GetParam().change(j, dir);
  const std::string message = load_error(j, dir);
  ASSERT_FALSE(message.empty()) << GetParam().label << " accepted";
  for (const std::string& part : GetParam().expected) EXPECT_NE(message.find(part), std::string::npos) << message;
}

const Broken kBroken[] = {
    {"OpenMesh",
     [](json& j, const fs::path& dir) {
       maam::TriangleMesh mesh = maam::make_head_mesh({});
       mesh.triangles.pop_back();
       maam::save_obj(mesh, dir / "open.obj");
       j["head"]["mesh"] = (dir / "open.obj").string();
     },
     {"/head/mesh: mesh", "is not closed", "edges"}},
    {"MeshNotObj",
     [](json& j, const fs::path& dir) {
       std::ofstream(dir / "garbage.obj", std::ios::binary) << std::string("\x89PNG\r\n\x1a\n\x00\x01", 10);
       j["platform"]["mesh"] = (dir / "garbage.obj").string();
     },
     {"/platform/mesh: "}},
    {"RrfWithRotationalLetters",
     [](json& j, const fs::path&) { j["gcode"]["dialect"] = "rrf_combined"; },
     {"/kinematics/rotary_axes/0/letter: rrf_combined needs the rotaries on U, V or W"}},
    {"MinFeedrateOutsideMarlin",
     [](json& j, const fs::path&) { j["gcode"]["min_feedrate_mm_s"] = 0.5; },
     {"/gcode/min_feedrate_mm_s: only Marlin has a minimum feedrate"}},
    {"NegativeMarlinFloor",
     [](json& j, const fs::path&) {
       j["gcode"]["dialect"] = "marlin";
       j["gcode"]["min_travel_feedrate_mm_s"] = -1;
     },
     {"/gcode/min_travel_feedrate_mm_s: must not be negative"}},
    {"PlatformAbovePartOrigin", [](json& j, const fs::path&) { j["platform"]["top_z_mm"] = 45; },
     {"/platform/top_z_mm: the platform top (45 mm) is above the part origin"}},
    {"NaNSpeedAsBareWord",
     [](json& j, const fs::path&) { j["kinematics"]["rotary_axes"][0]["max_speed_deg_s"] = nullptr; },
     {"/kinematics/rotary_axes/0/max_speed_deg_s: "}},
    {"AxisLetterAsNumber", [](json& j, const fs::path&) { j["kinematics"]["rotary_axes"][0]["letter"] = 2; },
     {"/kinematics/rotary_axes/0/letter: "}},
    {"ExtruderAxisWithoutLinuxcnc", [](json& j, const fs::path&) { j["gcode"]["extruder_axis"] = "A"; },
     {"/gcode/extruder_axis: only a LinuxCNC controller drives the extruder as an axis"}},
    {"LinuxcncWithoutExtruderAxis",
     [](json& j, const fs::path&) {
       j["gcode"]["controller"] = "linuxcnc";
       j["gcode"]["start"] = {"G21"};
     },
     {"/gcode: a LinuxCNC controller drives the extruder as an axis of its own"}},
    {"LinuxcncEWordInStart", [](json& j, const fs::path&) { linuxcnc(j, "A", {"G21", "G92 E0"}); },
     {"/gcode/start/1: LinuxCNC has no E word: the extruder is axis A (G92 A0 to zero it)"}},
    {"LinuxcncM83InEnd",
     [](json& j, const fs::path&) {
       linuxcnc(j, "A", {"G21"});
       j["gcode"]["end"] = {"M83 ; relative", "M2"};
     },
     {"/gcode/end/0: LinuxCNC has no M82/M83"}},
    {"LinuxcncKinematicsSwitchUnsynchronised", [](json& j, const fs::path&) { linuxcnc(j, "A", {"G21", "M68 E3 Q1"}); },
     {"/gcode/start/1: an M68, which may switch the kinematics, must follow \"M66 E0 L0\""}},
    {"LinuxcncLineTooLong", [](json& j, const fs::path&) { linuxcnc(j, "A", {"G21 ; " + std::string(260, 'x')}); },
     {"/gcode/start/0: longer than the 252 characters LinuxCNC reads in a line"}},
    {"ExtruderAxisIsARotary", [](json& j, const fs::path&) { linuxcnc(j, "C", {"G21"}); },
     {"/gcode/extruder_axis: axis C is a rotary axis of this machine"}},
    {"UnknownController", [](json& j, const fs::path&) { j["gcode"]["controller"] = "mach3"; },
     {"/gcode/controller: "}},
};

INSTANTIATE_TEST_SUITE_P(Kinds, ProfileValidationRejects, ::testing::ValuesIn(kBroken),
                         [](const auto& test) { return test.param.label; });

TEST(ProfileValidation, ShippedProfilesAreValidAndReferToTheSchema) {
  std::size_t count = 0;
  for (const auto& entry : fs::directory_iterator(kProfiles)) {
    if (entry.path().extension() != ".json") continue;
    ++count;
    EXPECT_NO_THROW(maam::load_machine_profile(entry.path())) << entry.path();
    std::ifstream in(entry.path());
    const json j = json::parse(in);
    EXPECT_EQ(j.value("$schema", ""), "schema/machine_profile.schema.json") << entry.path();
  }
  EXPECT_EQ(count, 7u);
}

TEST(ProfileValidation, SchemaFileIsDraft07) {
  std::ifstream in(kProfiles / "schema" / "machine_profile.schema.json");
  const json schema = json::parse(in);
  EXPECT_EQ(schema["$schema"], "http://json-schema.org/draft-07/schema#");
  // Every top-level section the loader reads is described.
  for (const char* key : {"schema_version", "name", "kinematics", "tools", "planner", "extrusion", "platform", "head",
                          "gcode", "travel"})
    EXPECT_TRUE(schema["properties"].contains(key)) << key;
}

// `maam-fixtures machine-meshes machine_profiles/meshes` reproduces every shipped mesh.
TEST(ProfileValidation, ShippedMeshesAreTheGeneratorsOutput) {
  const fs::path dir = scratch();
  std::size_t shipped_files = 0;
  for (const auto& entry : fs::directory_iterator(kProfiles / "meshes")) shipped_files += entry.path().extension() == ".obj";
  const auto meshes = maam::shipped_machine_meshes();
  EXPECT_EQ(meshes.size(), shipped_files);
  auto bytes = [](const fs::path& f) {
    std::ifstream in(f, std::ios::binary);
    return std::string(std::istreambuf_iterator<char>(in), {});
  };
  for (const maam::ShippedMesh& m : meshes) {
    maam::save_obj(m.mesh, dir / m.file);
    EXPECT_EQ(bytes(dir / m.file), bytes(kProfiles / "meshes" / m.file)) << m.file;
  }
}

// Seeded random damage to the reference profile: any leaf replaced by another type or a hostile
// number, the text cut anywhere, random bytes. Loading either succeeds or throws InputError; it
// never crashes or throws anything else.
TEST(ProfileValidation, RandomDamageIsAnInputErrorNeverACrash) {
  const json base = reference();
  std::vector<std::string> leaves;
  std::function<void(const json&, const std::string&)> walk = [&](const json& j, const std::string& at) {
    if (j.is_object())
      for (const auto& [key, value] : j.items()) walk(value, at + "/" + key);
    else if (j.is_array())
      for (std::size_t i = 0; i < j.size(); ++i) walk(j[i], at + "/" + std::to_string(i));
    if (!at.empty()) leaves.push_back(at);
  };
  walk(base, "");
  const json replacements[] = {nullptr, true, "x", json::array(), json::object(), -1, 0, 1e308, -1e308,
                               json::array({1, 2, 3, 4}), 4294967296LL, 0.5};
  std::mt19937_64 rng(20261214);
  const fs::path dir = scratch();
  const std::string text = base.dump(2);
  std::size_t rejected = 0;
  auto try_load = [&](const std::string& bytes) {
    const fs::path file = dir / "profile.json";
    std::ofstream(file, std::ios::binary) << bytes;
    try {
      maam::load_machine_profile(file);
    } catch (const maam::InputError& e) {
      ++rejected;
      EXPECT_NE(std::string(e.what()).find("profile.json"), std::string::npos) << e.what();
    } catch (const std::exception& e) {
      ADD_FAILURE() << "not an InputError: " << e.what() << "\n" << bytes.substr(0, 200);
    }
  };
  for (int i = 0; i < 120; ++i) {
    json j = base;
    const std::string& leaf = leaves[rng() % leaves.size()];
    j[json::json_pointer(leaf)] = replacements[rng() % std::size(replacements)];
    try_load(j.dump());
  }
  for (int i = 0; i < 40; ++i) try_load(text.substr(0, rng() % text.size()));
  for (int i = 0; i < 20; ++i) {
    std::string bytes(rng() % 200, '\0');
    for (char& c : bytes) c = char(rng() % 256);
    try_load(bytes);
  }
  EXPECT_GT(rejected, 140u);
}
