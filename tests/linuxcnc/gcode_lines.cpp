// maam-gcode-lines: every line of a machine G-code file that moves an axis, as the planner's
// executor reads it under a profile (tip length, programmed time, the LinuxCNC model's time), one
// CSV row each. With a controller's joint samples, also the tip path the machine covered while it
// reported each line, through the profile's forward kinematics: the LinuxCNC simulation tests'
// per-line tip speed.
#include <CLI/CLI.hpp>
#include <cmath>
#include <cstdio>
#include <optional>
#include <vector>
#include <fstream>
#include <map>
#include <sstream>

#include "maam/error.hpp"
#include "maam/gcode/controller_timing.hpp"
#include "maam/gcode/gcode_executor.hpp"
#include "maam/machine/machine_profile.hpp"

namespace {

//! Per reported program line: the samples and the tip path between consecutive samples.
void write_sampled_lines(const maam::MachineProfile& profile, const std::string& file, const std::string& axes,
                         const std::string& output) {
  std::ifstream in(file);
  if (!in) throw maam::InputError(file, "cannot read the samples");
  const maam::KinematicChain chain = profile.chain();
  std::map<long, std::pair<std::size_t, double>> lines;
  std::optional<maam::Vec3> last;
  std::string text;
  std::size_t row = 0;
  while (std::getline(in, text)) {
    ++row;
    std::istringstream words(text);
    std::vector<double> v;
    for (double x; words >> x;) v.push_back(x);
    if (v.size() != axes.size() + 3) continue;  // "overrun" lines and the like
    maam::AxisConfig q;
    for (std::size_t j = 0; j < axes.size(); ++j) {
      const char a = axes[j];
      for (int i = 0; i < 3; ++i)
        if (profile.linear[std::size_t(i)].letter == a) q.linear_mm[i] = v[1 + j];
      for (std::size_t r = 0; r < 2; ++r)
        if (profile.rotary[r].letter == a) q.rotary_rad[r] = maam::deg_to_rad(v[1 + j]);
    }
    const maam::Vec3 tip = chain.forward(q, profile.tools.empty() ? maam::Vec3::Zero() : profile.tools[0].offset_mm).tip_mm;
    auto& [count, length] = lines[long(v[1 + axes.size()])];
    ++count;
    if (last) length += (tip - *last).norm();
    last = tip;
  }
  if (row == 0) throw maam::InputError(file, "no samples");
  std::FILE* out = std::fopen(output.c_str(), "w");
  if (!out) throw maam::InputError(output, "cannot write the CSV file");
  std::fprintf(out, "line,samples,tip_mm\n");
  for (const auto& [line, c] : lines) std::fprintf(out, "%ld,%zu,%.6f\n", line, c.first, c.second);
  std::fclose(out);
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"maam-gcode-lines: the moves of a machine G-code file, per line, as the executor reads them"};
  std::string input, machine, output;
  app.add_option("--input", input, "machine G-code file")->required()->check(CLI::ExistingFile);
  app.add_option("--machine", machine, "machine profile (name or JSON file)")->required();
  app.add_option("--output", output, "CSV file to write")->required();
  std::string samples, sample_axes, samples_output;
  app.add_option("--samples", samples, "halsampler file: sample number, one column per joint, program line, motion type");
  app.add_option("--sample-axes", sample_axes, "the joints' axis letters in column order (e.g. XYZACB)");
  app.add_option("--samples-output", samples_output, "CSV to write: line, samples, tip_mm covered while reported");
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
    if (!samples.empty()) {
      if (sample_axes.empty() || samples_output.empty())
        throw maam::InputError("--samples", "needs --sample-axes and --samples-output");
      write_sampled_lines(profile, samples, sample_axes, samples_output);
    }
    std::fprintf(stderr, "maam-gcode-lines: %zu moves, %.1f s at the programmed feeds, %.1f s on LinuxCNC's planner\n",
                 stats.executed_moves.size(), stats.print_time_s, controller_total);
    return 0;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "maam-gcode-lines: error: %s\n", e.what());
    return 1;
  }
}
