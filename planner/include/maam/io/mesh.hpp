// Triangle meshes read from OBJ files (layer surfaces, head, platform).
#pragma once

#include <array>
#include <cstdint>
#include <filesystem>
#include <vector>

#include "maam/geometry.hpp"

namespace maam {

struct TriangleMesh {
  std::vector<Eigen::Vector3f> vertices;
  std::vector<std::array<std::uint32_t, 3>> triangles;
};

//! Reads the triangles of an OBJ file (polygons fan-triangulated); InputError names the file.
TriangleMesh load_obj(const std::filesystem::path& file);

//! Writes a mesh as OBJ (used by the fixture generator for profile meshes and layer surfaces).
void save_obj(const TriangleMesh& mesh, const std::filesystem::path& file);

}  // namespace maam
