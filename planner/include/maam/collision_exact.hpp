// The brute-force exact checker: every obstacle printed before the pose, exact tests, no early
// decisions. Slow and simple on purpose: the reference the fast checker is compared against.
#pragma once

#include "maam/collision.hpp"
#include "maam/collision_model.hpp"

namespace maam {

class ExactCollisionChecker : public ValidityChecker, public MotionValidator {
 public:
  explicit ExactCollisionChecker(const CollisionModel& model) : model_(model) {}

  bool is_valid(const CandidatePose& pose) const override;
  double penetration_mm(const CandidatePose& pose,
                        double stop_above_mm = std::numeric_limits<double>::infinity()) const override;
  bool check_motion(const CandidatePose& from, const CandidatePose& to) const override;

  //! The head (inflated for edge sub-steps when `swept`) at `q` against obstacles of order <= limit.
  bool pose_free(const AxisConfig& q, int tool, std::size_t order_limit, bool swept) const;

 private:
  const CollisionModel& model_;
};

}  // namespace maam
