#include "maam/plan/smoothing.hpp"

#include <vector>

namespace maam {

void smooth_orientations(std::span<Vec3> orientations, const SmoothingSettings& settings) {
  const std::size_t n = orientations.size();
  if (n < 3 || settings.iterations <= 0 || settings.weight <= 0.0) return;
  std::vector<Vec3> next(orientations.begin(), orientations.end());
  for (int it = 0; it < settings.iterations; ++it) {
    // Jacobi update: every interior vector moves toward its neighbours' mean of the same sweep.
    for (std::size_t i = 1; i + 1 < n; ++i) {
      const Vec3 mean = 0.5 * (orientations[i - 1] + orientations[i + 1]);
      const Vec3 v = (1.0 - settings.weight) * orientations[i] + settings.weight * mean;
      const double norm = v.norm();
      next[i] = norm > 1e-12 ? Vec3(v / norm) : orientations[i];
    }
    for (std::size_t i = 1; i + 1 < n; ++i) orientations[i] = next[i];
  }
}

}  // namespace maam
