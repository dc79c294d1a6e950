// Analytic parts that provoke collisions between the head and material printed before: the
// collision stage's fixtures. Waypoints carry analytic orientations; thickness is left to the reader.
#pragma once

#include "maam/sample_shapes.hpp"

namespace maam {

//! A flat square plate printed with a vertical nozzle, then a second layer on it whose
//! orientations lean `lean_deg` from vertical (past the reference head's 45 deg cone).
SampleModel make_leaning_plate(double side_mm = 6.0, double lean_deg = 60.0);

//! A wall (a line along y stacked in `wall_layers` layers), then a path beside it at `gap_mm`
//! whose nozzle leans `lean_deg` toward the wall.
SampleModel make_wall_and_leaning_path(int wall_layers = 16, double gap_mm = 3.0, double lean_deg = 35.0);

//! A strip stacked with each layer shifted outwards, the nozzle tilted `lean_deg` with the
//! overhang, then a last layer under the overhang's edge, on the platform, leaning back toward it.
SampleModel make_overhang(int layers = 12, double shift_mm = 0.3, double lean_deg = 30.0);

}  // namespace maam
