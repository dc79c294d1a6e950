// The report's section for written G-code re-read as the firmware runs it: one form for the
// waypoint-folder and the G-code input, for the written strategy and the comparison.
#pragma once

#include <nlohmann/json.hpp>
#include <optional>

#include "maam/gcode/gcode_executor.hpp"
#include "maam/gcode/output_check.hpp"
#include "maam/machine/machine_profile.hpp"

namespace maam {

//! Extruding segments, those below and above the band and their share, times, filament; for a
//! LinuxCNC profile, the time its trajectory planner takes (controller_timing.hpp).
nlohmann::ordered_json execution_json(const ExecutionStats& executed, const MachineProfile& profile,
                                      std::optional<double> linuxcnc_time_s = std::nullopt);

//! The written G-code's last check: lines read, moves range-checked, problems (0, or it was not written).
nlohmann::ordered_json output_check_json(const OutputCheck& check);

}  // namespace maam
