// Analytic curved-layer parts with known surfaces and normals: the bundled sample and test fixtures.
#pragma once

#include <filesystem>
#include <vector>

#include "maam/mesh.hpp"
#include "maam/waypoint.hpp"

namespace maam {

//! Layer k is the surface z = base + k t + k bump (1 - rho^2/R^2) over the disc rho <= R: flat at
//! k = 0, increasingly domed above, so the nozzle is vertical at the centre (singular) and tilts
//! outwards. Toolpaths are zigzag rasters, along x on even layers and along y on odd ones.
struct DomeOptions {
  double radius_mm = 15.0;                //!< R
  int layers = 8;
  double base_z_mm = 0.2;                 //!< height of the flat first layer
  double layer_step_mm = 0.4;             //!< t
  double bump_mm = 0.4;                   //!< extra height per layer at the centre
  double line_spacing_mm = 0.7;
  double waypoint_spacing_mm = 0.5;
};

struct SampleModel {
  PrintJob job;                           //!< waypoints with analytic normals; thickness unset
  std::vector<TriangleMesh> surfaces;     //!< per layer, the surface its waypoints lie on
};

SampleModel make_dome(const DomeOptions& options);

//! The analytic thickness of the dome at a point of layer k >= 1 along -n is not closed form; this
//! is the surface height of layer k at (x, y), for tests.
double dome_height(const DomeOptions& options, int layer, double x, double y);

//! Writes <folder>/waypoint/<name>.txt and <folder>/layer/<name>.obj in the reference format.
void write_reference_model(const SampleModel& model, const std::filesystem::path& folder);

}  // namespace maam
