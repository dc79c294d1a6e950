// Laplacian smoothing of nozzle orientations inside one toolpath (ALGORITHM.md step 1).
#pragma once

#include <span>

#include "maam/geometry.hpp"

namespace maam {

struct SmoothingSettings {
  double weight = 0.5;                    //!< share of the neighbours' mean taken per iteration, [0, 1]
  int iterations = 3;
};

//! Smooths unit vectors in place; the first and last stay fixed. Never call it across a break.
void smooth_orientations(std::span<Vec3> orientations, const SmoothingSettings& settings);

}  // namespace maam
