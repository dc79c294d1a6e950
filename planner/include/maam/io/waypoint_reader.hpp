// Reads the reference waypoint format: a folder of layer files N.txt / NS.txt (support), one
// waypoint "x y z nx ny nz" per line, natural sort order of N is print order.
#pragma once

#include <filesystem>

#include "maam/waypoint.hpp"

namespace maam {

enum class UpAxis { z, y };

struct WaypointReaderOptions {
  UpAxis up_axis = UpAxis::z;             //!< y: convert with y' = -z, z' = y
  double jump_mm = 5.0;                   //!< a longer step starts a new toolpath
  double support_jump_mm = 6.0;           //!< the same for support layers
  double flip_share = 0.2;                //!< flip a layer when more of its normals point down
  double default_width_mm = 0.7;
  double duplicate_tolerance_mm = 1e-9;   //!< consecutive waypoints closer than this are merged
  unsigned threads = 0;                   //!< files read in parallel; 0: hardware concurrency. Results do not depend on it
};

//! Throws InputError for a missing or empty folder and for malformed lines (file:line and what to
//! fix). Recoverable single waypoints (zero-length normal, NaN) go to PrintJob::skipped instead.
PrintJob read_waypoint_folder(const std::filesystem::path& folder, const WaypointReaderOptions& options);

}  // namespace maam
