// The report's section for written G-code re-read as the firmware runs it: one form for the
// waypoint-folder and the G-code input, for the written strategy and the comparison.
#pragma once

#include <nlohmann/json.hpp>

#include "maam/gcode/gcode_executor.hpp"
#include "maam/machine/machine_profile.hpp"

namespace maam {

//! Extruding segments, those below and above the band and their share, times, filament.
nlohmann::ordered_json execution_json(const ExecutionStats& executed, const MachineProfile& profile);

}  // namespace maam
