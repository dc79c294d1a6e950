// The HTML plan report: one self-contained page (inline SVG and CSS, no script, no network) with
// the report's summary and figures. Every number on it is read from the report JSON object, and
// the figures draw the same re-read segments the report's counts were taken from.
#pragma once

#include <cstddef>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "maam/gcode/gcode_executor.hpp"
#include "maam/machine/machine_profile.hpp"
#include "maam/trajectory.hpp"

namespace maam {

//! Where a planned segment ends and the place the report names its waypoint by: the waypoint id
//! (waypoint folder) or the input line (tool-vector G-code).
struct PlacedEnd {
  Vec3 tip_mm = Vec3::Zero();             //!< part frame
  std::size_t place = 0;
};

inline constexpr std::size_t kNoPlace = std::size_t(-1);

//! The ends of a trajectory's segments in print order (each point after a path's first), by id.
std::vector<PlacedEnd> trajectory_ends(const MachineTrajectory& trajectory);

//! Per segment the place of the planned end it reaches: walking both in order, the next end
//! within `match_radius_mm` of the segment's end; kNoPlace where none is near.
std::vector<std::size_t> segment_places(const std::vector<ExecutedSegment>& segments, const std::vector<PlacedEnd>& ends,
                                        double match_radius_mm = 0.01);

//! One strategy's written G-code as the firmware runs it.
struct PrintTrace {
  std::vector<ExecutedSegment> segments;  //!< the re-reader's extruding segments (keep_segments)
  std::vector<PlacedEnd> ends;            //!< the planned ends, for the report's places; may be empty
};

struct PlanPageInput {
  //! The report as written: its numbers, and the lists the figures mark (singular runs, breaks,
  //! variants, unavoidable collisions, waypoints not printed).
  const nlohmann::ordered_json* report = nullptr;
  const MachineProfile* profile = nullptr;
  PrintTrace planned;                     //!< the singularity-aware strategy
  std::optional<PrintTrace> baseline;     //!< the comparison strategy, when it was planned
};

std::string plan_page_html(const PlanPageInput& input);

}  // namespace maam
