// Writes a MachineTrajectory as G-code in the profile's dialect: per-segment feed, relative
// extrusion from the bead volume, travels with retraction and a safe lift, tool changes.
#pragma once

#include <cstddef>
#include <memory>
#include <ostream>
#include <string>
#include <vector>

#include "maam/machine/machine_profile.hpp"
#include "maam/trajectory.hpp"

namespace maam {

struct WriteStats {
  std::size_t lines = 0;
  std::size_t extruding_segments = 0;
  std::size_t travels = 0;
  std::size_t tool_changes = 0;
  double planned_time_s = 0.0;            //!< sum of planned segment times, travels included
  double filament_mm = 0.0;               //!< total filament length pushed
  //! LinuxCNC: segments written as part of a longer line (the controller stops at the end of
  //! every line that turns a rotary axis); every waypoint inside stays within the joined-line
  //! tolerances of line_interpolation.hpp.
  std::size_t merged_segments = 0;
};

//! Filament length [mm] for the bead between two waypoints: the paper's volume
//! k/4 (T_a + T_b)(W_a + W_b) |p_b - p_a| over the filament cross-section.
double segment_filament_mm(const Waypoint& a, const Waypoint& b, const MachineProfile& profile);

//! `header_comments` are written first, each as a ';' comment line. Output is byte-identical for
//! the same input (fixed precision, locale-independent number formatting).
WriteStats write_gcode(std::ostream& out, const MachineTrajectory& trajectory,
                       const MachineProfile& profile, const std::vector<std::string>& header_comments);

//! The same G-code written a path at a time, as the planner hands paths over: a print is written
//! without its whole trajectory held. The header goes out on construction.
class GcodeWriter {
 public:
  GcodeWriter(std::ostream& out, const MachineProfile& profile, std::vector<std::string> layer_names,
              const std::vector<std::string>& header_comments);
  ~GcodeWriter();
  GcodeWriter(const GcodeWriter&) = delete;
  GcodeWriter& operator=(const GcodeWriter&) = delete;
  void path(const TrajectoryPath& path);  //!< in print order
  WriteStats finish();                    //!< once: the last travel, the end code; flushes

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace maam
