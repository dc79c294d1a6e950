// maam-to-dialect: a reference waypoint folder written as part-frame tool-vector G-code, so the
// whole chain (slicer -> plugin -> machine G-code) can be run by hand and in tests.
#include <CLI/CLI.hpp>
#include <cstdio>
#include <fstream>

#include "maam/error.hpp"
#include "maam/io/layer_thickness.hpp"
#include "maam/io/toolpath_gcode_reader.hpp"
#include "maam/io/waypoint_reader.hpp"
#include "maam/machine/machine_profile.hpp"

int main(int argc, char** argv) {
  CLI::App app{"Writes a waypoint folder (N.txt: x y z nx ny nz) as tool-vector G-code (G1 X Y Z I J K E)."};
  std::filesystem::path input, output;
  std::string up_axis = "z";
  double feed = 1200.0;
  double filament = 1.75;
  app.add_option("--input", input, "waypoint folder")->required();
  app.add_option("--output", output, "G-code file to write")->required();
  app.add_option("--up-axis", up_axis, "the model's up axis")->check(CLI::IsMember({"z", "y"}))->capture_default_str();
  app.add_option("--feed", feed, "printing feed [mm/min]")->capture_default_str();
  app.add_option("--filament-diameter", filament, "filament diameter [mm] for E")->capture_default_str();
  CLI11_PARSE(app, argc, argv);
  try {
    maam::WaypointReaderOptions reader;
    reader.up_axis = up_axis == "y" ? maam::UpAxis::y : maam::UpAxis::z;
    maam::PrintJob job = maam::read_waypoint_folder(input, reader);
    maam::ThicknessOptions thickness;
    std::filesystem::path folder = std::filesystem::absolute(input).lexically_normal();
    if (folder.filename().empty()) folder = folder.parent_path();
    if (std::filesystem::is_directory(folder.parent_path() / "layer")) thickness.layer_folder = folder.parent_path() / "layer";
    thickness.platform_z_mm = -0.5;
    maam::assign_layer_thickness(job, thickness, reader.up_axis == maam::UpAxis::y);
    const std::string text = maam::write_toolpath_gcode(job, filament, feed);
    std::ofstream out(output, std::ios::binary);
    out.write(text.data(), std::streamsize(text.size()));
    if (!out) throw maam::InputError(output.string(), "cannot write the G-code file");
    std::fprintf(stderr, "maam-to-dialect: %zu layers, %zu waypoints\n", job.layers.size(), job.waypoint_count());
  } catch (const std::exception& e) {
    std::fprintf(stderr, "maam-to-dialect: error: %s\n", e.what());
    return 1;
  }
  return 0;
}
