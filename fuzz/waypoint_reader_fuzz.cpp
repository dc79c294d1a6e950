// Arbitrary bytes as one layer file (and, from the first byte, a support layer or not): a job or an
// InputError naming file and line, never a crash.
#include <cstddef>
#include <cstdint>
#include <fstream>

#include "fuzz_support.hpp"
#include "maam/error.hpp"
#include "maam/io/waypoint_reader.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static const std::filesystem::path folder = maam::fuzz::scratch_folder() / "waypoint";
  std::filesystem::remove_all(folder);
  std::filesystem::create_directories(folder);
  const bool support = size > 0 && (data[0] & 1u);
  std::ofstream(folder / (support ? "0S.txt" : "0.txt"), std::ios::binary)
      .write(reinterpret_cast<const char*>(data), std::streamsize(size));
  maam::WaypointReaderOptions options;
  options.up_axis = size > 1 && (data[1] & 1u) ? maam::UpAxis::y : maam::UpAxis::z;
  try {
    (void)maam::read_waypoint_folder(folder, options);
  } catch (const maam::InputError&) {
  }
  return 0;
}
