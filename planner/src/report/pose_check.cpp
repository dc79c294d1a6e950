#include "maam/report/pose_check.hpp"

#include <algorithm>
#include <cmath>
#include <string>
#include <istream>
#include <optional>
#include <streambuf>

#include "maam/gcode/gcode_executor.hpp"
#include "maam/gcode/line_interpolation.hpp"
#include "maam/io/memory_streams.hpp"

namespace maam {
namespace {

// A travel between paths is a handful of moves (retract, lift, safe height, above, down);
// a point further ahead than this has no move of its own.
constexpr std::size_t kSearchWindow = 64;

//! atan2 of sine and cosine stays accurate for tiny angles, where acos loses digits.
double angle_deg_between(const Vec3& a, const Vec3& b) { return rad_to_deg(std::atan2(a.cross(b).norm(), a.dot(b))); }

//! A point inside the line from `a` to `b` (one the writer joined): counted when the line passes
//! it within the joined-line tolerances.
bool on_joined_line(const MoveEnd& a, const MoveEnd& b, const TrajectoryPoint& point, const KinematicChain& chain,
                    const MachineProfile& profile, PoseCheck& check) {
  const Vec3& p = point.waypoint.position_mm;
  const Vec3 offset = profile.tools.empty() ? Vec3::Zero() : profile.tools[std::size_t(b.tool)].offset_mm;
  const LinePoint q = nearest_along(chain, {a.axes, b.axes, a.tip_mm, b.tip_mm}, p, profile.dialect == Dialect::tcp, offset);
  const double error_mm = (q.tip_mm - p).norm();
  const double angle_deg = angle_deg_between(q.axis, point.waypoint.orientation.normalized());
  if (q.s <= 0.0 || q.s >= 1.0 || error_mm > kJoinedLineToleranceMm || angle_deg > kJoinedLineToleranceDeg) return false;
  ++check.on_joined_lines;
  check.max_joined_position_error_mm = std::max(check.max_joined_position_error_mm, error_mm);
  check.max_joined_orientation_error_deg = std::max(check.max_joined_orientation_error_deg, angle_deg);
  return true;
}

}  // namespace

PoseCheck check_written_poses(std::string_view gcode, const MachineTrajectory& trajectory,
                              const MachineProfile& profile, double match_radius_mm) {
  ViewSource source(gcode);
  std::istream in(&source);
  ExecutionOptions options;
  options.keep_move_ends = true;
  const ExecutionStats executed = execute_gcode(in, profile, options);
  const std::vector<MoveEnd>& moves = executed.move_ends;
  const KinematicChain chain = profile.chain();

  PoseCheck check;
  std::size_t next = 0;  // moves before this are spent
  for (const TrajectoryPath& path : trajectory.paths) {
    for (std::size_t k = 0; k < path.points.size(); ++k) {
      const TrajectoryPoint& point = path.points[k];
      const std::size_t index = check.waypoints++;
      const Vec3& p = point.waypoint.position_mm;
      // Which written move reaches this point. Inside a path: the next move at the point, or the
      // previous one when this point's words round to it (pick the closer of the two, so a
      // neighbour a few micrometres away does not stand in for it). A path's first point: the
      // closest move at the point before the print leaves it, the last of equals, since the moves
      // before that (a retract after a break) may sit there in the previous orientation.
      const auto within = [&](std::size_t j, const Vec3& q) {
        return moves[j].tool == path.tool && (moves[j].tip_mm - q).norm() <= match_radius_mm;
      };
      const std::size_t last = std::min(moves.size(), next + kSearchWindow);
      std::optional<std::size_t> pick;
      if (k == 0) {
        const Vec3* after = path.points.size() > 1 ? &path.points[1].waypoint.position_mm : nullptr;
        for (std::size_t j = next; j < last; ++j) {
          if (within(j, p)) {
            // Closest wins; among equals the later (after a break: the new orientation).
            if (!pick || (moves[j].tip_mm - p).norm() <= (moves[*pick].tip_mm - p).norm() + 1e-9) pick = j;
          } else if (pick && (!after || within(j, *after))) {
            break;  // the print (or a travel) left p
          }
        }
      } else {
        for (std::size_t j = next; j < last && !pick; ++j)
          if (within(j, p)) pick = j;
        if (next > 0 && within(next - 1, p) &&
            (!pick || (moves[next - 1].tip_mm - p).norm() < (moves[*pick].tip_mm - p).norm()))
          pick = next - 1;
      }
      if (!pick && k > 0 && next > 0 && next < moves.size() && moves[next].tool == path.tool &&
          on_joined_line(moves[next - 1], moves[next], point, chain, profile, check))
        continue;
      if (pick) {
        const std::size_t j = *pick;
        const MoveEnd& m = moves[j];
        const double error_mm = (m.tip_mm - p).norm();
        ++check.matched;
        const double angle_deg = angle_deg_between(m.axis, point.waypoint.orientation.normalized());
        if (error_mm > check.max_position_error_mm) {
          check.max_position_error_mm = error_mm;
          check.worst_position_point = index;
        }
        if (angle_deg > check.max_orientation_error_deg) {
          check.max_orientation_error_deg = angle_deg;
          check.worst_orientation_point = index;
        }
        next = j + 1;
      }
    }
  }
  return check;
}

}  // namespace maam
