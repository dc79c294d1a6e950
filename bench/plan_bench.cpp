// End-to-end benchmark over the reference models: the paper's before/after table and the stage
// timings, as markdown. Whole process per run: profile, read, layer surfaces, plan, write G-code
// and report to disk, re-read. Run: build/maam-bench-plan [--repeat N] [--output FILE].
#include <CLI/CLI.hpp>
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <thread>

#include <fmt/format.h>

#include "maam/pipeline.hpp"
#include "process_heap.hpp"
#include "reference_runs.hpp"

namespace {

std::string cpu_name() {
  std::ifstream in("/proc/cpuinfo");
  std::string line;
  while (std::getline(in, line))
    if (line.rfind("model name", 0) == 0) return line.substr(line.find(':') + 2);
  return "unknown CPU";
}

}  // namespace

int main(int argc, char** argv) {
  maam::cli::use_huge_page_heap();  // the same heap set-up as maam-plan
  CLI::App app{"End-to-end planning benchmark over the reference models"};
  int repeat = 5;
  std::string output;
  std::string shared = "../shared/datasets/maam-reference/models";
  bool compare = true;
  app.add_option("--repeat", repeat, "runs per model (the median is reported)")->check(CLI::PositiveNumber);
  app.add_option("--output", output, "markdown file to write (default: stdout)");
  app.add_option("--models", shared, "folder holding the reference models");
  app.add_flag("!--no-compare", compare, "skip the baseline comparison inside each run");
  CLI11_PARSE(app, argc, argv);

  const auto scratch = std::filesystem::temp_directory_path() / "maam_bench";
  std::filesystem::create_directories(scratch);

  std::string table;
  std::string timings;
  maam::bench::run_reference_models(
      shared, repeat, "maam-bench-plan",
      [&](maam::PipelineOptions& o) {
        o.machine = "reference_platform_bc";
        o.collision = false;
        o.compare_baseline = compare;
      },
      [&](const maam::bench::ReferenceModel& m, const maam::PipelineResult& r) {
        std::ofstream(scratch / (std::string(m.name) + ".gcode"), std::ios::binary) << r.gcode;
        std::ofstream(scratch / (std::string(m.name) + ".json"), std::ios::binary) << r.report_json;
      },
      [&](const maam::bench::ReferenceModel& m, double wall_s, const nlohmann::json& report) {
        const auto& ba = report["before_after"];
        table += fmt::format("| {} | {} | {:.2f}% | {:.2f}% | {} | {} |\n", m.name,
                             report["waypoints"]["read"].get<std::size_t>(),
                             compare ? 100.0 * ba["baseline"]["out_of_band_share"].get<double>() : -1.0,
                             100.0 * report["executed"]["out_of_band_share"].get<double>(),
                             report["breaks"]["count"].get<std::size_t>(),
                             report["singular"]["waypoints"].get<std::size_t>());
        const auto& t = report["timings_s"];
        timings += fmt::format("| {} | {:.3f} | {:.3f} | {:.3f} | {:.3f} | {:.3f} | {:.3f} | {:.3f} |\n", m.name, wall_s,
                               t["profile"].get<double>(), t["read"].get<double>(), t["thickness"].get<double>(),
                               t["plan"].get<double>(), t["write"].get<double>(), t["verify"].get<double>());
        std::fprintf(stderr, "maam-bench-plan: %s median %.3f s\n", m.name, wall_s);
      });

  std::string md;
  md += fmt::format("Machine: {}, {} hardware threads. Runs per model: {} (median wall time).\n\n", cpu_name(),
                    std::thread::hardware_concurrency(), repeat);
  md += "| model | waypoints | outside [1, 25] mm/s, baseline | planned | breaks | singular waypoints |\n";
  md += "|---|---|---|---|---|---|\n" + table + "\n";
  md += "| model | whole run [s] | profile | read | thickness | plan | write | re-read |\n";
  md += "|---|---|---|---|---|---|---|---|\n" + timings;
  if (output.empty()) {
    std::fputs(md.c_str(), stdout);
  } else {
    std::ofstream(output, std::ios::binary) << md;
  }
  return 0;
}
