#include "report/execution_report.hpp"

namespace maam {

nlohmann::ordered_json execution_json(const ExecutionStats& e, const MachineProfile& profile,
                                      std::optional<double> linuxcnc_time_s) {
  nlohmann::ordered_json j{{"extruding_segments", e.extruding_segments},
          {"below_band", e.below_band},
          {"above_band", e.above_band},
          {"out_of_band_share", e.out_of_band_share()},
          {"band_mm_s", {profile.tip_speed_min_mm_s, profile.tip_speed_max_mm_s}},
          {"print_time_s", e.print_time_s},
          {"extruding_time_s", e.extruding_time_s},
          {"with_acceleration",
           {{"note", "every move from rest to rest: an upper bound on what accelerations cost"},
            {"print_time_s", e.print_time_accel_s},
            {"below_band", e.below_band_accel}}},
          {"filament_mm", e.filament_mm},
          {"lines", e.lines}};
  if (linuxcnc_time_s)
    j["linuxcnc"] = {{"note", "LinuxCNC 2.9's trajectory planner modelled per 1 ms servo cycle (G64)"},
                     {"print_time_s", *linuxcnc_time_s}};
  return j;
}

nlohmann::ordered_json output_check_json(const OutputCheck& check) {
  return {{"lines", check.lines}, {"moves_range_checked", check.moves}, {"problems", check.problem_count},
          {"checks", "every number finite, every feed positive, machine axis words within their travel, tools declared"}};
}

}  // namespace maam
