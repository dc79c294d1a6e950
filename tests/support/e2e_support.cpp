#include "e2e_support.hpp"

#include <random>
#include <sstream>

#include "maam/gcode/gcode_executor.hpp"
#include "maam/io/waypoint_reader.hpp"
#include "maam/machine/machine_profile.hpp"

namespace maam::test {

std::filesystem::path scratch_dir(const std::string& name) {
  std::random_device rd;
  const auto dir = std::filesystem::temp_directory_path() / ("maam_" + name + "_" + std::to_string(rd()));
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  return dir;
}

SegmentCheck check_segments(const PipelineOptions& options, const std::string& gcode) {
  const MachineProfile profile = load_machine_profile(resolve_machine_profile(options.machine));
  WaypointReaderOptions reader;
  reader.up_axis = options.up_axis;
  const PrintJob job = read_waypoint_folder(options.input, reader);
  std::istringstream in(gcode);
  ExecutionOptions exec;
  exec.keep_segments = true;
  const ExecutionStats stats = execute_gcode(in, profile, exec);

  SegmentCheck check;
  constexpr double kTolerance_mm = 2e-3;
  std::size_t next = 0;  // segments come out in print order; a break may insert none between
  for (const Layer& layer : job.layers)
    for (const Toolpath& path : layer.toolpaths)
      for (std::size_t i = 1; i < path.waypoints.size(); ++i) {
        ++check.expected;
        const Vec3& a = path.waypoints[i - 1].position_mm;
        const Vec3& b = path.waypoints[i].position_mm;
        std::size_t k = next;
        for (; k < stats.segments.size(); ++k) {
          const ExecutedSegment& s = stats.segments[k];
          if ((s.from_mm - a).norm() < kTolerance_mm && (s.to_mm - b).norm() < kTolerance_mm) break;
        }
        if (k == stats.segments.size()) {
          if (check.missing++ == 0) check.first_missing_id = path.waypoints[i].id;
          continue;
        }
        const ExecutedSegment& s = stats.segments[k];
        check.max_position_error_mm = std::max({check.max_position_error_mm, (s.from_mm - a).norm(), (s.to_mm - b).norm()});
        ++check.found;
        next = k + 1;
      }
  return check;
}

std::filesystem::path reference_model(const std::string& name) {
  const std::filesystem::path dir = std::filesystem::path(MAAM_SHARED_DIR) / "datasets/maam-reference/models" / name;
  return std::filesystem::is_directory(dir / "waypoint") ? dir : std::filesystem::path();
}

}  // namespace maam::test
