// Further machine parts from the profile: read with their frame, and missed by the head as the
// platform is, whether they ride on the table with the part or stay fixed in the machine frame.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>

#include "e2e_support.hpp"
#include "maam/collision/collision_exact.hpp"
#include "maam/collision/collision_fast.hpp"
#include "maam/collision/collision_model.hpp"
#include "maam/error.hpp"
#include "maam/fixtures/collision_fixtures.hpp"
#include "maam/machine/machine_meshes.hpp"
#include "maam/machine/machine_profile.hpp"
#include "test_machines.hpp"

namespace maam {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

const fs::path kProfiles = fs::path(MAAM_SOURCE_DIR) / "machine_profiles";

json reference_with_parts() {
  std::ifstream in(kProfiles / "reference_platform_bc.json");
  json j = json::parse(in);
  j["head"]["mesh"] = (kProfiles / "meshes" / "reference_head.obj").string();
  j["platform"]["mesh"] = (kProfiles / "meshes" / "reference_platform.obj").string();
  j["machine_parts"] = json::array(
      {{{"name", "clamp"}, {"mesh", (kProfiles / "meshes" / "reference_platform.obj").string()}, {"rides_with", "table"}},
       {{"name", "column"}, {"mesh", (kProfiles / "meshes" / "reference_head.obj").string()}, {"rides_with", "frame"}}});
  return j;
}

std::string load_error(const json& j) {
  const fs::path file = test::scratch_dir("parts") / "profile.json";
  std::ofstream(file) << j.dump(2);
  try {
    load_machine_profile(file);
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

TEST(MachineParts, ProfileReadsThemWithTheirFrameAndNamesBadFields) {
  const fs::path file = test::scratch_dir("parts") / "profile.json";
  std::ofstream(file) << reference_with_parts().dump(2);
  const MachineProfile m = load_machine_profile(file);
  ASSERT_EQ(m.machine_parts.size(), 2u);
  EXPECT_EQ(m.machine_parts[0].name, "clamp");
  EXPECT_TRUE(m.machine_parts[0].on_table);
  EXPECT_FALSE(m.machine_parts[1].on_table);
  const CollisionMeshes meshes = load_collision_meshes(m);
  EXPECT_EQ(meshes.table_parts.size(), 1u);
  EXPECT_EQ(meshes.frame_parts.size(), 1u);

  json bad = reference_with_parts();
  bad["machine_parts"][0]["rides_with"] = "gantry";
  EXPECT_NE(load_error(bad).find("/machine_parts/0/rides_with"), std::string::npos) << load_error(bad);
  bad = reference_with_parts();
  bad["machine_parts"][1]["mesh"] = "missing.obj";
  EXPECT_NE(load_error(bad).find("/machine_parts/1/mesh"), std::string::npos) << load_error(bad);
  bad = reference_with_parts();
  bad["machine_parts"][1].erase("name");
  EXPECT_NE(load_error(bad).find("/machine_parts/1"), std::string::npos) << load_error(bad);
}

//! A small closed disc mesh standing at `centre` (machine frame at the zero pose).
TriangleMesh disc_at(const Vec3& centre) {
  SteppedPlatform p;
  p.top_radius_mm = 2.0, p.top_z_mm = 1.0, p.flange_radius_mm = 3.0, p.flange_top_z_mm = 0.0, p.bottom_z_mm = -1.0;
  p.segments = 24;
  TriangleMesh m = make_platform_mesh(p);
  for (auto& v : m.vertices) v += centre.cast<float>();
  return m;
}

TEST(MachineParts, TheHeadMissesPartsOnTheTableAndInTheFrame) {
  MachineProfile profile = test::reference_machine();
  SampleModel model = make_leaning_plate(12.0, 60.0);
  for (Layer& l : model.job.layers)
    for (Toolpath& p : l.toolpaths)
      for (Waypoint& w : p.waypoints) w.thickness_mm = 0.4;
  const Waypoint& w = model.job.layers[0].toolpaths[0].waypoints[3];
  const KinematicChain chain = profile.chain();
  AxisConfig q;
  q.rotary_rad = chain.inverse_orientation(Vec3(0.2, 0.0, 1.0).normalized()).rotary_rad[0];
  q.linear_mm = chain.linear_for(w.position_mm, q.rotary_rad, Vec3::Zero());
  const CandidatePose pose{&w, q, 0};

  CollisionMeshes plain{make_reference_carriage_mesh(), make_platform_mesh({}), {}, {}};
  const CollisionModel without(profile, plain, model.job);
  ASSERT_TRUE(ExactCollisionChecker(without).is_valid(pose));
  ASSERT_TRUE(FastCollisionChecker(without).is_valid(pose));

  // 12 mm up the nozzle, where the head is wide: in the part frame (a clamp) or the machine frame.
  const Vec3 up_part = without.head_to_part(q, 0) * Vec3(0, 0, 12);
  const Vec3 up_machine = without.head_to_machine(q, 0) * Vec3(0, 0, 12);
  CollisionMeshes clamp = plain, column = plain;
  clamp.table_parts.push_back(disc_at(up_part + profile.part_origin_mm));
  column.frame_parts.push_back(disc_at(up_machine));
  for (const CollisionMeshes* meshes : {&clamp, &column}) {
    const CollisionModel with(profile, *meshes, model.job);
    const ExactCollisionChecker exact(with);
    const FastCollisionChecker fast(with);
    EXPECT_FALSE(exact.is_valid(pose));
    EXPECT_FALSE(fast.is_valid(pose));
    EXPECT_GT(exact.penetration_mm(pose), 0.0);
    EXPECT_GT(fast.penetration_mm(pose), 0.0);
    // A move that passes through the part's place collides too, one far from it does not.
    AxisConfig away = q;
    away.linear_mm += Vec3(0, 0, 60);
    const CandidatePose high{&w, away, 0};
    EXPECT_FALSE(exact.check_motion(high, pose));
    EXPECT_FALSE(fast.check_motion(high, pose));
  }
}

}  // namespace
}  // namespace maam
