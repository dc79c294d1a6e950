#include "maam/mesh.hpp"

#include <tiny_obj_loader.h>

#include <charconv>
#include <fstream>
#include <limits>
#include <string>
#include <system_error>

#include "maam/error.hpp"

namespace maam {

TriangleMesh load_obj(const std::filesystem::path& file) {
  const std::string where = file.string();
  std::error_code ec;
  if (!std::filesystem::is_regular_file(file, ec))
    throw InputError(where, "OBJ file not found; check the path (layer surfaces are <layer name>.obj)");

  tinyobj::ObjReaderConfig config;
  config.triangulate = false;  // fanned below, so every polygon is kept the same simple way
  config.vertex_color = false;
  tinyobj::ObjReader reader;
  if (!reader.ParseFromFile(where, config)) {
    std::string detail = reader.Error();
    while (!detail.empty() && (detail.back() == '\n' || detail.back() == '\r')) detail.pop_back();
    throw InputError(where, "cannot read the OBJ file (" + (detail.empty() ? std::string("unknown error") : detail) +
                                "); re-export it as a Wavefront OBJ with 'v' and 'f' lines");
  }

  const tinyobj::attrib_t& attrib = reader.GetAttrib();
  TriangleMesh mesh;
  const std::size_t vertex_count = attrib.vertices.size() / 3;
  if (vertex_count > std::numeric_limits<std::uint32_t>::max())
    throw InputError(where, "too many vertices for 32-bit triangle indices; split the mesh");
  mesh.vertices.reserve(vertex_count);
  for (std::size_t i = 0; i < vertex_count; ++i)
    mesh.vertices.emplace_back(static_cast<float>(attrib.vertices[3 * i]),
                               static_cast<float>(attrib.vertices[3 * i + 1]),
                               static_cast<float>(attrib.vertices[3 * i + 2]));

  std::size_t triangle_count = 0;
  for (const auto& shape : reader.GetShapes())
    for (const auto corners : shape.mesh.num_face_vertices)
      if (corners >= 3) triangle_count += corners - 2u;
  mesh.triangles.reserve(triangle_count);

  const auto checked = [&](int index) {
    if (index < 0 || static_cast<std::size_t>(index) >= vertex_count)
      throw InputError(where, "face refers to vertex " + std::to_string(index + 1) + " but the file has " +
                                  std::to_string(vertex_count) + " vertices; fix the 'f' lines");
    return static_cast<std::uint32_t>(index);
  };
  for (const auto& shape : reader.GetShapes()) {
    const auto& indices = shape.mesh.indices;
    std::size_t offset = 0;
    for (const auto corners : shape.mesh.num_face_vertices) {
      if (corners >= 3) {
        const std::uint32_t first = checked(indices[offset].vertex_index);
        for (std::size_t k = 1; k + 1 < corners; ++k)
          mesh.triangles.push_back(
              {first, checked(indices[offset + k].vertex_index), checked(indices[offset + k + 1].vertex_index)});
      }
      offset += corners;
    }
  }
  return mesh;
}

namespace {

void append_number(std::string& out, double value) {
  char buffer[64];
  const auto result = std::to_chars(buffer, buffer + sizeof buffer, value, std::chars_format::fixed, 6);
  out.append(buffer, result.ptr);
}

void append_index(std::string& out, std::uint64_t value) {
  char buffer[24];
  const auto result = std::to_chars(buffer, buffer + sizeof buffer, value);
  out.append(buffer, result.ptr);
}

}  // namespace

void save_obj(const TriangleMesh& mesh, const std::filesystem::path& file) {
  const std::string where = file.string();
  std::string text;
  text.reserve(mesh.vertices.size() * 36 + mesh.triangles.size() * 24);
  for (const auto& v : mesh.vertices) {
    text += "v ";
    append_number(text, v.x());
    text += ' ';
    append_number(text, v.y());
    text += ' ';
    append_number(text, v.z());
    text += '\n';
  }
  for (const auto& t : mesh.triangles) {
    text += 'f';
    for (const auto index : t) {
      if (index >= mesh.vertices.size())
        throw InputError(where, "triangle refers to vertex " + std::to_string(index) + " of " +
                                    std::to_string(mesh.vertices.size()) + "; the mesh is inconsistent");
      text += ' ';
      append_index(text, std::uint64_t{index} + 1);  // OBJ indices are 1-based
    }
    text += '\n';
  }
  std::ofstream out(file, std::ios::binary | std::ios::trunc);
  if (!out) throw InputError(where, "cannot create the OBJ file; check that the folder exists and is writable");
  out.write(text.data(), static_cast<std::streamsize>(text.size()));
  out.close();
  if (!out) throw InputError(where, "writing the OBJ file failed; check the free disk space");
}

}  // namespace maam
