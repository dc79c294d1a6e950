// Shared set-up of the fuzz targets.
#pragma once

#include <filesystem>
#include <string>
#include <unistd.h>

#include "maam/machine/machine_profile.hpp"

namespace maam::fuzz {

//! A folder of this fuzzing process's own (fuzzers may run in parallel).
inline std::filesystem::path scratch_folder() {
  const auto dir = std::filesystem::temp_directory_path() / ("maam_fuzz_" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  return dir;
}

inline MachineProfile reference_profile() {
  return load_machine_profile(MAAM_SOURCE_DIR "/machine_profiles/reference_platform_bc.json");
}

}  // namespace maam::fuzz
