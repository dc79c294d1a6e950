// Closed triangle meshes of round machine parts (print head, platform) built from parameters,
// so a profile's collision shapes can be regenerated instead of drawn by hand.
#pragma once

#include <string>
#include <vector>

#include "maam/io/mesh.hpp"

namespace maam {

//! A point of a revolved outline: distance from the z axis and height [mm].
struct ProfilePoint {
  double r_mm = 0.0;
  double z_mm = 0.0;
};

//! Surface of revolution about the z axis. `outline` runs from a point on the axis (r = 0) down
//! the outside of the part to another point on the axis; every point between has r > 0.
//! Vertices lie on the true surface (the polygon is inscribed), `segments` around the axis.
//! The result is closed (each edge shared by exactly two triangles) with outward normals
//! (counter-clockwise seen from outside). Throws std::invalid_argument on a bad outline.
TriangleMesh revolve_outline(const std::vector<ProfilePoint>& outline, int segments);

//! Print head in its carriage frame: a cone with its apex at the tip (0, 0, 0) opening upwards to
//! `radius_mm` at `cone_height_mm`, then a cylinder of that radius up to `top_z_mm`.
struct ConeCylinderHead {
  double radius_mm = 20.0;
  double cone_height_mm = 20.0;           //!< radius_mm / cone_height_mm = tan(half angle)
  double top_z_mm = 30.0;
  int segments = 96;
};
TriangleMesh make_head_mesh(const ConeCylinderHead& head);

//! One nozzle of a carriage: its shape, where its tip is in the carriage frame, and how far its
//! rings are turned about its axis (nozzles that touch must not share a vertex, or they are one
//! shell) [deg].
struct CarriageNozzle {
  ConeCylinderHead shape;
  Vec3 tip_mm = Vec3::Zero();
  double turn_deg = 0.0;
};
//! A carriage mesh: one closed shell per nozzle, in the carriage frame.
TriangleMesh make_carriage_mesh(const std::vector<CarriageNozzle>& nozzles);
//! The reference machine's carriage: the model nozzle at the origin and the support nozzle at
//! (40, 0, 0), each the default ConeCylinderHead.
TriangleMesh make_reference_carriage_mesh();

//! Round platform in the machine frame at the zero pose: a top disc of `top_radius_mm` with its
//! surface at `top_z_mm`, standing on a wider flange of `flange_radius_mm` whose top is at
//! `flange_top_z_mm` and bottom at `bottom_z_mm`.
struct SteppedPlatform {
  double top_radius_mm = 100.0;
  double top_z_mm = 40.0;
  double flange_radius_mm = 150.0;
  double flange_top_z_mm = 5.0;
  double bottom_z_mm = -4.0;
  int segments = 192;
};
TriangleMesh make_platform_mesh(const SteppedPlatform& platform);

//! One mesh file of the shipped machine profiles, named relative to machine_profiles/meshes.
struct ShippedMesh {
  std::string file;
  TriangleMesh mesh;
};

//! Every head and platform mesh the shipped profiles use, from their parameters: the reference
//! machine's pair (default parameters) and one pair per other shipped machine.
std::vector<ShippedMesh> shipped_machine_meshes();

}  // namespace maam
