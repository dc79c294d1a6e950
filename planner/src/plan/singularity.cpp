#include "maam/plan/singularity.hpp"

namespace maam {

const char* to_string(SingularRunKind kind) {
  switch (kind) {
    case SingularRunKind::start: return "start";
    case SingularRunKind::end: return "end";
    case SingularRunKind::whole_toolpath: return "whole_toolpath";
    case SingularRunKind::minor_arc: return "minor_arc";
    case SingularRunKind::flip: return "flip";
  }
  return "unknown";
}

namespace {

struct AnchorSolutions {
  std::array<double, 2> canonical{};
  std::array<double, 2> other{};
};

AnchorSolutions anchor_solutions(const KinematicChain& chain, const Vec3& n, double hint_rad) {
  const OrientationSolutions s = chain.inverse_orientation(n, hint_rad);
  const int tilt = 1 - chain.singular_axis();
  AnchorSolutions a;
  if (s.count == 0) {
    // Unreachable anchors keep their orientation; the graph reports the waypoint later.
    return a;
  }
  const int pick = (s.count == 2 && s.rotary_rad[0][tilt] > 0.0 && s.rotary_rad[1][tilt] <= 0.0) ? 1 : 0;
  a.canonical = s.rotary_rad[pick];
  a.other = s.rotary_rad[s.count == 2 ? 1 - pick : pick];
  return a;
}

}  // namespace

std::array<double, 2> canonical_solution(const KinematicChain& chain, const Vec3& n, double hint_rad) {
  return anchor_solutions(chain, n, hint_rad).canonical;
}

std::vector<SingularRun> process_singular_runs(std::span<Vec3> orientations, const KinematicChain& chain,
                                               double singular_angle_rad, double machine_singular_rad) {
  std::vector<SingularRun> runs;
  const std::size_t n = orientations.size();
  const int sa = chain.singular_axis();
  const int tilt = 1 - sa;
  auto singular = [&](std::size_t i) { return chain.singular_angle(orientations[i]) <= singular_angle_rad; };

  for (std::size_t i = 0; i < n;) {
    if (!singular(i)) {
      ++i;
      continue;
    }
    std::size_t last = i;
    while (last + 1 < n && singular(last + 1)) ++last;
    runs.push_back({i, last, SingularRunKind::minor_arc});
    i = last + 1;
  }

  for (SingularRun& run : runs) {
    const bool at_start = run.first == 0;
    const bool at_end = run.last + 1 == n;
    if (at_start && at_end) {
      // No anchor: keep the singular axis where the machine is and tilt each orientation onto
      // the plane it sweeps there.
      run.kind = SingularRunKind::whole_toolpath;
      std::array<double, 2> r{};
      r[sa] = machine_singular_rad;
      r[tilt] = 0.0;
      const Vec3 n0 = chain.orientation(r);
      r[tilt] = kPi / 2.0;
      const Vec3 n90 = chain.orientation(r);
      for (std::size_t k = run.first; k <= run.last; ++k) {
        r[tilt] = std::atan2(orientations[k].dot(n90), orientations[k].dot(n0));
        orientations[k] = chain.orientation(r);
      }
    } else if (at_start) {
      run.kind = SingularRunKind::start;
      for (std::size_t k = run.first; k <= run.last; ++k) orientations[k] = orientations[run.last + 1];
    } else if (at_end) {
      run.kind = SingularRunKind::end;
      for (std::size_t k = run.first; k <= run.last; ++k) orientations[k] = orientations[run.first - 1];
    } else {
      const AnchorSolutions s = anchor_solutions(chain, orientations[run.first - 1], machine_singular_rad);
      const AnchorSolutions e = anchor_solutions(chain, orientations[run.last + 1], s.canonical[sa]);
      const double d_singular = wrap_angle(e.canonical[sa] - s.canonical[sa]);
      const double steps = double(run.last - run.first + 2);
      std::array<double, 2> r{};
      if (std::abs(d_singular) <= kPi / 2.0) {
        // Minor arc on the cone boundary: tilt locked at the singular angle, the singular axis
        // moving uniformly between the anchors' values.
        run.kind = SingularRunKind::minor_arc;
        const double locked = s.canonical[tilt] <= 0.0 ? -singular_angle_rad : singular_angle_rad;
        for (std::size_t k = run.first; k <= run.last; ++k) {
          const double t = double(k - run.first + 1) / steps;
          r[tilt] = locked;
          r[sa] = s.canonical[sa] + t * d_singular;
          orientations[k] = chain.orientation(r);
        }
      } else {
        // Through the pole to the end anchor's other solution: the singular axis then turns by
        // less than 90 deg over the run instead of more.
        run.kind = SingularRunKind::flip;
        const double d_flip = wrap_angle(e.other[sa] - s.canonical[sa]);
        for (std::size_t k = run.first; k <= run.last; ++k) {
          const double t = double(k - run.first + 1) / steps;
          r[tilt] = s.canonical[tilt] + t * (e.other[tilt] - s.canonical[tilt]);
          r[sa] = s.canonical[sa] + t * d_flip;
          orientations[k] = chain.orientation(r);
        }
      }
    }
  }
  return runs;
}

}  // namespace maam
