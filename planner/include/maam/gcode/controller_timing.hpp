// How long LinuxCNC 2.9's trajectory planner takes for each line of a program, stepped at its servo
// period: the canonical layer's per-axis limits (a line's path speed and acceleration are those at
// which no axis exceeds its own), parabolic blends between consecutive lines under G64 (a line
// that turns a rotary axis, or moves an extruder axis among A B C U V W, never gets a tangent blend
// or look-ahead: it is planned to stop at its end at half its acceleration, and the next line
// starts once it decelerates below the blend speed), and a stop between G0 and G1. So a run of
// short rotary-heavy lines takes about sqrt(2 max_i(d_i / a_i)) per line, whatever its length.
// Lines that move X Y Z alone are timed the same way (their tangent blends are not modelled): an
// upper bound there.
#pragma once

#include <cstddef>
#include <limits>
#include <optional>
#include <vector>

#include "maam/gcode/gcode_executor.hpp"
#include "maam/machine/machine_profile.hpp"

namespace maam {

struct ControllerTimingOptions {
  double servo_period_s = 0.001;          //!< [EMCMOT]SERVO_PERIOD (the trajectory period too)
  //! [TRAJ]MAX_LINEAR_VELOCITY: caps the XYZ path speed of lines that are not pure rotary.
  double max_linear_velocity = std::numeric_limits<double>::infinity();
  //! The extruder axis's [AXIS] limits; the defaults keep it from limiting any move.
  double extruder_max_velocity = 1000.0;
  double extruder_max_acceleration = 100000.0;
};

//! The controller's time for each move, in order (moves from execute_gcode's keep_moves): the
//! servo cycles in which it reports the move as its current line. They add up to the program's.
std::vector<double> linuxcnc_move_times(const std::vector<ExecutedMove>& moves, const MachineProfile& profile,
                                        const ControllerTimingOptions& options = {});

//! For a LinuxCNC profile, the whole program's time on its planner from a re-read made with
//! keep_moves (the moves are released then); none for other controllers.
std::optional<double> take_linuxcnc_time_s(ExecutionStats& executed, const MachineProfile& profile);

}  // namespace maam
