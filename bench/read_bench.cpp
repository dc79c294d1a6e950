// Times reading a waypoint folder and assigning layer thickness: read_bench <model dir> [y] [threads] [repeats]
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <string>

#include "maam/io/layer_thickness.hpp"
#include "maam/io/waypoint_reader.hpp"

int main(int argc, char** argv) {
  if (argc < 2) {
    std::fprintf(stderr, "usage: read_bench <model dir with waypoint/ and layer/> [y] [threads] [repeats]\n");
    return 2;
  }
  const std::filesystem::path model = argv[1];
  const bool up_y = argc > 2 && std::string(argv[2]) == "y";
  const unsigned threads = argc > 3 ? static_cast<unsigned>(std::atoi(argv[3])) : 0u;
  const int repeats = argc > 4 ? std::max(1, std::atoi(argv[4])) : 5;
  using clock = std::chrono::steady_clock;
  double best_read = 1e9, best_thickness = 1e9;
  for (int r = 0; r < repeats; ++r) {
    maam::WaypointReaderOptions reader;
    reader.up_axis = up_y ? maam::UpAxis::y : maam::UpAxis::z;
    reader.threads = threads;
    const auto t0 = clock::now();
    maam::PrintJob job = maam::read_waypoint_folder(model / "waypoint", reader);
    const auto t1 = clock::now();
    maam::ThicknessOptions options;
    options.layer_folder = model / "layer";
    options.threads = threads;
    const maam::ThicknessStats stats = maam::assign_layer_thickness(job, options, up_y);
    const auto t2 = clock::now();
    best_read = std::min(best_read, std::chrono::duration<double>(t1 - t0).count());
    best_thickness = std::min(best_thickness, std::chrono::duration<double>(t2 - t1).count());
    if (r == 0) {
      std::size_t support = 0, paths = 0;
      for (const auto& layer : job.layers) {
        support += layer.support ? 1 : 0;
        paths += layer.toolpaths.size();
      }
      std::printf("layers %zu (support %zu), toolpaths %zu, waypoints %zu (read %zu, skipped %zu, merged %zu), "
                  "flipped %zu\n",
                  job.layers.size(), support, paths, job.waypoint_count(), job.waypoints_read, job.skipped.size(),
                  job.duplicates_merged, job.layers_flipped);
      std::printf("thickness: source %s, surfaces %zu, triangles %zu, rays %zu, platform %zu, low %zu, high %zu, "
                  "fallback layers %zu, waypoint hits %zu\n",
                  stats.source.c_str(), stats.surfaces_loaded, stats.triangles, stats.rays, stats.platform,
                  stats.clamped_low, stats.clamped_high, stats.fallback_layers, stats.waypoint_hits);
    }
  }
  std::printf("best of %d: read %.1f ms, thickness %.1f ms\n", repeats, best_read * 1e3, best_thickness * 1e3);
  return 0;
}
