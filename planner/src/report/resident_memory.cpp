#include "report/resident_memory.hpp"

#include <fstream>
#include <sstream>
#include <string>

namespace maam {

std::optional<ResidentMemory> resident_memory() {
  std::ifstream status("/proc/self/status");
  if (!status) return std::nullopt;
  ResidentMemory memory;
  bool now = false, peak = false;
  for (std::string line; std::getline(status, line);) {
    // "VmRSS:	  123456 kB"
    const auto kib = [&line] {
      std::istringstream fields(line.substr(line.find(':') + 1));
      double value = 0.0;
      fields >> value;
      return value / 1024.0;
    };
    if (line.rfind("VmRSS:", 0) == 0) memory.now_mib = kib(), now = true;
    else if (line.rfind("VmHWM:", 0) == 0) memory.peak_mib = kib(), peak = true;
  }
  if (!now || !peak) return std::nullopt;
  return memory;
}

}  // namespace maam
