// The planning facade: a print job and a machine in, a machine trajectory and what happened out.
// Runs ALGORITHM.md steps 1, 2, 4, 5 (and step 3 through the collision interfaces when given).
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <functional>
#include <string>
#include <utility>
#include <vector>

#include "maam/collision/collision.hpp"
#include "maam/machine/machine_profile.hpp"
#include "maam/plan/singular_axis_rate.hpp"
#include "maam/plan/singularity.hpp"
#include "maam/plan/smoothing.hpp"
#include "maam/plan/time_budget.hpp"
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
  //! Singularity-aware only: the singular axis's rate kept by turning nozzles about the singular
  //! direction within a tolerance (off unless the profile asks).
  SingularAxisRateSettings singular_axis_rate;
  //! Where the rotary axes stand when the job starts (a G-code stream planned layer by layer
  //! continues from the previous layer's end) [rad]; the winding is kept.
  std::array<double, 2> start_rotary_rad{0.0, 0.0};
  const ValidityChecker* validity = nullptr;  //!< null: collision checking off
  const MotionValidator* motion = nullptr;
  //! Checkers equal to validity and motion, each safe to call beside them from a thread of its
  //! own (FastCollisionChecker::sibling): a path's poses and sweeps are then checked in parallel
  //! batches. The plan does not depend on how many there are.
  std::vector<std::pair<const ValidityChecker*, const MotionValidator*>> parallel_checkers;
  //! Orientation variants for a waypoint whose own orientation collides (ALGORITHM.md step 3).
  struct Variants {
    int count = 8;                          //!< k samples per round
    double cap_rad = deg_to_rad(45.0);      //!< beta around an ordinary orientation
    double singular_cap_rad = deg_to_rad(10.0);  //!< beta around a singularity-processed one
    //! A move that collides in every pairing of its waypoints' poses: both waypoints get free
    //! variants on this cap (beta) before the toolpath is broken there; false breaks at once.
    bool widen_blocked_moves = true;
    double move_cap_rad = deg_to_rad(15.0);
    double widen = 1.1;                     //!< beta grows by this while no variant is free
    int max_rounds = 12;
    std::uint64_t seed = 1;
    //! No free variant: false prints the least-penetrating one, true leaves the waypoint out;
    //! either way it is reported.
    bool skip_unavoidable = false;
  } variants;

  //! With a motion validator: each travel between paths is checked against the material printed
  //! before the next path and re-routed where it collides (TrajectoryPath::arrival). False: the
  //! profile's travels, unchecked (the G-code input writes travels of its own).
  bool check_travels = true;

  //! Called on the planning thread after each toolpath with the waypoints planned so far (printed or
  //! not); empty: nothing is called. For progress displays only: the plan does not depend on it.
  std::function<void(std::size_t waypoints_done)> progress;
  //! Set: called on the planning thread after each toolpath with the trajectory paths it gave, in
  //! print order; they are then dropped, and PlanResult::trajectory holds none. A large print is
  //! written and checked as it is planned, without its whole trajectory in memory.
  std::function<void(std::vector<TrajectoryPath>& paths)> paths_planned;
  //! Checked before each toolpath: past it, plan() throws BudgetExceeded.
  Deadline deadline = kNoDeadline;

  //! Profile values for the angle and speed.
  static PlannerSettings from_profile(const MachineProfile& profile);
};

//! The singular axis's rate shaping the profile asks for at this target tip speed (off when its
//! tolerance is 0): the axis's top speed, and for LinuxCNC its acceleration per stop-bound line.
SingularAxisRateSettings singular_axis_rate_settings(const MachineProfile& profile, double target_speed_mm_s);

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

//! A waypoint no variant could free: printed with the least-penetrating one, or skipped.
struct CollisionRecord {
  std::size_t layer = 0;
  std::size_t waypoint_id = 0;
  double penetration_mm = 0.0;
  bool skipped = false;
};

//! A waypoint by its layer and print-order id.
struct WaypointPlace {
  std::size_t layer = 0;
  std::size_t waypoint_id = 0;
};

struct CollisionSummary {
  bool enabled = false;
  std::size_t waypoints_colliding = 0;    //!< whose own orientation collided: needed variants
  std::vector<WaypointPlace> needing_variants;  //!< those waypoints, in the order met
  std::size_t waypoints_freed = 0;        //!< of those, printed with a free variant
  std::size_t variants_drawn = 0;
  std::size_t variant_rounds = 0;         //!< rounds of drawing, widening included
  std::vector<CollisionRecord> unavoidable;
  //! Stretches where no collision-free chain of edges existed: planned without the edge check,
  //! with a break at each colliding edge of the chosen path.
  std::size_t edge_fallbacks = 0;
  //! Waypoints at the ends of such a move given free variants near their orientation first.
  std::size_t waypoints_widened_for_moves = 0;
  std::size_t breaks_for_collision = 0;
  //! Breaks whose arrival pose collided at the resume, resumed in another free candidate instead.
  std::size_t resumes_moved = 0;
  //! Speed breaks whose resume pose or resumed segment collided, resumed in a free candidate.
  std::size_t speed_resumes_moved = 0;
  //! The first path's arrival, checked from the first pose it writes on (the move there leaves the
  //! start code's pose, which the plan does not know): whether its profile route collides, and
  //! whether another route was found free.
  bool first_arrival_checked = false;
  bool first_arrival_colliding = false;
  bool first_arrival_rerouted = false;
  //! The lift along the nozzle after the last path, against the whole print: it has no other route.
  bool final_lift_checked = false;
  bool final_lift_colliding = false;
  std::size_t travels_checked = 0;        //!< travels between paths (the first arrival not counted)
  //! Of those, travels whose profile route collides: re-routed when another route is free.
  std::size_t travels_colliding = 0;
  std::size_t travels_rerouted = 0;
  //! Of the colliding ones, travels from or into a pose that collides (an unavoidable waypoint, the
  //! ends of a colliding edge printed): no route can be free, and the pose is reported already.
  std::size_t travels_at_colliding_poses = 0;
  //! Other travels no route makes free, printed by the profile's route: by the waypoint each arrives at.
  std::vector<WaypointPlace> travels_unavoidable;
  //! Breaks whose resume pose or resumed segment still collides (printed and reported): no
  //! candidate of either waypoint's column prints that segment free.
  std::size_t colliding_edges_printed = 0;
  std::vector<WaypointPlace> colliding_edges;  //!< those segments, by the waypoint each ends at
};

struct PlanSummary {
  std::size_t toolpaths = 0;
  std::size_t waypoints_planned = 0;      //!< waypoints in the trajectory (resumed ones counted once)
  std::size_t singular_waypoints = 0;
  std::size_t rate_shaped_waypoints = 0;  //!< nozzle axes turned to keep the singular axis's rate
  std::vector<SingularRunRecord> singular_runs;
  std::vector<BreakRecord> breaks;
  std::vector<SkippedWaypoint> not_printed;  //!< unreachable waypoints, with reasons
  std::size_t nodes = 0;                  //!< candidate configurations in the graphs
  CollisionSummary collision;
};

struct PlanResult {
  MachineTrajectory trajectory;
  PlanSummary summary;
};

PlanResult plan(const PrintJob& job, const MachineProfile& profile, const PlannerSettings& settings);

}  // namespace maam
