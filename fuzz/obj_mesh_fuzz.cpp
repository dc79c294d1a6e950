// Arbitrary bytes as an OBJ file: a mesh whose triangles index its vertices, or an InputError naming
// the file, never a crash.
#include <cstddef>
#include <cstdint>
#include <fstream>

#include "fuzz_support.hpp"
#include "maam/error.hpp"
#include "maam/io/mesh.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static const std::filesystem::path file = maam::fuzz::scratch_folder() / "mesh.obj";
  std::ofstream(file, std::ios::binary | std::ios::trunc).write(reinterpret_cast<const char*>(data), std::streamsize(size));
  try {
    const maam::TriangleMesh mesh = maam::load_obj(file);
    for (const auto& t : mesh.triangles)
      for (const std::uint32_t v : t)
        if (v >= mesh.vertices.size()) __builtin_trap();
  } catch (const maam::InputError&) {
  }
  return 0;
}
