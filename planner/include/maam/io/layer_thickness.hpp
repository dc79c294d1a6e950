// Layer thickness per waypoint with Embree: rays along -n to the layer surfaces printed before
// (../layer/<name>.obj beside the waypoint folder), or to earlier waypoints when there are none.
#pragma once

#include <cstddef>
#include <filesystem>
#include <string>
#include <vector>

#include "maam/waypoint.hpp"

namespace maam {

struct ThicknessOptions {
  std::filesystem::path layer_folder;     //!< folder with <layer name>.obj; empty: use waypoints
  double platform_z_mm = 0.0;             //!< platform top in the part frame
  double min_mm = 0.1;                    //!< clamp range
  double max_mm = 1.5;
  unsigned threads = 0;                   //!< 0: hardware concurrency; results do not depend on it
};

struct ThicknessStats {
  std::string source;                     //!< "layer_surfaces" or "earlier_waypoints"
  std::size_t rays = 0;
  std::size_t platform = 0;               //!< waypoints measured to the platform (first layer, no hit)
  std::size_t clamped_low = 0;
  std::size_t clamped_high = 0;
  std::size_t surfaces_loaded = 0;
  std::size_t triangles = 0;
  //! Layers without a usable <name>.obj while others have one: their waypoints (spheres of half the
  //! bead width) stand in for the missing surface, for this layer's rays and for later layers' rays.
  std::size_t fallback_layers = 0;
  std::vector<std::string> missing_surfaces;  //!< names of those layers, in print order
  std::size_t waypoint_hits = 0;          //!< rays whose nearest earlier geometry was a waypoint sphere
};

//! Sets Waypoint::thickness_mm for every waypoint of the job. `up_axis_y` converts surface
//! vertices the way the reader converted the waypoints.
ThicknessStats assign_layer_thickness(PrintJob& job, const ThicknessOptions& options, bool up_axis_y);

}  // namespace maam
