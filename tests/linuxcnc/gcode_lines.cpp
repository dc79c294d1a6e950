// maam-gcode-lines: every line of a machine G-code file that moves an axis, as the planner's
// executor reads it under a profile, one CSV row each. The LinuxCNC simulation tests divide a
// line's tip length by the controller's sampled time for the line to get its tip speed.
#include <CLI/CLI.hpp>
#include <cmath>
#include <cstdio>
#include <fstream>

#include "maam/error.hpp"
#include "maam/gcode/controller_timing.hpp"
#include "maam/gcode/gcode_executor.hpp"
#include "maam/machine/machine_profile.hpp"

int main(int argc, char** argv) {
  CLI::App app{"maam-gcode-lines: the moves of a machine G-code file, per line, as the executor reads them"};
  std::string input, machine, output;
  app.add_option("--input", input, "machine G-code file")->required()->check(CLI::ExistingFile);
  app.add_option("--machine", machine, "machine profile (name or JSON file)")->required();
  app.add_option("--output", output, "CSV file to write")->required();
  CLI11_PARSE(app, argc, argv);
  try {
    const maam::MachineProfile profile = maam::load_machine_profile(maam::resolve_machine_profile(machine));
    std::ifstream in(input, std::ios::binary);
    maam::ExecutionOptions options;
    options.keep_moves = true;
    const maam::ExecutionStats stats = maam::execute_gcode(in, profile, options);
    std::FILE* out = std::fopen(output.c_str(), "w");
    if (!out) throw maam::InputError(output, "cannot write the CSV file");
    const std::vector<double> controller = maam::linuxcnc_move_times(stats.executed_moves, profile);
    std::fprintf(out, "line,rapid,extruding,tip_mm,rotary_deg,time_s,time_accel_s,linuxcnc_s\n");
    double controller_total = 0.0;
    for (std::size_t i = 0; i < stats.executed_moves.size(); ++i) {
      const maam::ExecutedMove& m = stats.executed_moves[i];
      controller_total += controller[i];
      double rotary = 0.0;
      for (std::size_t a = 0; a < 2; ++a) rotary = std::max(rotary, std::abs(m.to.rotary_rad[a] - m.from.rotary_rad[a]));
      std::fprintf(out, "%zu,%d,%d,%.6f,%.6f,%.9f,%.9f,%.6f\n", m.line, m.rapid ? 1 : 0, m.extruding ? 1 : 0,
                   m.tip_length_mm, maam::rad_to_deg(rotary), m.time_s, m.time_accel_s, controller[i]);
    }
    std::fclose(out);
    std::fprintf(stderr, "maam-gcode-lines: %zu moves, %.1f s at the programmed feeds, %.1f s on LinuxCNC's planner\n",
                 stats.executed_moves.size(), stats.print_time_s, controller_total);
    return 0;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "maam-gcode-lines: error: %s\n", e.what());
    return 1;
  }
}
