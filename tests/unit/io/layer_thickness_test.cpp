#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include "maam/error.hpp"
#include "maam/io/layer_thickness.hpp"
#include "maam/io/mesh.hpp"
#include "maam/io/waypoint_reader.hpp"

namespace {

namespace fs = std::filesystem;
using maam::Vec3;

class LayerThicknessTest : public ::testing::Test {
 protected:
  void SetUp() override {
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    dir_ = fs::temp_directory_path() /
           ("maam_thickness_" + std::string(info->name()) + "_" + std::to_string(std::random_device{}()));
    fs::create_directories(dir_ / "layer");
    fs::create_directories(dir_ / "waypoint");
  }
  void TearDown() override {
    std::error_code ec;
    fs::remove_all(dir_, ec);
  }
  fs::path layers() const { return dir_ / "layer"; }
  fs::path dir_;
};

//! Square plane z = `z_mm` of half size `half_mm`, split into n x n cells.
maam::TriangleMesh plane(double z_mm, double half_mm = 20.0, int n = 4) {
  maam::TriangleMesh mesh;
  for (int j = 0; j <= n; ++j)
    for (int i = 0; i <= n; ++i)
      mesh.vertices.emplace_back(static_cast<float>(-half_mm + 2 * half_mm * i / n),
                                 static_cast<float>(-half_mm + 2 * half_mm * j / n), static_cast<float>(z_mm));
  const auto at = [n](int i, int j) { return static_cast<std::uint32_t>(j * (n + 1) + i); };
  for (int j = 0; j < n; ++j)
    for (int i = 0; i < n; ++i) {
      mesh.triangles.push_back({at(i, j), at(i + 1, j), at(i + 1, j + 1)});
      mesh.triangles.push_back({at(i, j), at(i + 1, j + 1), at(i, j + 1)});
    }
  return mesh;
}

//! Upper cap (polar angle up to 80 deg) of a sphere of radius `r_mm` about the origin.
maam::TriangleMesh sphere_cap(double r_mm, int rings = 96, int sectors = 192) {
  maam::TriangleMesh mesh;
  const double max_polar = maam::deg_to_rad(80.0);
  mesh.vertices.emplace_back(0.f, 0.f, static_cast<float>(r_mm));
  for (int k = 1; k <= rings; ++k) {
    const double polar = max_polar * k / rings;
    for (int s = 0; s < sectors; ++s) {
      const double azimuth = 2 * maam::kPi * s / sectors;
      mesh.vertices.emplace_back(static_cast<float>(r_mm * std::sin(polar) * std::cos(azimuth)),
                                 static_cast<float>(r_mm * std::sin(polar) * std::sin(azimuth)),
                                 static_cast<float>(r_mm * std::cos(polar)));
    }
  }
  const auto at = [sectors](int k, int s) { return static_cast<std::uint32_t>(1 + (k - 1) * sectors + s % sectors); };
  for (int s = 0; s < sectors; ++s) mesh.triangles.push_back({0, at(1, s), at(1, s + 1)});
  for (int k = 1; k < rings; ++k)
    for (int s = 0; s < sectors; ++s) {
      mesh.triangles.push_back({at(k, s), at(k + 1, s), at(k + 1, s + 1)});
      mesh.triangles.push_back({at(k, s), at(k + 1, s + 1), at(k, s + 1)});
    }
  return mesh;
}

//! A layer of one toolpath: a grid of waypoints at height z with one orientation.
maam::Layer grid_layer(const std::string& name, double z_mm, const Vec3& normal, double half_mm = 5.0,
                       double step_mm = 0.25, double x_offset_mm = 0.0) {
  maam::Layer layer;
  layer.name = name;
  layer.toolpaths.emplace_back();
  for (double y = -half_mm; y <= half_mm + 1e-9; y += step_mm)
    for (double x = -half_mm; x <= half_mm + 1e-9; x += step_mm) {
      maam::Waypoint w;
      w.position_mm = Vec3(x + x_offset_mm, y, z_mm);
      w.orientation = normal.normalized();
      layer.toolpaths.back().waypoints.push_back(w);
    }
  return layer;
}

void number_waypoints(maam::PrintJob& job) {
  std::size_t id = 0;
  for (auto& layer : job.layers)
    for (auto& path : layer.toolpaths)
      for (auto& w : path.waypoints) w.id = id++;
}

std::vector<double> thicknesses(const maam::Layer& layer) {
  std::vector<double> out;
  for (const auto& path : layer.toolpaths)
    for (const auto& w : path.waypoints) out.push_back(w.thickness_mm);
  return out;
}

//! Every thickness of the layer lies within `tolerance` of `expected`.
::testing::AssertionResult all_near(const maam::Layer& layer, double expected, double tolerance) {
  std::size_t i = 0;
  for (const double t : thicknesses(layer)) {
    if (std::abs(t - expected) > tolerance)
      return ::testing::AssertionFailure() << "layer " << layer.name << " waypoint " << i << ": thickness " << t
                                           << ", expected " << expected;
    ++i;
  }
  if (i == 0) return ::testing::AssertionFailure() << "layer " << layer.name << " is empty";
  return ::testing::AssertionSuccess();
}

std::size_t size_of(const maam::Layer& layer) { return thicknesses(layer).size(); }

TEST_F(LayerThicknessTest, StackedPlanesMeasureTheGapToTheSurfaceBelow) {
  maam::PrintJob job;
  for (int k = 0; k < 4; ++k) {
    const double z = 0.2 + 0.3 * k;
    job.layers.push_back(grid_layer(std::to_string(k), z, Vec3::UnitZ()));
    maam::save_obj(plane(z), layers() / (std::to_string(k) + ".obj"));
  }
  number_waypoints(job);
  maam::ThicknessOptions options;
  options.layer_folder = layers();
  const maam::ThicknessStats stats = maam::assign_layer_thickness(job, options, false);
  EXPECT_TRUE(all_near(job.layers[0], 0.2, 1e-6));  // to the platform
  for (int k = 1; k < 4; ++k) EXPECT_TRUE(all_near(job.layers[k], 0.3, 1e-5));
  EXPECT_EQ(stats.source, "layer_surfaces");
  EXPECT_EQ(stats.surfaces_loaded, 4u);
  EXPECT_EQ(stats.triangles, 4u * 32u);
  EXPECT_EQ(stats.platform, size_of(job.layers[0]));
  EXPECT_EQ(stats.rays, 3 * size_of(job.layers[0]));
  EXPECT_EQ(stats.clamped_low + stats.clamped_high, 0u);
  EXPECT_EQ(stats.fallback_layers, 0u);
}

TEST_F(LayerThicknessTest, TiltedNormalsMeasureAlongTheNozzleAxis) {
  const Vec3 tilted(0.0, std::sin(maam::deg_to_rad(30.0)), std::cos(maam::deg_to_rad(30.0)));
  maam::PrintJob job;
  for (int k = 0; k < 3; ++k) {
    const double z = 0.2 + 0.3 * k;
    job.layers.push_back(grid_layer(std::to_string(k), z, tilted));
    maam::save_obj(plane(z), layers() / (std::to_string(k) + ".obj"));
  }
  maam::ThicknessOptions options;
  options.layer_folder = layers();
  maam::assign_layer_thickness(job, options, false);
  const double c = std::cos(maam::deg_to_rad(30.0));
  EXPECT_TRUE(all_near(job.layers[0], 0.2 / c, 1e-6));
  EXPECT_TRUE(all_near(job.layers[1], 0.3 / c, 1e-5));
  EXPECT_TRUE(all_near(job.layers[2], 0.3 / c, 1e-5));
}

TEST_F(LayerThicknessTest, HorizontalNozzleUsesTheVerticalDistanceToThePlatform) {
  maam::PrintJob job;
  job.layers.push_back(grid_layer("0", 0.4, Vec3::UnitX(), 1.0, 0.5));
  maam::ThicknessOptions options;
  options.platform_z_mm = -0.5;
  const maam::ThicknessStats stats = maam::assign_layer_thickness(job, options, false);
  EXPECT_TRUE(all_near(job.layers[0], 0.9, 1e-12));
  EXPECT_EQ(stats.platform, size_of(job.layers[0]));
  EXPECT_EQ(stats.rays, 0u);
}

TEST_F(LayerThicknessTest, ConcentricSpheresMeasureRadially) {
  maam::PrintJob job;
  const double radius0 = 10.0, gap = 0.4;
  for (int k = 0; k < 3; ++k) {
    const double r = radius0 + gap * k;
    maam::save_obj(sphere_cap(r), layers() / (std::to_string(k) + ".obj"));
    maam::Layer layer;
    layer.name = std::to_string(k);
    layer.toolpaths.emplace_back();
    for (int ring = 0; ring <= 12; ++ring)
      for (int s = 0; s < 40; ++s) {
        const double polar = maam::deg_to_rad(5.0 * ring), azimuth = 2 * maam::kPi * (s + 0.37) / 40;
        const Vec3 n(std::sin(polar) * std::cos(azimuth), std::sin(polar) * std::sin(azimuth), std::cos(polar));
        maam::Waypoint w;
        w.position_mm = r * n;
        w.orientation = n;
        layer.toolpaths.back().waypoints.push_back(w);
      }
    job.layers.push_back(std::move(layer));
  }
  maam::ThicknessOptions options;
  options.layer_folder = layers();
  const maam::ThicknessStats stats = maam::assign_layer_thickness(job, options, false);
  // Layer 0 goes all the way down to the platform (R along the radius): clamped to the maximum.
  EXPECT_TRUE(all_near(job.layers[0], options.max_mm, 0.0));
  EXPECT_EQ(stats.clamped_high, size_of(job.layers[0]));
  // The tessellation's chord error is below 0.005 mm at these radii.
  EXPECT_TRUE(all_near(job.layers[1], gap, 5e-3));
  EXPECT_TRUE(all_near(job.layers[2], gap, 5e-3));
}

TEST_F(LayerThicknessTest, OnlyLayersPrintedBeforeCount) {
  // Print order 0 (z 0.3), 1 (z 0.9), 2 (z 0.6): layer 2's surface lies under layer 1 but is printed
  // after it, so layer 1 still measures down to layer 0.
  maam::PrintJob job;
  const double heights[] = {0.3, 0.9, 0.6};
  for (int k = 0; k < 3; ++k) {
    job.layers.push_back(grid_layer(std::to_string(k), heights[k], Vec3::UnitZ(), 2.0, 0.5));
    maam::save_obj(plane(heights[k]), layers() / (std::to_string(k) + ".obj"));
  }
  maam::ThicknessOptions options;
  options.layer_folder = layers();
  maam::assign_layer_thickness(job, options, false);
  EXPECT_TRUE(all_near(job.layers[1], 0.6, 1e-5));
  EXPECT_TRUE(all_near(job.layers[2], 0.3, 1e-5));
}

TEST_F(LayerThicknessTest, MissingSurfaceIsStoodInForByItsWaypoints) {
  maam::PrintJob job;
  for (int k = 0; k < 3; ++k) {
    const double z = 0.2 + 0.3 * k;
    job.layers.push_back(grid_layer(std::to_string(k), z, Vec3::UnitZ()));
    if (k != 1) maam::save_obj(plane(z), layers() / (std::to_string(k) + ".obj"));
  }
  maam::ThicknessOptions options;
  options.layer_folder = layers();
  const maam::ThicknessStats stats = maam::assign_layer_thickness(job, options, false);
  EXPECT_EQ(stats.source, "layer_surfaces");
  EXPECT_EQ(stats.surfaces_loaded, 2u);
  EXPECT_EQ(stats.fallback_layers, 1u);
  EXPECT_EQ(stats.missing_surfaces, std::vector<std::string>{"1"});
  EXPECT_TRUE(all_near(job.layers[1], 0.3, 1e-5));  // its own rays still reach layer 0's surface
  EXPECT_TRUE(all_near(job.layers[2], 0.3, 1e-5));  // layer 2 stops at layer 1's waypoints
  EXPECT_EQ(stats.waypoint_hits, size_of(job.layers[2]));
}

TEST_F(LayerThicknessTest, WithoutSurfacesEarlierWaypointsAreUsed) {
  // Layer 1 is shifted 0.1 mm sideways: the thickness is still the distance along the axis to the
  // bead centre below, not to the skin of the sphere standing for it.
  maam::PrintJob job;
  job.layers.push_back(grid_layer("0", 0.2, Vec3::UnitZ(), 3.0, 0.25));
  job.layers.push_back(grid_layer("1", 0.5, Vec3::UnitZ(), 3.0, 0.25, 0.1));
  job.layers.push_back(grid_layer("2", 0.75, Vec3::UnitZ(), 3.0, 0.25));
  maam::Waypoint outside;  // nothing below it but the platform
  outside.position_mm = Vec3(40, 40, 0.75);
  job.layers[2].toolpaths.push_back({{outside}});
  maam::ThicknessOptions options;
  options.layer_folder = dir_ / "no_layers_here";
  const maam::ThicknessStats stats = maam::assign_layer_thickness(job, options, false);
  EXPECT_EQ(stats.source, "earlier_waypoints");
  EXPECT_EQ(stats.surfaces_loaded, 0u);
  EXPECT_EQ(stats.fallback_layers, 0u);
  EXPECT_TRUE(all_near(job.layers[0], 0.2, 1e-12));
  EXPECT_TRUE(all_near(job.layers[1], 0.3, 1e-6));
  const auto last = thicknesses(job.layers[2]);
  for (std::size_t i = 0; i + 1 < last.size(); ++i) ASSERT_NEAR(last[i], 0.25, 1e-6) << i;
  EXPECT_NEAR(last.back(), 0.75, 1e-12);  // straight down to the platform
  EXPECT_EQ(stats.platform, size_of(job.layers[0]) + 1);
  EXPECT_EQ(stats.waypoint_hits, stats.rays - 1);
}

TEST_F(LayerThicknessTest, ThicknessIsClampedAndCounted) {
  maam::PrintJob job;
  job.layers.push_back(grid_layer("0", 3.0, Vec3::UnitZ(), 1.0, 0.5));   // 3 mm to the platform: high
  job.layers.push_back(grid_layer("1", 3.05, Vec3::UnitZ(), 1.0, 0.5));  // 0.05 mm: low
  for (int k = 0; k < 2; ++k) maam::save_obj(plane(k == 0 ? 3.0 : 3.05), layers() / (std::to_string(k) + ".obj"));
  maam::ThicknessOptions options;
  options.layer_folder = layers();
  options.min_mm = 0.1;
  options.max_mm = 1.0;
  const maam::ThicknessStats stats = maam::assign_layer_thickness(job, options, false);
  EXPECT_TRUE(all_near(job.layers[0], 1.0, 0.0));
  EXPECT_TRUE(all_near(job.layers[1], 0.1, 0.0));
  EXPECT_EQ(stats.clamped_high, size_of(job.layers[0]));
  EXPECT_EQ(stats.clamped_low, size_of(job.layers[1]));
}

TEST_F(LayerThicknessTest, SameResultForAnyThreadCount) {
  std::mt19937 rng(11);
  std::normal_distribution<double> wobble(0.0, 0.15);
  maam::PrintJob job;
  for (int k = 0; k < 5; ++k) {
    maam::save_obj(sphere_cap(10.0 + 0.35 * k, 48, 96), layers() / (std::to_string(k) + ".obj"));
    maam::Layer layer;
    layer.name = std::to_string(k);
    layer.toolpaths.emplace_back();
    for (int i = 0; i < 3000; ++i) {
      Vec3 n(wobble(rng), wobble(rng), 1.0);
      n.normalize();
      maam::Waypoint w;
      w.position_mm = (10.0 + 0.35 * k) * n;
      w.orientation = (n + Vec3(wobble(rng), wobble(rng), 0.0) * 3.0).normalized();
      layer.toolpaths.back().waypoints.push_back(w);
    }
    job.layers.push_back(std::move(layer));
  }
  std::vector<std::vector<double>> results;
  for (unsigned threads : {1u, 2u, 3u}) {
    maam::PrintJob copy = job;
    maam::ThicknessOptions options;
    options.layer_folder = layers();
    options.threads = threads;
    maam::assign_layer_thickness(copy, options, false);
    std::vector<double> all;
    for (const auto& layer : copy.layers) {
      const auto t = thicknesses(layer);
      all.insert(all.end(), t.begin(), t.end());
    }
    results.push_back(std::move(all));
  }
  EXPECT_EQ(results[0], results[1]);
  EXPECT_EQ(results[0], results[2]);
  // The wobble makes the thickness vary: the comparison is not between constants.
  const auto [lo, hi] = std::minmax_element(results[0].begin() + 3000, results[0].end());
  EXPECT_GT(*hi - *lo, 0.01);
}

TEST_F(LayerThicknessTest, YUpSurfacesAreConvertedLikeTheWaypoints) {
  // Written Y-up: the layers are planes y = const in the files.
  for (int k = 0; k < 3; ++k) {
    const double up = 0.2 + 0.3 * k;
    std::ostringstream s;
    for (int i = 0; i < 20; ++i) s << (i * 0.3 - 3) << ' ' << up << ' ' << (1.0 - 0.1 * i) << " 0 1 0\n";
    std::ofstream(dir_ / "waypoint" / (std::to_string(k) + ".txt")) << s.str();
    maam::TriangleMesh mesh = plane(0.0);
    for (auto& v : mesh.vertices) v = Eigen::Vector3f(v.x(), static_cast<float>(up), -v.y());
    maam::save_obj(mesh, layers() / (std::to_string(k) + ".obj"));
  }
  maam::WaypointReaderOptions reader;
  reader.up_axis = maam::UpAxis::y;
  maam::PrintJob job = maam::read_waypoint_folder(dir_ / "waypoint", reader);
  maam::ThicknessOptions options;
  options.layer_folder = layers();
  const maam::ThicknessStats stats = maam::assign_layer_thickness(job, options, true);
  EXPECT_EQ(stats.surfaces_loaded, 3u);
  EXPECT_TRUE(all_near(job.layers[0], 0.2, 1e-6));
  EXPECT_TRUE(all_near(job.layers[1], 0.3, 1e-5));
  EXPECT_TRUE(all_near(job.layers[2], 0.3, 1e-5));
  EXPECT_EQ(stats.platform, size_of(job.layers[0]));
}

TEST_F(LayerThicknessTest, BrokenSurfaceFileNamesTheFile) {
  maam::PrintJob job;
  job.layers.push_back(grid_layer("0", 0.2, Vec3::UnitZ(), 1.0, 0.5));
  job.layers.push_back(grid_layer("1", 0.5, Vec3::UnitZ(), 1.0, 0.5));
  maam::save_obj(plane(0.2), layers() / "0.obj");
  std::ofstream(layers() / "1.obj") << "v 0 0 0\nv 1 0 0\nf 1 2 7\n";
  maam::ThicknessOptions options;
  options.layer_folder = layers();
  try {
    maam::assign_layer_thickness(job, options, false);
    FAIL() << "expected InputError";
  } catch (const maam::InputError& e) {
    EXPECT_NE(std::string(e.what()).find("1.obj"), std::string::npos) << e.what();
  }
}

fs::path reference_model(const char* name) { return fs::path(MAAM_SHARED_DIR) / "datasets/maam-reference/models" / name; }

double median(std::vector<double> v) {
  std::nth_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(v.size() / 2), v.end());
  return v[v.size() / 2];
}

