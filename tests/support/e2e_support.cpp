#include "e2e_support.hpp"

#include <fstream>
#include <limits>
#include <random>
#include <sstream>

#include <fmt/format.h>

#include "maam/gcode/gcode_executor.hpp"
#include "maam/gcode/line_interpolation.hpp"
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
  exec.keep_moves = true;
  const ExecutionStats stats = execute_gcode(in, profile, exec);
  std::vector<const ExecutedMove*> extruding;  // the segments' moves, in the same order
  for (const ExecutedMove& m : stats.executed_moves)
    if (m.extruding) extruding.push_back(&m);
  const KinematicChain chain = profile.chain();
  const Vec3 offset = profile.tools.empty() ? Vec3::Zero() : profile.tools[0].offset_mm;
  // How far `p` is from the line of extruding move k, when it lies on its inside (else infinity).
  auto off_line = [&](std::size_t k, const Vec3& p) {
    const ExecutedSegment& s = stats.segments[k];
    const LineEnds line{extruding[k]->from, extruding[k]->to, s.from_mm, s.to_mm};
    const LinePoint q = nearest_along(chain, line, p, profile.dialect == Dialect::tcp, offset);
    return q.s > 0.0 && q.s < 1.0 ? (q.tip_mm - p).norm() : std::numeric_limits<double>::infinity();
  };

  SegmentCheck check;
  constexpr double kTolerance_mm = 2e-3;
  std::size_t next = 0;  // segments come out in print order; a break may insert none between
  for (const Layer& layer : job.layers)
    for (const Toolpath& path : layer.toolpaths)
      for (std::size_t i = 1; i < path.waypoints.size(); ++i) {
        ++check.expected;
        const Vec3& a = path.waypoints[i - 1].position_mm;
        const Vec3& b = path.waypoints[i].position_mm;
        auto exact = [&](std::size_t j) {
          const ExecutedSegment& s = stats.segments[j];
          return (s.from_mm - a).norm() < kTolerance_mm && (s.to_mm - b).norm() < kTolerance_mm;
        };
        if (next < stats.segments.size() && !exact(next) && extruding.size() == stats.segments.size()) {
          // Inside a joined line: a is its start or on it, b on it or its end.
          const ExecutedSegment& s = stats.segments[next];
          const double ea = (s.from_mm - a).norm() < kTolerance_mm ? 0.0 : off_line(next, a);
          const bool b_end = (s.to_mm - b).norm() < kTolerance_mm;
          const double eb = b_end ? 0.0 : off_line(next, b);
          if (std::max(ea, eb) <= kJoinedLineToleranceMm) {
            ++check.found;
            ++check.in_joined_lines;
            check.max_joined_error_mm = std::max({check.max_joined_error_mm, ea, eb});
            if (b_end) ++next;
            continue;
          }
        }
        std::size_t k = next;
        while (k < stats.segments.size() && !exact(k)) ++k;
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

void set_waypoint_z(const std::filesystem::path& file, int first_line, int count, double z_mm) {
  std::ifstream in(file);
  std::stringstream text;
  std::string line;
  for (int k = 1; std::getline(in, line); ++k) {
    if (k >= first_line && k < first_line + count) {
      std::istringstream fields(line);
      double x, y, z, nx, ny, nz;
      fields >> x >> y >> z >> nx >> ny >> nz;
      line = fmt::format("{} {} {} {} {} {}", x, y, z_mm, nx, ny, nz);
    }
    text << line << "\n";
  }
  in.close();
  std::ofstream(file) << text.str();
}

}  // namespace maam::test
