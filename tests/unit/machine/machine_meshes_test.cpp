#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <map>
#include <stdexcept>
#include <string>
#include <utility>

#include "maam/io/mesh.hpp"
#include "maam/machine/machine_meshes.hpp"

namespace {

using Edge = std::pair<std::uint32_t, std::uint32_t>;

// Closed and consistently oriented: every directed edge once, and its reverse once.
::testing::AssertionResult is_closed_manifold(const maam::TriangleMesh& m) {
  std::map<Edge, int> directed;
  for (const auto& t : m.triangles) {
    for (int i = 0; i < 3; ++i) {
      const std::uint32_t a = t[i], b = t[(i + 1) % 3];
      if (a >= m.vertices.size() || b >= m.vertices.size())
        return ::testing::AssertionFailure() << "vertex index out of range";
      if (a == b) return ::testing::AssertionFailure() << "degenerate triangle";
      ++directed[{a, b}];
    }
  }
  for (const auto& [edge, count] : directed) {
    if (count != 1)
      return ::testing::AssertionFailure() << "edge " << edge.first << "-" << edge.second << " used " << count
                                           << " times in one direction";
    auto reverse = directed.find({edge.second, edge.first});
    if (reverse == directed.end() || reverse->second != 1)
      return ::testing::AssertionFailure() << "edge " << edge.first << "-" << edge.second << " is open";
  }
  return ::testing::AssertionSuccess();
}

Eigen::Vector3d vertex(const maam::TriangleMesh& m, std::uint32_t i) { return m.vertices[i].cast<double>(); }

double signed_volume(const maam::TriangleMesh& m) {
  double v = 0.0;
  for (const auto& t : m.triangles) v += vertex(m, t[0]).dot(vertex(m, t[1]).cross(vertex(m, t[2]))) / 6.0;
  return v;
}

// Volume of a polygon-based prism/cone approximation: an n-gon inscribed in radius r has area
// n r^2 sin(2 pi / n) / 2.
double ngon_area(double r, int n) { return 0.5 * n * r * r * std::sin(2.0 * maam::kPi / n); }

double max_radius(const maam::TriangleMesh& m) {
  double r = 0.0;
  for (const auto& v : m.vertices) r = std::max(r, std::hypot(double(v.x()), double(v.y())));
  return r;
}

std::size_t count_lines_starting(const std::filesystem::path& file, const std::string& prefix) {
  std::ifstream in(file);
  std::size_t n = 0;
  for (std::string line; std::getline(in, line);)
    if (line.rfind(prefix, 0) == 0) ++n;
  return n;
}

}  // namespace

TEST(MachineMeshes, HeadIsClosedWithOutwardNormals) {
  const maam::ConeCylinderHead shape;
  const maam::TriangleMesh head = maam::make_head_mesh(shape);
  EXPECT_TRUE(is_closed_manifold(head));
  // Inscribed polygons: cone n-gon area * h / 3 plus the cylinder prism.
  const double area = ngon_area(shape.radius_mm, shape.segments);
  const double expected = area * shape.cone_height_mm / 3.0 + area * (shape.top_z_mm - shape.cone_height_mm);
  EXPECT_NEAR(signed_volume(head), expected, 1e-3 * expected);  // positive: normals point out
  // Every face normal points away from the axis or along the top cap's +z.
  for (const auto& t : head.triangles) {
    const Eigen::Vector3d a = vertex(head, t[0]), b = vertex(head, t[1]), c = vertex(head, t[2]);
    const Eigen::Vector3d normal = (b - a).cross(c - a);
    const Eigen::Vector3d centre = (a + b + c) / 3.0;
    if (std::abs(centre.z() - shape.top_z_mm) < 1e-4 && std::abs(normal.z()) > 0.99 * normal.norm()) {
      EXPECT_GT(normal.z(), 0.0);
    } else {
      EXPECT_GT(normal.dot(Eigen::Vector3d(centre.x(), centre.y(), 0.0)), 0.0);
    }
  }
}

TEST(MachineMeshes, HeadShapeMatchesTheReferenceDescription) {
  const maam::TriangleMesh head = maam::make_head_mesh({});
  float min_z = 1e9f, max_z = -1e9f;
  bool tip = false;
  for (const auto& v : head.vertices) {
    min_z = std::min(min_z, v.z());
    max_z = std::max(max_z, v.z());
    if (v.norm() < 1e-6f) tip = true;
    // Below the cone top every vertex is on the 45-degree cone: r = z.
    const double r = std::hypot(double(v.x()), double(v.y()));
    if (v.z() < 20.0f - 1e-4f) {
      EXPECT_NEAR(r, double(v.z()), 1e-4) << v.transpose();
    }
    if (v.z() > 20.0f + 1e-4f) {
      EXPECT_TRUE(r < 1e-4 || std::abs(r - 20.0) < 1e-4) << v.transpose();
    }
  }
  EXPECT_TRUE(tip) << "no vertex at the tip (0, 0, 0)";
  EXPECT_FLOAT_EQ(min_z, 0.0f);
  EXPECT_FLOAT_EQ(max_z, 30.0f);
  EXPECT_NEAR(max_radius(head), 20.0, 1e-4);
}

