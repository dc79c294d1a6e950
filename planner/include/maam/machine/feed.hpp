// Segment timing and the F word: what each firmware dialect does with F, in one place, so the
// writer and the re-reader use the same semantics.
#pragma once

#include "maam/machine/kinematics.hpp"
#include "maam/machine/machine_profile.hpp"

namespace maam {

//! Planned time of a move [s]: max(L / v_target, max_a |dq_a| / vmax_a). L is the tip path
//! length in the part frame [mm]; for travels pass the travel speed as `speed_mm_s`.
double segment_time_s(const AxisConfig& from, const AxisConfig& to, double tip_length_mm,
                      double speed_mm_s, const MachineProfile& profile);

//! The slowest axis alone: max_a |dq_a| / vmax_a [s].
double axis_limited_time_s(const AxisConfig& from, const AxisConfig& to, const MachineProfile& profile);

//! The F value (per minute, in the dialect's units) that makes a firmware of `profile.dialect`
//! take `time_s` for the move. `tip_length_mm` matters for the tcp dialect only.
double feed_word(const AxisConfig& from, const AxisConfig& to, double tip_length_mm, double time_s,
                 const MachineProfile& profile);

//! What the firmware does with a written F: the move's time [s], including its axis speed limits.
//! The inverse of feed_word. `min_rate_per_s`: a firmware floor on the feed, in the dialect's
//! distance units per second (Marlin's M205 S/T); the firmware runs slower feeds at it.
double firmware_time_s(const AxisConfig& from, const AxisConfig& to, double tip_length_mm,
                       double feed, const MachineProfile& profile, double min_rate_per_s = 0.0);

}  // namespace maam
