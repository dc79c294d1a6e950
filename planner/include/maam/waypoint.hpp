// Waypoints, toolpaths, layers and the whole print job, in the part frame.
#pragma once

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "maam/geometry.hpp"

namespace maam {

struct Waypoint {
  Vec3 position_mm = Vec3::Zero();        //!< tip position [mm], part frame
  Vec3 orientation = Vec3::UnitZ();       //!< unit nozzle axis, from the tip up into the head
  double thickness_mm = 0.0;              //!< layer thickness under the bead [mm]
  double width_mm = 0.7;                  //!< bead width [mm]
  std::size_t id = 0;                     //!< index in print order over the whole job
  std::uint32_t source_line = 0;          //!< 1-based line in its source file, 0 when generated
};

//! Consecutive waypoints printed without a break.
struct Toolpath {
  std::vector<Waypoint> waypoints;
};

struct Layer {
  std::string name;                       //!< file stem, e.g. "12" or "100S"
  std::filesystem::path source;           //!< file it was read from (empty when generated)
  bool support = false;                   //!< support layer, printed with the profile's support tool
  std::vector<Toolpath> toolpaths;
};

//! A waypoint that was read but cannot be printed, and why. Nothing is dropped without one.
struct SkippedWaypoint {
  std::string file;
  std::uint32_t line = 0;
  std::size_t id = 0;                     //!< print-order id when it had one, else 0
  std::string reason;
  std::optional<Vec3> position_mm;        //!< part frame, when the line gave a usable one
};

struct PrintJob {
  std::vector<Layer> layers;              //!< in print order
  std::vector<SkippedWaypoint> skipped;   //!< waypoints read but not kept, with reasons
  std::size_t waypoints_read = 0;         //!< every waypoint line seen, kept or not
  std::size_t duplicates_merged = 0;      //!< repeated waypoints (zero-length segments) merged
  std::size_t layers_flipped = 0;         //!< layers whose normals were flipped (>20% pointing down)
  std::vector<std::string> files_not_read;  //!< .txt files beside the layers not named as layers, sorted

  std::size_t waypoint_count() const {
    std::size_t n = 0;
    for (const auto& layer : layers)
      for (const auto& path : layer.toolpaths) n += path.waypoints.size();
    return n;
  }
};

}  // namespace maam
