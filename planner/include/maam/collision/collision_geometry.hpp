// Geometry of the collision stage: the head as a convex polytope (qhull hull of the profile's head
// mesh, cut at the tip clearance) and the exact distance and intersection tests on it.
#pragma once

#include <array>
#include <vector>

#include "maam/geometry.hpp"
#include "maam/io/mesh.hpp"

namespace maam {

//! A closed convex polytope: vertices, outward triangles and one plane per triangle.
struct ConvexPolytope {
  std::vector<Vec3> vertices;
  std::vector<std::array<int, 3>> triangles;  //!< counter-clockwise seen from outside
  std::vector<Vec3> normals;              //!< unit outward normal per triangle
  std::vector<double> offsets;            //!< normal . x <= offset inside [mm]
  std::vector<std::array<int, 2>> edges;  //!< each hull edge once
  //! One triangle per distinct face plane (a flat cap is many triangles), the most downward first:
  //! the cut at the tip clearance separates most of the material near the nozzle.
  std::vector<int> planes;
};

//! Convex hull of points with qhull. Throws std::invalid_argument when the points span no volume.
ConvexPolytope convex_hull(const std::vector<Vec3>& points);

//! The head's collision shape in its own frame (tip at the origin, nozzle axis +z).
struct HeadShape {
  ConvexPolytope hull;                    //!< hull of the head mesh with z < clearance cut away
  Vec3 centre_mm = Vec3::Zero();          //!< centre of the bounding sphere (on or near the part's axis)
  double bounding_radius_mm = 0.0;        //!< every hull point lies within this of centre_mm
  Vec3 core_mm = Vec3::Zero();            //!< an interior point
  double inradius_mm = 0.0;               //!< the ball of this radius about core_mm lies inside
  double reach_mm = 0.0;                  //!< largest distance of a hull point from the tip
  //! The two tables below are made for the shapes make_head_shape builds (those swept), not for
  //! inflated ones; without them turn_grow_mm and turned_sphere take the whole reach.
  //! Per distinct face plane (hull.planes' order), the lines (n . v - o, |v|) of the hull's
  //! vertices v that make up the upper envelope of (n . v - o) + t |v| over t >= 0: see turn_grow_mm.
  std::vector<std::vector<Eigen::Vector2d>> turn_envelope;
  //! Spheres holding the shape when each point p moves by at most turn |p|, for a ladder of
  //! turns from 0 up (see turned_sphere): the points far from the tip move most, so the centre
  //! rises along the axis and the sphere reaches less of the material under the tip.
  struct TurnSphere {
    double turn_rad = 0.0;
    Vec3 centre_mm = Vec3::Zero();
    double radius_mm = 0.0;
  };
  std::vector<TurnSphere> turn_spheres;
};

//! A sphere holding the shape's points p each moved by at most tip_mm + turn_rad |p|.
struct Sphere {
  Vec3 centre_mm = Vec3::Zero();
  double radius_mm = 0.0;
};
Sphere turned_sphere(const HeadShape& shape, double tip_mm, double turn_rad);

//! How far face plane i (hull.planes' order) of the shape must move out to hold it when each of
//! its points p (tip frame) moves by at most `turn_rad` |p|: max over the vertices of their
//! plane distance plus that. Near the tip, where the material is, points move little.
double turn_grow_mm(const HeadShape& shape, std::size_t i, double turn_rad);

//! Builds the shape; `clearance_mm` of nozzle length above the tip may touch material.
//! Throws std::invalid_argument when the mesh is flat or lies wholly inside the clearance.
HeadShape make_head_shape(const TriangleMesh& head_mesh, double clearance_mm);
//! The same from the points of a head part in the tip frame, its own axis vertical through
//! `axis_xy` (the bounding sphere's centre and the core are sought on it).
HeadShape make_head_shape(const std::vector<Vec3>& points, double clearance_mm, const Eigen::Vector2d& axis_xy);

//! The shape scaled about its core by 1 + inflate / inradius: it contains every point within
//! `inflate_mm` of the original (for a convex body holding a ball of radius rho about the core,
//! P + B(e) lies inside core + (1 + e / rho)(P - core)).
HeadShape inflate_head_shape(const HeadShape& shape, double inflate_mm);

//! Closest point of triangle abc to p.
Vec3 closest_point_on_triangle(const Vec3& p, const Vec3& a, const Vec3& b, const Vec3& c);
//! Closest point of segment ab to p.
Vec3 closest_point_on_segment(const Vec3& p, const Vec3& a, const Vec3& b);

//! max_j(n_j . p - o_j) over the distinct face planes: the signed distance inside, a lower bound
//! on it outside (cheap: no face is searched).
double plane_distance(const ConvexPolytope& poly, const Vec3& p);
//! Signed distance from p to the polytope: negative inside (depth), exact both ways.
double signed_distance(const ConvexPolytope& poly, const Vec3& p);
//! Smallest signed distance from the segment ab to the polytope (the function is convex along
//! the segment; found by golden-section search to 1e-9 of the segment). `stop_below_mm`: return
//! early once a value below it is found; when one is given, a result above it may be a lower bound.
double segment_signed_distance(const ConvexPolytope& poly, const Vec3& a, const Vec3& b,
                               double stop_below_mm = -1e300);
//! Smallest value along the segment of max_j(n_j . x - o_j): the signed distance where the
//! segment is inside, a lower bound on it outside.
double segment_plane_bound(const ConvexPolytope& poly, const Vec3& a, const Vec3& b);
//! True when triangle abc and the polytope share a point.
bool triangle_intersects(const ConvexPolytope& poly, const Vec3& a, const Vec3& b, const Vec3& c);

}  // namespace maam
