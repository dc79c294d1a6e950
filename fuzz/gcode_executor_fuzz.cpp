// Arbitrary bytes as G-code for the re-reader: it must answer with stats or an InputError, never crash.
#include <cstddef>
#include <cstdint>
#include <sstream>
#include <string>

#include "fuzz_support.hpp"
#include "maam/error.hpp"
#include "maam/gcode/gcode_executor.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static const maam::MachineProfile profile = maam::fuzz::reference_profile();
  std::istringstream in(std::string(reinterpret_cast<const char*>(data), size));
  try {
    (void)maam::execute_gcode(in, profile);
  } catch (const maam::InputError&) {
  }
  return 0;
}
