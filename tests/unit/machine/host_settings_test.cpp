// The slicer's own settings: Cura's bed coordinates onto the part frame, its filament and bead sizes.
#include <gtest/gtest.h>

#include "maam/machine/host_settings.hpp"
#include "test_machines.hpp"

namespace maam {
namespace {

TEST(HostSettings, ReadsCurasNamesAndNamesWhatItCannotUse) {
  const HostSettings h = read_host_settings({{"machine_width", "235"}, {"machine_depth", "220.5"},
                                             {"machine_center_is_zero", "False"}, {"material_diameter", "2.85"},
                                             {"line_width", "0.4"}, {"layer_height", "0.12"}, {"machine_name", "x"}});
  EXPECT_TRUE(h.bed_framed());
  EXPECT_DOUBLE_EQ(*h.bed_width_mm, 235.0);
  EXPECT_DOUBLE_EQ(*h.bed_depth_mm, 220.5);
  EXPECT_FALSE(*h.centre_is_zero);
  EXPECT_DOUBLE_EQ(*h.filament_diameter_mm, 2.85);
  EXPECT_DOUBLE_EQ(*h.line_width_mm, 0.4);
  EXPECT_DOUBLE_EQ(*h.layer_height_mm, 0.12);
  EXPECT_TRUE(h.problems.empty());

  const HostSettings bad = read_host_settings({{"machine_width", "wide"}, {"material_diameter", "-1"},
                                               {"machine_center_is_zero", "perhaps"}});
  ASSERT_EQ(bad.problems.size(), 3u);
  EXPECT_NE(bad.problems[0].find("machine_center_is_zero"), std::string::npos);
  EXPECT_NE(bad.problems[1].find("machine_width = 'wide'"), std::string::npos);
  EXPECT_NE(bad.problems[2].find("material_diameter"), std::string::npos);
  EXPECT_FALSE(bad.filament_diameter_mm.has_value());
  EXPECT_TRUE(read_host_settings({{"maam_enable", "True"}}).empty());
}

TEST(HostSettings, TheBedsCentreLiesOverThePartOriginAndItsSurfaceIsThePlatformTop) {
  const MachineProfile p = test::reference_machine();
  const double platform_z = p.platform_top_part_z_mm();
  const HostSettings corner = read_host_settings({{"machine_width", "200"}, {"machine_depth", "180"}});
  const Vec3 a = host_offset_mm(corner, p);
  EXPECT_DOUBLE_EQ(a.x(), -100.0);
  EXPECT_DOUBLE_EQ(a.y(), -90.0);
  EXPECT_DOUBLE_EQ(a.z(), platform_z);
  const HostSettings centred =
      read_host_settings({{"machine_width", "200"}, {"machine_depth", "180"}, {"machine_center_is_zero", "True"}});
  EXPECT_TRUE(host_offset_mm(centred, p).isApprox(Vec3(0.0, 0.0, platform_z)));
  // A host that says nothing of a bed writes the part frame (the tool-vector dialect).
  EXPECT_TRUE(host_offset_mm(read_host_settings({{"line_width", "0.4"}}), p).isZero());
  EXPECT_NE(describe_host_settings(corner, p).find("X100.000 Y90.000 Z0"), std::string::npos);
  EXPECT_TRUE(describe_host_settings({}, p).empty());
}

TEST(HostSettings, TheHostsFilamentAndBeadSizesWin) {
  MachineProfile p = test::reference_machine();
  const double max = p.thickness_max_mm;
  apply_host_settings(read_host_settings({{"material_diameter", "2.85"}, {"line_width", "0.45"}, {"layer_height", "0.06"}}), p);
  EXPECT_DOUBLE_EQ(p.filament_diameter_mm, 2.85);
  EXPECT_DOUBLE_EQ(p.default_width_mm, 0.45);
  EXPECT_DOUBLE_EQ(p.thickness_min_mm, 0.06) << "thinner layers than the profile's range: the range takes them in";
  EXPECT_DOUBLE_EQ(p.thickness_max_mm, max);
}

}  // namespace
}  // namespace maam
