// Collision-on benchmark over the reference models: whole run per model (collision checking on,
// no baseline comparison) and the collision counters, as a markdown table.
// Run: build/maam-bench-collision [--repeat N] [--models DIR].
#include <CLI/CLI.hpp>
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <nlohmann/json.hpp>

#include <fmt/format.h>

#include "maam/pipeline.hpp"
#include "process_heap.hpp"

int main(int argc, char** argv) {
  maam::cli::use_huge_page_heap();
  CLI::App app{"Collision-on planning benchmark over the reference models"};
  int repeat = 1;
  std::string shared = "../shared/datasets/maam-reference/models";
  app.add_option("--repeat", repeat, "runs per model (the median is reported)")->check(CLI::PositiveNumber);
  app.add_option("--models", shared, "folder holding the reference models");
  CLI11_PARSE(app, argc, argv);

  struct Model {
    const char* name;
    maam::UpAxis up;
  };
  const Model models[] = {{"simple_curve", maam::UpAxis::z}, {"model_1", maam::UpAxis::z}, {"model_2", maam::UpAxis::z},
                          {"freeform", maam::UpAxis::z}, {"bunnyHead", maam::UpAxis::y}};
  std::puts("| model | whole run [s] | plan [s] | pose checks | decided by Embree | to FCL | rays | needing variants | unavoidable |");
  std::puts("|---|---|---|---|---|---|---|---|---|");
  for (const Model& m : models) {
    const std::filesystem::path input = std::filesystem::path(shared) / m.name / "waypoint";
    if (!std::filesystem::is_directory(input)) {
      std::fprintf(stderr, "maam-bench-collision: %s not found; skipping %s\n", input.string().c_str(), m.name);
      continue;
    }
    std::vector<double> wall;
    nlohmann::json report;
    for (int i = 0; i < repeat; ++i) {
      maam::PipelineOptions o;
      o.input = input;
      o.up_axis = m.up;
      o.compare_baseline = false;
      const auto t0 = std::chrono::steady_clock::now();
      const maam::PipelineResult r = maam::run_pipeline(o);
      wall.push_back(std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
      report = nlohmann::json::parse(r.report_json);
    }
    std::sort(wall.begin(), wall.end());
    const auto& c = report["collision"];
    std::puts(fmt::format("| {} | {:.2f} | {:.2f} | {} | {:.1f}% | {} | {} | {} | {} |", m.name, wall[wall.size() / 2],
                          report["timings_s"]["plan"].get<double>(), c["pose_checks"].get<std::size_t>(),
                          100.0 * c["poses_decided_early_share"].get<double>(), c["poses_passed_to_fcl"].get<std::size_t>(),
                          c["rays_cast"].get<std::size_t>(), c["waypoints_needing_variants"].get<std::size_t>(),
                          c["unavoidable"].get<std::size_t>())
                  .c_str());
    std::fflush(stdout);
  }
  return 0;
}
