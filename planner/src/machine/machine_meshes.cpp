// Revolved outlines: one apex vertex at each end on the axis, a ring of vertices per outline
// point in between, fans at the ends and quad strips between rings.
#include "maam/machine/machine_meshes.hpp"

#include <cmath>
#include <cstdint>
#include <stdexcept>
#include <string>

namespace maam {

TriangleMesh revolve_outline(const std::vector<ProfilePoint>& outline, int segments) {
  if (segments < 3) throw std::invalid_argument("revolve_outline: need at least 3 segments");
  if (outline.size() < 3) throw std::invalid_argument("revolve_outline: need at least 3 outline points");
  if (outline.front().r_mm != 0.0 || outline.back().r_mm != 0.0)
    throw std::invalid_argument("revolve_outline: the outline must start and end on the axis (r = 0)");
  for (std::size_t i = 1; i + 1 < outline.size(); ++i)
    if (!(outline[i].r_mm > 0.0))
      throw std::invalid_argument("revolve_outline: inner outline point " + std::to_string(i) +
                                  " must have r > 0");
  for (std::size_t i = 1; i < outline.size(); ++i)
    if (outline[i].r_mm == outline[i - 1].r_mm && outline[i].z_mm == outline[i - 1].z_mm)
      throw std::invalid_argument("revolve_outline: repeated outline point " + std::to_string(i));

  const auto n = static_cast<std::uint32_t>(segments);
  const std::size_t rings = outline.size() - 2;
  TriangleMesh mesh;
  mesh.vertices.reserve(rings * n + 2);
  mesh.triangles.reserve(2 * rings * n);

  const auto top = static_cast<std::uint32_t>(mesh.vertices.size());
  mesh.vertices.emplace_back(0.0f, 0.0f, static_cast<float>(outline.front().z_mm));
  for (std::size_t i = 1; i + 1 < outline.size(); ++i) {
    for (std::uint32_t k = 0; k < n; ++k) {
      const double a = 2.0 * kPi * k / n;
      mesh.vertices.emplace_back(static_cast<float>(outline[i].r_mm * std::cos(a)),
                                 static_cast<float>(outline[i].r_mm * std::sin(a)),
                                 static_cast<float>(outline[i].z_mm));
    }
  }
  const auto bottom = static_cast<std::uint32_t>(mesh.vertices.size());
  mesh.vertices.emplace_back(0.0f, 0.0f, static_cast<float>(outline.back().z_mm));

  // Ring j (0-based) vertex k; angles increase counter-clockwise seen from +z, and the outline
  // runs downwards along the outside, which makes these windings face outwards.
  auto ring = [n](std::size_t j, std::uint32_t k) {
    return static_cast<std::uint32_t>(1 + j * n + k % n);
  };
  for (std::uint32_t k = 0; k < n; ++k) mesh.triangles.push_back({top, ring(0, k), ring(0, k + 1)});
  for (std::size_t j = 0; j + 1 < rings; ++j) {
    for (std::uint32_t k = 0; k < n; ++k) {
      mesh.triangles.push_back({ring(j, k), ring(j + 1, k), ring(j + 1, k + 1)});
      mesh.triangles.push_back({ring(j, k), ring(j + 1, k + 1), ring(j, k + 1)});
    }
  }
  for (std::uint32_t k = 0; k < n; ++k)
    mesh.triangles.push_back({bottom, ring(rings - 1, k + 1), ring(rings - 1, k)});
  return mesh;
}

TriangleMesh make_head_mesh(const ConeCylinderHead& head) {
  if (!(head.radius_mm > 0.0 && head.cone_height_mm > 0.0 && head.top_z_mm > head.cone_height_mm))
    throw std::invalid_argument("make_head_mesh: need radius > 0 and 0 < cone height < top z");
  // Outline from the top centre down the outside to the tip; the tip is the bottom apex.
  return revolve_outline({{0.0, head.top_z_mm},
                          {head.radius_mm, head.top_z_mm},
                          {head.radius_mm, head.cone_height_mm},
                          {0.0, 0.0}},
                         head.segments);
}

TriangleMesh make_carriage_mesh(const std::vector<CarriageNozzle>& nozzles) {
  TriangleMesh out;
  for (const CarriageNozzle& n : nozzles) {
    const TriangleMesh shell = make_head_mesh(n.shape);
    const auto first = static_cast<std::uint32_t>(out.vertices.size());
    const Eigen::Matrix3d turn = Eigen::AngleAxisd(deg_to_rad(n.turn_deg), Vec3::UnitZ()).toRotationMatrix();
    for (const Eigen::Vector3f& v : shell.vertices) out.vertices.push_back((n.tip_mm + turn * v.cast<double>()).cast<float>());
    for (const auto& t : shell.triangles) out.triangles.push_back({first + t[0], first + t[1], first + t[2]});
  }
  return out;
}

TriangleMesh make_reference_carriage_mesh() {
  // The nozzles' cylinders touch at x = 20: the support nozzle's rings are turned by half a segment.
  const ConeCylinderHead nozzle;
  return make_carriage_mesh({{nozzle, Vec3::Zero(), 0.0}, {nozzle, Vec3(40.0, 0.0, 0.0), 180.0 / nozzle.segments}});
}

TriangleMesh make_platform_mesh(const SteppedPlatform& p) {
  if (!(p.top_radius_mm > 0.0 && p.flange_radius_mm > p.top_radius_mm && p.top_z_mm > p.flange_top_z_mm &&
        p.flange_top_z_mm > p.bottom_z_mm))
    throw std::invalid_argument(
        "make_platform_mesh: need 0 < top radius < flange radius and bottom z < flange top z < top z");
  return revolve_outline({{0.0, p.top_z_mm},
                          {p.top_radius_mm, p.top_z_mm},
                          {p.top_radius_mm, p.flange_top_z_mm},
                          {p.flange_radius_mm, p.flange_top_z_mm},
                          {p.flange_radius_mm, p.bottom_z_mm},
                          {0.0, p.bottom_z_mm}},
                         p.segments);
}

std::vector<ShippedMesh> shipped_machine_meshes() {
  // Heads: tip at the carriage origin, body up past the head axes' pivot where there is one; the
  // reference machine's carriage holds its two nozzles.
  // Platforms: the surface at the profile's platform.top_z_mm, in the machine frame.
  struct Machine {
    const char* name;
    ConeCylinderHead head;
    SteppedPlatform platform;
  };
  const Machine machines[] = {
      {"table_c_head_b", {18.0, 18.0, 75.0, 48}, {90.0, 0.0, 120.0, -6.0, -16.0, 96}},
      {"head_c_b", {20.0, 20.0, 70.0, 48}, {120.0, 0.0, 150.0, -6.0, -16.0, 96}},
      {"trunnion_ac", {20.0, 20.0, 40.0, 48}, {80.0, 59.5, 100.0, 50.0, 40.0, 96}},
      {"table_c_head_a", {16.0, 16.0, 65.0, 48}, {100.0, 0.0, 125.0, -5.0, -12.0, 96}},
      {"head_c_a", {18.0, 18.0, 60.0, 48}, {110.0, 0.0, 140.0, -6.0, -14.0, 96}},
      {"tcp_trunnion_ac", {20.0, 20.0, 40.0, 48}, {75.0, 49.5, 95.0, 40.0, 30.0, 96}},
  };
  std::vector<ShippedMesh> out;
  out.push_back({"reference_head.obj", make_reference_carriage_mesh()});
  out.push_back({"reference_platform.obj", make_platform_mesh({})});
  for (const Machine& m : machines) {
    out.push_back({std::string(m.name) + "_head.obj", make_head_mesh(m.head)});
    out.push_back({std::string(m.name) + "_platform.obj", make_platform_mesh(m.platform)});
  }
  return out;
}

}  // namespace maam
