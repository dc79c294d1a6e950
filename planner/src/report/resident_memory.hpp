// The process's resident memory, for the report's per-stage figures: where a large print's
// memory goes is read off the report instead of a profiler.
#pragma once

#include <optional>

namespace maam {

struct ResidentMemory {
  double now_mib = 0.0;                   //!< resident set now (VmRSS)
  double peak_mib = 0.0;                  //!< its high-water mark so far (VmHWM)
};

//! From /proc/self/status; nothing where the system does not provide it.
std::optional<ResidentMemory> resident_memory();

}  // namespace maam
