// Arbitrary bytes as a machine profile: a profile or an InputError naming the field, never a crash.
#include <cstddef>
#include <cstdint>
#include <fstream>

#include "fuzz_support.hpp"
#include "maam/error.hpp"
#include "maam/machine/machine_profile.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static const std::filesystem::path file = maam::fuzz::scratch_folder() / "profile.json";
  std::ofstream(file, std::ios::binary).write(reinterpret_cast<const char*>(data), std::streamsize(size));
  try {
    (void)maam::load_machine_profile(file);
  } catch (const maam::InputError&) {
  }
  return 0;
}
