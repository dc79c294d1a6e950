// How often the idle nozzle would collide with the plan as made: the planner checks only the
// nozzle that prints. For every planned point, the other tool's nozzle at the same machine pose,
// its tip raised by each given lift, is checked against the same material; a markdown table.
// Run: build/maam-bench-idle-nozzle [--models DIR] [--lifts 0,5,10,20].
#include <CLI/CLI.hpp>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include <fmt/format.h>

#include "maam/collision/collision_fast.hpp"
#include "maam/collision/collision_model.hpp"
#include "maam/io/layer_thickness.hpp"
#include "maam/io/waypoint_reader.hpp"
#include "maam/machine/machine_profile.hpp"
#include "maam/plan/planner.hpp"
#include "reference_runs.hpp"

namespace {

maam::PrintJob read_model(const std::filesystem::path& dir, maam::UpAxis up, const maam::MachineProfile& profile) {
  maam::WaypointReaderOptions reader;
  reader.up_axis = up;
  reader.default_width_mm = profile.default_width_mm;
  maam::PrintJob job = maam::read_waypoint_folder(dir / "waypoint", reader);
  maam::ThicknessOptions thickness;
  if (std::filesystem::is_directory(dir / "layer")) thickness.layer_folder = dir / "layer";
  thickness.platform_z_mm = profile.platform_top_part_z_mm();
  thickness.min_mm = profile.thickness_min_mm;
  thickness.max_mm = profile.thickness_max_mm;
  maam::assign_layer_thickness(job, thickness, up == maam::UpAxis::y);
  return job;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"The idle nozzle against the plan as made, over the reference models"};
  std::string shared = "../shared/datasets/maam-reference/models";
  std::string machine = "machine_profiles/reference_platform_bc.json";
  std::vector<double> lifts{0.0, 5.0, 10.0, 20.0};
  app.add_option("--models", shared, "folder holding the reference models");
  app.add_option("--machine", machine, "machine profile (two tools)");
  app.add_option("--lifts", lifts, "idle tip raised by these [mm]")->delimiter(',');
  CLI11_PARSE(app, argc, argv);

  const maam::MachineProfile profile = maam::load_machine_profile(machine);
  if (profile.tools.size() != 2) {
    std::fprintf(stderr, "maam-bench-idle-nozzle: %s has %zu tools; it needs two\n", machine.c_str(), profile.tools.size());
    return 1;
  }
  std::string head = "| model | points |", rule = "|---|---|";
  for (const double lift : lifts) head += fmt::format(" idle nozzle collides, raised {} mm |", lift), rule += "---|";
  std::puts(head.c_str());
  std::puts(rule.c_str());
  for (const maam::bench::ReferenceModel& m : maam::bench::kReferenceModels) {
    const std::filesystem::path dir = std::filesystem::path(shared) / m.name;
    if (!std::filesystem::is_directory(dir / "waypoint")) {
      std::fprintf(stderr, "maam-bench-idle-nozzle: %s not found; skipping %s\n", dir.string().c_str(), m.name);
      continue;
    }
    const maam::PrintJob job = read_model(dir, m.up, profile);
    const maam::CollisionMeshes meshes = maam::load_collision_meshes(profile);
    const maam::CollisionModel model(profile, meshes, job);
    const maam::FastCollisionChecker checker(model);
    // One model per lift with every tool's tip raised by it: a tool's idle place.
    std::vector<maam::MachineProfile> raised(lifts.size(), profile);
    std::vector<std::unique_ptr<maam::CollisionModel>> idle_models;
    std::vector<std::unique_ptr<maam::FastCollisionChecker>> idle;
    for (std::size_t k = 0; k < lifts.size(); ++k) {
      for (maam::Tool& tool : raised[k].tools) tool.offset_mm.z() += lifts[k];
      idle_models.push_back(std::make_unique<maam::CollisionModel>(raised[k], meshes, job));
      idle.push_back(std::make_unique<maam::FastCollisionChecker>(*idle_models.back()));
    }
    maam::PlannerSettings settings = maam::PlannerSettings::from_profile(profile);
    settings.validity = &checker;
    settings.motion = &checker;
    std::size_t points = 0;
    std::vector<std::size_t> colliding(lifts.size(), 0);
    settings.paths_planned = [&](std::vector<maam::TrajectoryPath>& paths) {
      for (const maam::TrajectoryPath& path : paths)
        for (const maam::TrajectoryPoint& p : path.points) {
          ++points;
          for (std::size_t k = 0; k < lifts.size(); ++k)
            colliding[k] += idle[k]->is_valid({&p.waypoint, p.axes, 1 - path.tool}) ? 0 : 1;
        }
    };
    maam::plan(job, profile, settings);
    std::string row = fmt::format("| {} | {} |", m.name, points);
    for (const std::size_t c : colliding) row += fmt::format(" {} ({:.1f}%) |", c, 100.0 * double(c) / double(points));
    std::puts(row.c_str());
    std::fflush(stdout);
  }
  return 0;
}
