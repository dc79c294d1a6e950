// Helpers shared by the end-to-end and reference-data tests.
#pragma once

#include <filesystem>
#include <string>

#include "maam/pipeline.hpp"

namespace maam::test {

//! A fresh empty folder under the system temp folder.
std::filesystem::path scratch_dir(const std::string& name);

struct SegmentCheck {
  std::size_t expected = 0;               //!< segments between consecutive waypoints of the input
  std::size_t found = 0;                  //!< of those, written as extruding moves
  std::size_t missing = 0;
  std::size_t first_missing_id = 0;
  double max_position_error_mm = 0.0;
  std::size_t in_joined_lines = 0;        //!< found inside a line the writer joined (LinuxCNC)
  double max_joined_error_mm = 0.0;       //!< their waypoints' distance to the line
};

//! Re-reads `gcode` with the profile's FK and checks that every segment between consecutive
//! waypoints of every toolpath of the (re-read) input is printed, in order, within 2 um, or lies
//! within the joined-line tolerances on a line the writer joined.
SegmentCheck check_segments(const PipelineOptions& options, const std::string& gcode);

//! The reference dataset folder of one model, or empty when ../shared is absent.
std::filesystem::path reference_model(const std::string& name);

//! Rewrites `count` waypoints of a waypoint file from 1-based line `first_line` on with their z set
//! to `z_mm` (x y z nx ny nz kept otherwise): waypoints pushed, for instance, under the platform.
void set_waypoint_z(const std::filesystem::path& file, int first_line, int count, double z_mm);

}  // namespace maam::test
