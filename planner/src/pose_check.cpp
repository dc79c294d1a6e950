#include "maam/pose_check.hpp"

#include <algorithm>
#include <cmath>
#include <string>
#include <istream>
#include <streambuf>

#include "maam/gcode_executor.hpp"

namespace maam {
namespace {

//! Input stream over text it does not own, without copying it.
class ViewSource : public std::streambuf {
 public:
  explicit ViewSource(std::string_view text) {
    char* begin = const_cast<char*>(text.data());  // read-only use: get area only
    setg(begin, begin, begin + text.size());
  }
};

// A travel between paths is a handful of moves (retract, lift, safe height, above, down);
// a point further ahead than this has no move of its own.
constexpr std::size_t kSearchWindow = 64;

}  // namespace

PoseCheck check_written_poses(std::string_view gcode, const MachineTrajectory& trajectory,
                              const MachineProfile& profile, double match_radius_mm) {
  ViewSource source(gcode);
  std::istream in(&source);
  ExecutionOptions options;
  options.keep_move_ends = true;
  const ExecutionStats executed = execute_gcode(in, profile, options);
  const std::vector<MoveEnd>& moves = executed.move_ends;

  PoseCheck check;
  std::size_t next = 0;  // moves before this are spent
  for (const TrajectoryPath& path : trajectory.paths) {
    for (std::size_t k = 0; k < path.points.size(); ++k) {
      const TrajectoryPoint& point = path.points[k];
      const std::size_t index = check.waypoints++;
      const Vec3& p = point.waypoint.position_mm;
      // Inside a path, a point whose words round to the previous move's is reached by that move:
      // start there. A path's first point is always reached by a travel of its own (after a
      // break it repeats the last point in another orientation).
      const std::size_t first = (k > 0 && next > 0) ? next - 1 : next;
      const std::size_t last = std::min(moves.size(), first + kSearchWindow);
      for (std::size_t j = first; j < last; ++j) {
        const MoveEnd& m = moves[j];
        const double error_mm = (m.tip_mm - p).norm();
        if (m.tool != path.tool || error_mm > match_radius_mm) continue;
        ++check.matched;
        // atan2 of sine and cosine stays accurate for tiny angles, where acos loses digits.
        const Vec3 n = point.waypoint.orientation.normalized();
        const double angle_deg = rad_to_deg(std::atan2(m.axis.cross(n).norm(), m.axis.dot(n)));
        if (error_mm > check.max_position_error_mm) {
          check.max_position_error_mm = error_mm;
          check.worst_position_point = index;
        }
        if (angle_deg > check.max_orientation_error_deg) {
          check.max_orientation_error_deg = angle_deg;
          check.worst_orientation_point = index;
        }
        next = j + 1;
        break;
      }
    }
  }
  return check;
}

}  // namespace maam
