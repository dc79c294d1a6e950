// Collision-on benchmark over the reference models: whole run per model (collision checking on,
// no baseline comparison) and the collision counters, as a markdown table.
// Run: build/maam-bench-collision [--repeat N] [--models DIR].
#include <CLI/CLI.hpp>
#include <cstdio>
#include <nlohmann/json.hpp>

#include <fmt/format.h>

#include "maam/pipeline.hpp"
#include "process_heap.hpp"
#include "reference_runs.hpp"

int main(int argc, char** argv) {
  maam::cli::use_huge_page_heap();
  CLI::App app{"Collision-on planning benchmark over the reference models"};
  int repeat = 1;
  std::string shared = "../shared/datasets/maam-reference/models";
  app.add_option("--repeat", repeat, "runs per model (the median is reported)")->check(CLI::PositiveNumber);
  app.add_option("--models", shared, "folder holding the reference models");
  CLI11_PARSE(app, argc, argv);

  std::puts("| model | whole run [s] | plan [s] | pose checks | decided by Embree | by face planes | by platform test "
            "| to FCL | rays | needing variants | unavoidable |");
  std::puts("|---|---|---|---|---|---|---|---|---|---|---|");
  maam::bench::run_reference_models(
      shared, repeat, "maam-bench-collision", [](maam::PipelineOptions& o) { o.compare_baseline = false; }, nullptr,
      [](const maam::bench::ReferenceModel& m, double wall_s, const nlohmann::json& report) {
        const auto& c = report["collision"];
        std::puts(fmt::format("| {} | {:.2f} | {:.2f} | {} | {:.1f}% | {} | {} | {} | {} | {} | {} |", m.name, wall_s,
                              report["timings_s"]["plan"].get<double>(), c["pose_checks"].get<std::size_t>(),
                              100.0 * c["poses_decided_early_share"].get<double>(),
                              c["poses_free_by_face_planes"].get<std::size_t>(),
                              c["poses_colliding_by_platform_test"].get<std::size_t>(),
                              c["poses_passed_to_fcl"].get<std::size_t>(), c["rays_cast"].get<std::size_t>(),
                              c["waypoints_needing_variants"].get<std::size_t>(), c["unavoidable"].get<std::size_t>())
                      .c_str());
        std::fflush(stdout);
      });
  return 0;
}
