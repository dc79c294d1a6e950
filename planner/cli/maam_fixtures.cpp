// maam-fixtures: writes the project's analytic sample parts in the reference waypoint format.
#include <CLI/CLI.hpp>
#include <cstdio>

#include "maam/error.hpp"
#include "maam/fixtures/large_print.hpp"
#include "maam/fixtures/sample_shapes.hpp"
#include "maam/io/mesh.hpp"
#include "maam/machine/machine_meshes.hpp"

int main(int argc, char** argv) {
  CLI::App app{"Writes analytic curved-layer sample parts (waypoint/ and layer/ folders)."};
  app.require_subcommand(1);
  auto* dome = app.add_subcommand("dome", "a flat first layer, then increasingly domed layers");
  std::filesystem::path folder;
  maam::DomeOptions options;
  dome->add_option("folder", folder, "output folder (gets waypoint/ and layer/)")->required();
  dome->add_option("--layers", options.layers, "number of layers")->check(CLI::Range(1, 1000));
  dome->add_option("--radius", options.radius_mm, "footprint radius [mm]")->check(CLI::PositiveNumber);
  auto* large = app.add_subcommand("large", "a large round part with a shoulder, a pit and support beside it");
  std::filesystem::path large_folder;
  maam::LargePrintOptions large_options;
  large->add_option("folder", large_folder, "output folder (gets waypoint/ and layer/)")->required();
  large->add_option("--waypoints", large_options.waypoints, "about how many waypoints")->capture_default_str();
  large->add_option("--prone", large_options.prone,
                    "how collision-prone, 0 to 1: the rim's and the pit's tilt, support close beside the part")
      ->capture_default_str();
  auto* meshes = app.add_subcommand("reference-meshes", "the reference machine's carriage and platform meshes");
  std::filesystem::path mesh_folder;
  meshes->add_option("folder", mesh_folder, "output folder (gets reference_head.obj, reference_platform.obj)")->required();
  auto* all_meshes = app.add_subcommand("machine-meshes", "the head and platform meshes of every shipped machine");
  std::filesystem::path all_mesh_folder;
  all_meshes->add_option("folder", all_mesh_folder, "output folder (machine_profiles/meshes)")->required();
  CLI11_PARSE(app, argc, argv);
  try {
    if (*meshes) {
      std::filesystem::create_directories(mesh_folder);
      maam::save_obj(maam::make_reference_carriage_mesh(), mesh_folder / "reference_head.obj");
      maam::save_obj(maam::make_platform_mesh({}), mesh_folder / "reference_platform.obj");
      std::printf("maam-fixtures: wrote the reference meshes to %s\n", mesh_folder.string().c_str());
      return 0;
    }
    if (*all_meshes) {
      std::filesystem::create_directories(all_mesh_folder);
      const auto shipped = maam::shipped_machine_meshes();
      for (const maam::ShippedMesh& m : shipped) maam::save_obj(m.mesh, all_mesh_folder / m.file);
      std::printf("maam-fixtures: wrote %zu machine meshes to %s\n", shipped.size(), all_mesh_folder.string().c_str());
      return 0;
    }
    if (*large) {
      const maam::LargePrintLayout layout = maam::layout_large_print(large_options);
      const std::size_t written = maam::write_large_print(layout, large_folder);
      std::printf("maam-fixtures: wrote %zu waypoints in %d heights (radius %.2f mm, rim %.1f deg, pit %.1f deg, "
                  "support %.1f mm beside the part, 0: none) to %s\n",
                  written, layout.layers, layout.radius_mm, layout.rim_tilt_deg, layout.pit_tilt_deg,
                  layout.support_gap_mm, large_folder.string().c_str());
      return 0;
    }
    const maam::SampleModel model = maam::make_dome(options);
    maam::write_reference_model(model, folder);
    std::printf("maam-fixtures: wrote %zu waypoints in %zu layers to %s\n", model.job.waypoint_count(),
                model.job.layers.size(), folder.string().c_str());
  } catch (const maam::InputError& e) {
    std::fprintf(stderr, "maam-fixtures: error: %s\n", e.what());
    return 1;
  }
  return 0;
}
