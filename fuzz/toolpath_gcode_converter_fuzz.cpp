// Arbitrary bytes as part-frame tool-vector G-code, cut into 2 to 4 chunks where the first bytes
// say: every chunk converts without throwing, and what the converter writes passes the output check.
#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <string_view>

#include "fuzz_support.hpp"
#include "maam/gcode/output_check.hpp"
#include "maam/toolpath_gcode_converter.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static const maam::MachineProfile profile = maam::fuzz::reference_profile();
  constexpr std::size_t kHeader = 4;  // chunk count, then up to three cuts as fractions of the text
  if (size < kHeader) return 0;
  const std::string_view text(reinterpret_cast<const char*>(data) + kHeader, size - kHeader);
  const std::size_t chunks = 2 + data[0] % 3;
  std::size_t cuts[5] = {0, 0, 0, 0, text.size()};
  for (std::size_t k = 1; k < chunks; ++k) cuts[k] = std::max(cuts[k - 1], text.size() * data[k] / 256);
  cuts[chunks] = text.size();
  maam::ToolpathGcodeConverter converter(profile, maam::PlannerSettings::from_profile(profile));
  for (std::size_t k = 0; k < chunks; ++k) {
    const std::string out = converter.convert(text.substr(cuts[k], cuts[k + 1] - cuts[k]));
    if (const maam::OutputCheck check = maam::check_output_gcode(out, converter.profile()); !check.ok()) {
      std::fprintf(stderr, "converter output fails the output check: %s\n", check.summary().c_str());
      __builtin_trap();
    }
  }
  return 0;
}
