#include "maam/io/mesh.hpp"

#include <tiny_obj_loader.h>

#include <charconv>
#include <fstream>
#include <istream>
#include <streambuf>
#include <limits>
#include <string>
#include <system_error>

#include "maam/error.hpp"

namespace maam {

namespace {

//! Zero-copy input stream over a file read in one go (tinyobjloader parses from an istream).
class MemoryBuffer : public std::streambuf {
 public:
  explicit MemoryBuffer(std::string& text) { setg(text.data(), text.data(), text.data() + text.size()); }
};

//! Filled by tinyobjloader's callbacks: no intermediate shape or attribute arrays, which made
//! loading the 250 bunnyHead layers twice as slow.
struct ObjSink {
  TriangleMesh mesh;
  std::string error;  // first problem; parsing continues but the result is discarded

  void vertex(double x, double y, double z) {
    mesh.vertices.emplace_back(static_cast<float>(x), static_cast<float>(y), static_cast<float>(z));
  }

  //! OBJ indices are 1-based, negative ones count back from the last vertex read so far.
  bool resolve(int raw, std::uint32_t& out) {
    const auto count = static_cast<long long>(mesh.vertices.size());
    const long long index = raw > 0 ? raw - 1LL : count + raw;
    if (raw == 0 || index < 0 || index >= count) {
      if (error.empty())
        error = "face " + std::to_string(face_count + 1) + " refers to vertex " + std::to_string(raw) + " but " +
                std::to_string(count) + " vertices are defined before it; fix the 'f' lines";
      return false;
    }
    out = static_cast<std::uint32_t>(index);
    return true;
  }

  void face(const tinyobj::index_t* indices, int corners) {
    ++face_count;
    if (corners < 3) return;  // not a surface
    std::uint32_t first = 0, previous = 0;
    if (!resolve(indices[0].vertex_index, first) || !resolve(indices[1].vertex_index, previous)) return;
    for (int k = 2; k < corners; ++k) {  // fan around the first corner
      std::uint32_t next = 0;
      if (!resolve(indices[k].vertex_index, next)) return;
      mesh.triangles.push_back({first, previous, next});
      previous = next;
    }
  }

  std::size_t face_count = 0;
};

}  // namespace

TriangleMesh load_obj(const std::filesystem::path& file) {
  const std::string where = file.string();
  std::error_code ec;
  if (!std::filesystem::is_regular_file(file, ec))
    throw InputError(where, "OBJ file not found; check the path (layer surfaces are <layer name>.obj)");

  std::string text;
  {
    std::ifstream in(file, std::ios::binary);
    const auto size = std::filesystem::file_size(file, ec);
    if (!in || ec) throw InputError(where, "cannot open the OBJ file; check its permissions");
    text.resize(static_cast<std::size_t>(size));
    in.read(text.data(), static_cast<std::streamsize>(text.size()));
    if (static_cast<std::size_t>(in.gcount()) != text.size())
      throw InputError(where, "reading the OBJ file failed");
  }
  ObjSink sink;
  // Rough size guesses ("v x y z" ~ 28 bytes, one triangle per two vertices in closed meshes).
  sink.mesh.vertices.reserve(text.size() / 48);
  sink.mesh.triangles.reserve(text.size() / 48);

  tinyobj::callback_t callbacks;
  callbacks.vertex_cb = [](void* user, tinyobj::real_t x, tinyobj::real_t y, tinyobj::real_t z, tinyobj::real_t) {
    static_cast<ObjSink*>(user)->vertex(x, y, z);
  };
  callbacks.index_cb = [](void* user, tinyobj::index_t* indices, int count) {
    static_cast<ObjSink*>(user)->face(indices, count);
  };
  MemoryBuffer buffer(text);
  std::istream stream(&buffer);
  std::string warning, error;
  // No material reader: mtllib lines are skipped and no .mtl file is opened.
  if (!tinyobj::LoadObjWithCallback(stream, callbacks, &sink, nullptr, &warning, &error)) {
    while (!error.empty() && (error.back() == '\n' || error.back() == '\r')) error.pop_back();
    throw InputError(where, "cannot read the OBJ file (" + (error.empty() ? std::string("unknown error") : error) +
                                "); re-export it as a Wavefront OBJ with 'v' and 'f' lines");
  }
  if (!sink.error.empty()) throw InputError(where, sink.error);
  if (sink.mesh.vertices.size() > std::numeric_limits<std::uint32_t>::max())
    throw InputError(where, "too many vertices for 32-bit triangle indices; split the mesh");
  return std::move(sink.mesh);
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