TEST(LayerThicknessReference, SimpleCurveFromLayerSurfaces) {
  const fs::path model = reference_model("simple_curve");
  if (!fs::is_directory(model / "layer")) GTEST_SKIP() << "reference data not found at " << model;
  maam::PrintJob job = maam::read_waypoint_folder(model / "waypoint", {});
  maam::ThicknessOptions options;
  options.layer_folder = model / "layer";
  const maam::ThicknessStats stats = maam::assign_layer_thickness(job, options, false);
  EXPECT_EQ(stats.source, "layer_surfaces");
  EXPECT_EQ(stats.surfaces_loaded, 20u);
  EXPECT_EQ(stats.fallback_layers, 0u);
  EXPECT_EQ(stats.rays, job.waypoint_count() - size_of(job.layers[0]));
  std::vector<double> all;
  for (std::size_t l = 1; l < job.layers.size(); ++l) {
    const auto t = thicknesses(job.layers[l]);
    all.insert(all.end(), t.begin(), t.end());
  }
  const double m = median(all);
  EXPECT_GT(m, 0.2);
  EXPECT_LT(m, 1.2);
  EXPECT_LT(stats.clamped_low + stats.clamped_high, job.waypoint_count() / 50);  // under 2%
}

TEST(LayerThicknessReference, BunnyHeadFromLayerSurfaces) {
  const fs::path model = reference_model("bunnyHead");
  if (!fs::is_directory(model / "layer")) GTEST_SKIP() << "reference data not found at " << model;
  maam::WaypointReaderOptions reader;
  reader.up_axis = maam::UpAxis::y;
  maam::PrintJob job = maam::read_waypoint_folder(model / "waypoint", reader);
  maam::ThicknessOptions options;
  options.layer_folder = model / "layer";
  const maam::ThicknessStats stats = maam::assign_layer_thickness(job, options, true);
  EXPECT_EQ(stats.surfaces_loaded, 250u);
  EXPECT_EQ(stats.rays + size_of(job.layers[0]), 296168u);
  EXPECT_LT(stats.clamped_low + stats.clamped_high, job.waypoint_count() / 100);  // under 1%
}

}  // namespace
