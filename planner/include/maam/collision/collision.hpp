// The collision stage's interfaces (ALGORITHM.md step 3), kept apart from any implementation as
// OMPL keeps StateValidityChecker and MotionValidator apart from its planners.
#pragma once

#include <cstddef>
#include <limits>

#include "maam/machine/kinematics.hpp"
#include "maam/waypoint.hpp"

namespace maam {

//! A candidate machine pose for printing one waypoint.
struct CandidatePose {
  const Waypoint* waypoint = nullptr;     //!< position and print order (what is printed before it)
  AxisConfig axes;
  int tool = 0;
};

//! Decides whether the head in one pose is free of the platform and the material printed before.
class ValidityChecker {
 public:
  virtual ~ValidityChecker() = default;
  virtual bool is_valid(const CandidatePose& pose) const = 0;
  //! How deep the head goes into the obstacles in this pose [mm]; 0 when free. Ranks the
  //! variants of a waypoint that has no free one. Once the depth is known to exceed
  //! `stop_above_mm` the search may stop: the result is then some value above it (a ranking
  //! bound), exact otherwise.
  virtual double penetration_mm(const CandidatePose& pose,
                                double stop_above_mm = std::numeric_limits<double>::infinity()) const = 0;
};

//! Decides whether the head's sweep between two poses is free.
class MotionValidator {
 public:
  virtual ~MotionValidator() = default;
  virtual bool check_motion(const CandidatePose& from, const CandidatePose& to) const = 0;
};

}  // namespace maam
