// The fast checker: Embree decides most poses (a distance query that finds nothing within the
// head's bounding sphere proves freedom, a verified ray hit inside the head proves a collision)
// and FCL decides the rest exactly on the window of obstacles the distance query found.
// Material not yet printed is left out: each layer is its own Embree scene, instanced into the
// top scene once the print reaches it, and a filter drops the later part of the current layer.
// Not thread-safe: one checker per planning thread (it keeps the current layer and counters).
#pragma once

#include <memory>

#include "maam/collision.hpp"
#include "maam/collision_model.hpp"

namespace maam {

class FastCollisionChecker : public ValidityChecker, public MotionValidator {
 public:
  explicit FastCollisionChecker(const CollisionModel& model);
  ~FastCollisionChecker() override;
  FastCollisionChecker(const FastCollisionChecker&) = delete;
  FastCollisionChecker& operator=(const FastCollisionChecker&) = delete;

  bool is_valid(const CandidatePose& pose) const override;
  double penetration_mm(const CandidatePose& pose,
                        double stop_above_mm = std::numeric_limits<double>::infinity()) const override;
  bool check_motion(const CandidatePose& from, const CandidatePose& to) const override;

  bool pose_free(const AxisConfig& q, int tool, std::size_t order_limit, bool swept) const;
  const CollisionStats& stats() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace maam
