// Reads written G-code back with the machine's FK and measures how far each planned waypoint is
// from where the firmware puts the tip, and how far the nozzle axis is from the planned
// orientation: the proof that the writer, the axis letters and the dialect agree with the plan.
#pragma once

#include <cstddef>
#include <deque>
#include <optional>
#include <string_view>

#include "maam/gcode/gcode_executor.hpp"
#include "maam/machine/machine_profile.hpp"
#include "maam/trajectory.hpp"

namespace maam {

struct PoseCheck {
  std::size_t waypoints = 0;              //!< trajectory points checked
  std::size_t matched = 0;                //!< points a written move reaches (within match radius)
  double max_position_error_mm = 0.0;     //!< over matched points
  double max_orientation_error_deg = 0.0; //!< over matched points, against the planned orientation
  std::size_t worst_position_point = 0;   //!< index in trajectory order
  std::size_t worst_orientation_point = 0;
  //! Points inside a line the writer joined (LinuxCNC): no move ends at them; they lie on the line.
  std::size_t on_joined_lines = 0;
  double max_joined_position_error_mm = 0.0;
  double max_joined_orientation_error_deg = 0.0;
};

//! Re-reads `gcode` as the profile's firmware and walks the trajectory in order, matching each
//! point to the first later move (same tool) whose tip lies within `match_radius_mm`, or, failing
//! that, to the line of the next move when it passes the point within the joined-line tolerances;
//! points without either count as unmatched.
PoseCheck check_written_poses(std::string_view gcode, const MachineTrajectory& trajectory,
                              const MachineProfile& profile, double match_radius_mm = 0.01);

//! The same check fed as the plan is written: paths as they are planned, move ends as the
//! written lines are executed (paths before the moves that reach them). It holds only the points
//! whose moves have not all been read, and the moves a later point may still look at.
class PoseChecker {
 public:
  explicit PoseChecker(const MachineProfile& profile, double match_radius_mm = 0.01);
  ~PoseChecker();
  PoseChecker(const PoseChecker&) = delete;
  PoseChecker& operator=(const PoseChecker&) = delete;
  void add_path(const TrajectoryPath& path);
  void add_move(const MoveEnd& move);
  PoseCheck finish();                     //!< once, after the last path and move

 private:
  //! A planned point waiting for the moves that reach it.
  struct Pending {
    TrajectoryPoint point;
    int tool = 0;
    bool first = false;                   //!< a path's first point
    std::optional<Vec3> after;            //!< a first point's successor in its path, if any
  };
  void settle(bool at_end);
  void match(const Pending& pending);

  const MachineProfile& profile_;
  KinematicChain chain_;
  double match_radius_mm_;
  std::deque<Pending> pending_;
  std::deque<MoveEnd> moves_;             //!< moves first_move_ onwards
  std::size_t first_move_ = 0;
  std::size_t next_ = 0;                  //!< moves before this are spent
  PoseCheck check_;
};

}  // namespace maam
