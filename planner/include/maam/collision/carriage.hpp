// The print head as the whole carriage. The profile's head mesh, in the carriage frame, holds
// every nozzle as a closed shell of its own whose lowest point is its tool's tip, and any further
// shells the carriage carries. Each shell is one convex part (its hull): a pose is free when every
// part is, so the nozzle that is not printing is checked against the part and the platform as the
// printing one is. A tool's idle lift raises its nozzle's part while another tool prints.
#pragma once

#include <vector>

#include "maam/collision/collision_geometry.hpp"
#include "maam/io/mesh.hpp"
#include "maam/machine/machine_profile.hpp"

namespace maam {

//! The mesh's shells: triangles joined through shared vertices, where vertices at one place count
//! as one (a mesh saved without shared vertices still falls into its solids). The points of each.
std::vector<std::vector<Vec3>> mesh_shells(const TriangleMesh& mesh);

//! The carriage's convex parts while `tool` prints, in that tool's tip frame (tip at the origin,
//! nozzle axis +z). parts[0] is the tool's own nozzle, cut at the tip clearance; the others are
//! whole, the idle nozzles raised by their tools' idle lift.
struct CarriageParts {
  std::vector<HeadShape> parts;
};

//! Per tool of the profile (in its order). InputError names the head mesh and the tool when a
//! tool has no nozzle shell at its tip, two tools share one, or a shell is flat.
std::vector<CarriageParts> carriage_parts(const MachineProfile& profile, const TriangleMesh& head_mesh);

}  // namespace maam
