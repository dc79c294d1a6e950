// The brute-force exact checker: exact tests against every obstacle printed before the pose whose
// bounding box meets the placed head's (a uniform grid of boxes finds those, nothing else is
// skipped), no early decisions. Simple on purpose: the reference the fast checker is compared
// against, and the judge of written G-code. Not thread-safe (the grid query keeps scratch).
#pragma once

#include <cstdint>
#include <unordered_map>
#include <vector>

#include "maam/collision/collision.hpp"
#include "maam/collision/collision_model.hpp"

namespace maam {

class ExactCollisionChecker : public ValidityChecker, public MotionValidator {
 public:
  explicit ExactCollisionChecker(const CollisionModel& model);

  bool is_valid(const CandidatePose& pose) const override;
  double penetration_mm(const CandidatePose& pose,
                        double stop_above_mm = std::numeric_limits<double>::infinity()) const override;
  bool check_motion(const CandidatePose& from, const CandidatePose& to) const override;

  //! The carriage's parts at `q` against obstacles of order <= limit.
  bool pose_free(const AxisConfig& q, int tool, std::size_t order_limit) const;
  //! The parts inflated by the model's inflation level `level`.
  bool inflated_pose_free(const AxisConfig& q, int tool, std::size_t order_limit, std::size_t level) const;

 private:
  struct Obstacles {
    std::vector<const Bead*> beads;
    std::vector<const std::array<Vec3, 3>*> triangles;
  };
  //! Beads of order <= limit and platform triangles whose box meets the head's box at that
  //! placement.
  Obstacles near(const HeadShape& head, const Eigen::Isometry3d& head_to_part, std::size_t order_limit) const;

  //! Every part free at `q`.
  bool free_with(const std::vector<HeadShape>& parts, const AxisConfig& q, int tool, std::size_t order_limit) const;

  const CollisionModel& model_;
  double cell_mm_ = 4.0;
  std::unordered_map<std::uint64_t, std::vector<std::uint32_t>> cells_;  //!< bead indices, in print order
  std::vector<std::array<Vec3, 2>> boxes_;  //!< per bead: lower and upper corner
  std::vector<const std::array<Vec3, 3>*> platform_, frame_;
  std::vector<std::array<Vec3, 2>> platform_boxes_;  //!< per platform triangle: lower and upper corner
  mutable std::vector<std::uint32_t> seen_;  //!< per bead: the query that last took it
  mutable std::uint32_t query_ = 0;
};

}  // namespace maam
