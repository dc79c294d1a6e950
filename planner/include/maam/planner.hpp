// The planning facade: a print job and a machine in, a machine trajectory and what happened out.
// Runs ALGORITHM.md steps 1, 2, 4, 5 (and step 3 through the collision interfaces when given).
#pragma once

#include <cstddef>
#include <string>
#include <vector>

#include "maam/collision.hpp"
#include "maam/machine_profile.hpp"
#include "maam/singularity.hpp"
#include "maam/smoothing.hpp"
#include "maam/trajectory.hpp"
#include "maam/waypoint.hpp"

namespace maam {

enum class Strategy {
  singularity_aware,  //!< the method: singular runs processed, shortest path over candidates
  baseline,           //!< the paper's comparison: B and C held in singular regions, breaks at jumps
};

struct PlannerSettings {
  Strategy strategy = Strategy::singularity_aware;
  SmoothingSettings smoothing;
  double singular_angle_rad = deg_to_rad(6.0);
  double target_speed_mm_s = 20.0;
  //! A segment slower than this share above the band's minimum is broken (margin for rounding).
  double break_margin = 0.01;
  //! Baseline only: break between waypoints whose nozzle orientations differ by more than this.
  double baseline_break_angle_rad = deg_to_rad(15.0);
  const ValidityChecker* validity = nullptr;  //!< null: collision checking off
  const MotionValidator* motion = nullptr;

  //! Profile values for the angle and speed.
  static PlannerSettings from_profile(const MachineProfile& profile);
};

struct SingularRunRecord {
  std::size_t layer = 0;
  std::size_t first_id = 0;               //!< waypoint ids of the run's ends
  std::size_t last_id = 0;
  SingularRunKind kind = SingularRunKind::minor_arc;
};

struct BreakRecord {
  std::size_t layer = 0;
  std::size_t waypoint_id = 0;            //!< the waypoint where the print stops and resumes
  double tip_speed_mm_s = 0.0;            //!< the tip speed the segment would have had
};

struct PlanSummary {
  std::size_t toolpaths = 0;
  std::size_t waypoints_planned = 0;      //!< waypoints in the trajectory (resumed ones counted once)
  std::size_t singular_waypoints = 0;
  std::vector<SingularRunRecord> singular_runs;
  std::vector<BreakRecord> breaks;
  std::vector<SkippedWaypoint> not_printed;  //!< unreachable waypoints, with reasons
  std::size_t nodes = 0;                  //!< candidate configurations in the graphs
};

struct PlanResult {
  MachineTrajectory trajectory;
  PlanSummary summary;
};

PlanResult plan(const PrintJob& job, const MachineProfile& profile, const PlannerSettings& settings);

}  // namespace maam