TEST(MachineMeshes, ConeAngleFollowsTheParameters) {
  maam::ConeCylinderHead shape;
  shape.radius_mm = 10.0;
  shape.cone_height_mm = 10.0 * std::sqrt(3.0);  // 30-degree half angle
  shape.top_z_mm = 40.0;
  shape.segments = 12;
  const maam::TriangleMesh head = maam::make_head_mesh(shape);
  EXPECT_TRUE(is_closed_manifold(head));
  EXPECT_EQ(head.vertices.size(), 2u + 2u * 12u);  // two apexes, two rings
  for (const auto& v : head.vertices) {
    const double r = std::hypot(double(v.x()), double(v.y()));
    if (v.z() > 1e-4f && v.z() < shape.cone_height_mm - 1e-3) {
      ADD_FAILURE() << "a vertex inside the cone's height: " << v.transpose();
    }
    if (r > 1e-4 && v.z() < shape.cone_height_mm + 1e-3) {
      EXPECT_NEAR(std::atan2(r, double(v.z())), maam::deg_to_rad(30.0), 1e-5);
    }
  }
}

TEST(MachineMeshes, PlatformIsClosedSteppedDisc) {
  const maam::SteppedPlatform shape;
  const maam::TriangleMesh platform = maam::make_platform_mesh(shape);
  EXPECT_TRUE(is_closed_manifold(platform));
  const double expected = ngon_area(shape.top_radius_mm, shape.segments) * (shape.top_z_mm - shape.flange_top_z_mm) +
                          ngon_area(shape.flange_radius_mm, shape.segments) * (shape.flange_top_z_mm - shape.bottom_z_mm);
  EXPECT_NEAR(signed_volume(platform), expected, 1e-4 * expected);
  EXPECT_NEAR(max_radius(platform), 150.0, 1e-3);
  for (const auto& v : platform.vertices) {
    const double r = std::hypot(double(v.x()), double(v.y()));
    EXPECT_LE(v.z(), 40.0f);
    EXPECT_GE(v.z(), -4.0f);
    if (v.z() > shape.flange_top_z_mm + 1e-3) {
      EXPECT_LE(r, 100.0 + 1e-3) << "flange reaches above its top";
    }
  }
  std::size_t on_top = 0;
  for (const auto& v : platform.vertices)
    if (v.z() == 40.0f) ++on_top;
  EXPECT_EQ(on_top, 1u + std::size_t(shape.segments));
}

TEST(MachineMeshes, RejectsBadOutlines) {
  EXPECT_THROW(maam::revolve_outline({{0, 1}, {1, 1}, {0, 0}}, 2), std::invalid_argument);
  EXPECT_THROW(maam::revolve_outline({{1, 1}, {1, 0}, {0, 0}}, 8), std::invalid_argument);
  EXPECT_THROW(maam::revolve_outline({{0, 1}, {0, 0.5}, {0, 0}}, 8), std::invalid_argument);
  EXPECT_THROW(maam::revolve_outline({{0, 1}, {1, 1}, {1, 1}, {0, 0}}, 8), std::invalid_argument);
  maam::SteppedPlatform inverted;
  inverted.flange_radius_mm = 50.0;
  EXPECT_THROW(maam::make_platform_mesh(inverted), std::invalid_argument);
  maam::ConeCylinderHead flat;
  flat.top_z_mm = 10.0;
  EXPECT_THROW(maam::make_head_mesh(flat), std::invalid_argument);
}

// The shipped OBJ files are this generator's output with the default parameters.
TEST(MachineMeshes, ShippedReferenceMeshesMatchTheGenerator) {
  const std::filesystem::path dir = std::filesystem::path(MAAM_SOURCE_DIR) / "machine_profiles" / "meshes";
  const maam::TriangleMesh head = maam::make_reference_carriage_mesh();
  const maam::TriangleMesh platform = maam::make_platform_mesh({});
  EXPECT_EQ(count_lines_starting(dir / "reference_head.obj", "v "), head.vertices.size());
  EXPECT_EQ(count_lines_starting(dir / "reference_head.obj", "f "), head.triangles.size());
  EXPECT_EQ(count_lines_starting(dir / "reference_platform.obj", "v "), platform.vertices.size());
  EXPECT_EQ(count_lines_starting(dir / "reference_platform.obj", "f "), platform.triangles.size());
  // Byte for byte: `maam-fixtures reference-meshes machine_profiles/meshes` reproduces them.
  const auto scratch = std::filesystem::temp_directory_path() / "maam_reference_meshes_check";
  std::filesystem::create_directories(scratch);
  maam::save_obj(head, scratch / "head.obj");
  maam::save_obj(platform, scratch / "platform.obj");
  auto bytes = [](const std::filesystem::path& f) {
    std::ifstream in(f, std::ios::binary);
    return std::string(std::istreambuf_iterator<char>(in), {});
  };
  EXPECT_EQ(bytes(scratch / "head.obj"), bytes(dir / "reference_head.obj"));
  EXPECT_EQ(bytes(scratch / "platform.obj"), bytes(dir / "reference_platform.obj"));
  std::filesystem::remove_all(scratch);
}
