// What checking the whole carriage changes. Each reference model is planned twice: checking only
// the printing nozzle, and checking the whole carriage (the nozzle that is not printing among it,
// raised by its tool's idle lift). Every planned point of both plans is then checked with the
// whole carriage; a markdown table of those collisions, the plans' collision breaks, unavoidable
// waypoints and planning times.
// Run: build/maam-bench-idle-nozzle [--models DIR] [--machine FILE].
#include <CLI/CLI.hpp>
#include <chrono>
#include <cstdio>
#include <filesystem>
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

struct Run {
  std::size_t points = 0, carriage_collides = 0, breaks = 0, unavoidable = 0;
  double seconds = 0.0;
};

//! Plans with `checker` and checks every planned point with `judge` (the whole carriage).
Run plan_and_judge(const maam::PrintJob& job, const maam::MachineProfile& profile, const maam::FastCollisionChecker& checker,
                   const maam::FastCollisionChecker& judge) {
  Run run;
  maam::PlannerSettings settings = maam::PlannerSettings::from_profile(profile);
  settings.validity = &checker;
  settings.motion = &checker;
  std::vector<maam::TrajectoryPath> planned;
  settings.paths_planned = [&](std::vector<maam::TrajectoryPath>& paths) {
    for (maam::TrajectoryPath& path : paths) planned.push_back(path);
  };
  const auto start = std::chrono::steady_clock::now();
  const maam::PlanResult result = maam::plan(job, profile, settings);
  run.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  for (const maam::TrajectoryPath& path : planned)
    for (const maam::TrajectoryPoint& p : path.points) {
      ++run.points;
      run.carriage_collides += judge.is_valid({&p.waypoint, p.axes, path.tool}) ? 0 : 1;
    }
  run.breaks = result.summary.collision.breaks_for_collision;
  run.unavoidable = result.summary.collision.unavoidable.size();
  return run;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"Planning with the printing nozzle alone and with the whole carriage, over the reference models"};
  std::string shared = "../shared/datasets/maam-reference/models";
  std::string machine = "machine_profiles/reference_platform_bc.json";
  app.add_option("--models", shared, "folder holding the reference models");
  app.add_option("--machine", machine, "machine profile");
  CLI11_PARSE(app, argc, argv);

  const maam::MachineProfile profile = maam::load_machine_profile(machine);
  std::puts("| model | points | nozzle only: carriage collides at | breaks for collision | whole carriage: collides at | "
            "breaks for collision | unavoidable | planning s (nozzle only / whole carriage) |");
  std::puts("|---|---|---|---|---|---|---|---|");
  for (const maam::bench::ReferenceModel& m : maam::bench::kReferenceModels) {
    const std::filesystem::path dir = std::filesystem::path(shared) / m.name;
    if (!std::filesystem::is_directory(dir / "waypoint")) {
      std::fprintf(stderr, "maam-bench-idle-nozzle: %s not found; skipping %s\n", dir.string().c_str(), m.name);
      continue;
    }
    const maam::PrintJob job = read_model(dir, m.up, profile);
    const maam::CollisionMeshes meshes = maam::load_collision_meshes(profile);
    maam::CollisionSettings nozzle_only;
    nozzle_only.whole_carriage = false;
    const maam::CollisionModel whole_model(profile, meshes, job), nozzle_model(profile, meshes, job, nozzle_only);
    const maam::FastCollisionChecker whole(whole_model), nozzle(nozzle_model);
    const Run before = plan_and_judge(job, profile, nozzle, whole);
    const Run after = plan_and_judge(job, profile, whole, whole);
    const auto share = [](const Run& r) {
      return fmt::format("{} ({:.2f}%)", r.carriage_collides, 100.0 * double(r.carriage_collides) / double(r.points));
    };
    std::puts(fmt::format("| {} | {} | {} | {} | {} | {} | {} | {:.2f} / {:.2f} |", m.name, after.points, share(before),
                          before.breaks, share(after), after.breaks, after.unavoidable, before.seconds, after.seconds)
                  .c_str());
    std::fflush(stdout);
  }
  return 0;
}
