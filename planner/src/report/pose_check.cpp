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

PoseChecker::PoseChecker(const MachineProfile& profile, double match_radius_mm)
    : profile_(profile), chain_(profile.chain()), match_radius_mm_(match_radius_mm) {}
PoseChecker::~PoseChecker() = default;

void PoseChecker::add_path(const TrajectoryPath& path) {
  for (std::size_t k = 0; k < path.points.size(); ++k) {
    Pending p{path.points[k], path.tool, k == 0, std::nullopt};
    if (k == 0 && path.points.size() > 1) p.after = path.points[1].waypoint.position_mm;
    pending_.push_back(std::move(p));
  }
  settle(false);
}

void PoseChecker::add_move(const MoveEnd& move) {
  moves_.push_back(move);
  settle(false);
}

PoseCheck PoseChecker::finish() {
  settle(true);
  return check_;
}

void PoseChecker::settle(bool at_end) {
  // A point looks at most kSearchWindow moves past `next`: it is settled once they are read.
  while (!pending_.empty() && (at_end || first_move_ + moves_.size() >= next_ + kSearchWindow)) {
    match(pending_.front());
    pending_.pop_front();
    // Moves before next - 1 are never looked at again.
    while (first_move_ + 1 < next_ && !moves_.empty()) moves_.pop_front(), ++first_move_;
  }
}

void PoseChecker::match(const Pending& pending) {
  const std::size_t total = first_move_ + moves_.size();
  const auto move = [&](std::size_t j) -> const MoveEnd& { return moves_[j - first_move_]; };
  const TrajectoryPoint& point = pending.point;
  const std::size_t index = check_.waypoints++;
  const Vec3& p = point.waypoint.position_mm;
  // Which written move reaches this point. Inside a path: the next move at the point, or the
  // previous one when this point's words round to it (pick the closer of the two, so a
  // neighbour a few micrometres away does not stand in for it). A path's first point: the
  // closest move at the point before the print leaves it, the last of equals, since the moves
  // before that (a retract after a break) may sit there in the previous orientation.
  const auto within = [&](std::size_t j, const Vec3& q) {
    return move(j).tool == pending.tool && (move(j).tip_mm - q).norm() <= match_radius_mm_;
  };
  const std::size_t last = std::min(total, next_ + kSearchWindow);
  std::optional<std::size_t> pick;
  if (pending.first) {
    for (std::size_t j = next_; j < last; ++j) {
      if (within(j, p)) {
        // Closest wins; among equals the later (after a break: the new orientation).
        if (!pick || (move(j).tip_mm - p).norm() <= (move(*pick).tip_mm - p).norm() + 1e-9) pick = j;
      } else if (pick && (!pending.after || within(j, *pending.after))) {
        break;  // the print (or a travel) left p
      }
    }
  } else {
    for (std::size_t j = next_; j < last && !pick; ++j)
      if (within(j, p)) pick = j;
    if (next_ > 0 && within(next_ - 1, p) &&
        (!pick || (move(next_ - 1).tip_mm - p).norm() < (move(*pick).tip_mm - p).norm()))
      pick = next_ - 1;
  }
  if (!pick && !pending.first && next_ > 0 && next_ < total && move(next_).tool == pending.tool &&
      on_joined_line(move(next_ - 1), move(next_), point, chain_, profile_, check_))
    return;
  if (!pick) return;
  const MoveEnd& m = move(*pick);
  const double error_mm = (m.tip_mm - p).norm();
  ++check_.matched;
  const double angle_deg = angle_deg_between(m.axis, point.waypoint.orientation.normalized());
  if (error_mm > check_.max_position_error_mm) {
    check_.max_position_error_mm = error_mm;
    check_.worst_position_point = index;
  }
  if (angle_deg > check_.max_orientation_error_deg) {
    check_.max_orientation_error_deg = angle_deg;
    check_.worst_orientation_point = index;
  }
  next_ = *pick + 1;
}

PoseCheck check_written_poses(std::string_view gcode, const MachineTrajectory& trajectory,
                              const MachineProfile& profile, double match_radius_mm) {
  PoseChecker checker(profile, match_radius_mm);
  for (const TrajectoryPath& path : trajectory.paths) checker.add_path(path);
  ViewSource source(gcode);
  std::istream in(&source);
  ExecutionOptions options;
  options.on_move_end = [&checker](const MoveEnd& m) { checker.add_move(m); };
  execute_gcode(in, profile, options);
  return checker.finish();
}

}  // namespace maam
