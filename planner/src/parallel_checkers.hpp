// How both pipelines hand a fast checker to the planner: the checker itself, and one sibling per
// further core so that the planner checks a path's poses and sweeps in parallel batches.
#pragma once

#include <vector>

#include "maam/collision/collision_fast.hpp"
#include "maam/plan/planner.hpp"

namespace maam {

//! Fills `siblings` (empty) with `threads` - 1 siblings of `checker` and points `settings` at all
//! of them. `checker` and `siblings` must outlive the plan, and `siblings` must not grow after.
inline void attach_checkers(const FastCollisionChecker& checker, unsigned threads,
                            std::vector<FastCollisionChecker>& siblings, PlannerSettings& settings) {
  settings.validity = &checker;
  settings.motion = &checker;
  siblings.reserve(threads > 0 ? threads - 1 : 0);
  for (unsigned k = 1; k < threads; ++k) siblings.push_back(checker.sibling());
  for (const FastCollisionChecker& s : siblings) settings.parallel_checkers.push_back({&s, &s});
}

}  // namespace maam
