// A printed bead as the collision stage sees it: the points within `rounding_mm` of a rectangle,
// which gives the obround cross-section of an extruded bead of its width and thickness. A single
// capsule of the larger of the two would take a thin wide bead for a tall one and make the nozzle
// side collide with neighbours that lie below it.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>

#include <Eigen/Geometry>

#include "maam/geometry.hpp"
#include "maam/waypoint.hpp"

namespace maam {

struct Bead {
  //! Ends of the rectangle's mid-line: the bead centres (p - n T / 2) of its two waypoints, each
  //! pushed out along the line by the half span so that the joint with the next bead is covered
  //! (every point within the half span of a centre, in the rectangle's plane, is inside).
  Vec3 a_mm = Vec3::Zero();
  Vec3 b_mm = Vec3::Zero();
  //! Half of the rectangle's other side, perpendicular to b - a: across the path for a bead wider
  //! than thick, along the nozzle axis for one thicker than wide; zero for a round bead.
  Vec3 span_mm = Vec3::Zero();
  double rounding_mm = 0.0;               //!< half the smaller of width and thickness
  std::size_t order = 0;                  //!< id of the waypoint the bead ends at
  std::uint32_t layer = 0;
};

//! The bead printed from `from` to `to` (order and layer left for the caller).
Bead make_bead(const Waypoint& from, const Waypoint& to);

//! The same bead moved rigidly.
Bead placed(const Bead& bead, const Eigen::Isometry3d& transform);

//! Closest point of the bead's rectangle to p.
Vec3 closest_point_on_core(const Bead& bead, const Vec3& p);

//! Distance from p to the bead's surface [mm], negative inside.
double bead_distance(const Bead& bead, const Vec3& p);

//! The rectangle's corners: a - s, a + s, b + s, b - s.
std::array<Vec3, 4> core_corners(const Bead& bead);

//! Axis-aligned bounds of the whole bead.
void bead_bounds(const Bead& bead, Vec3& lower, Vec3& upper);

}  // namespace maam
