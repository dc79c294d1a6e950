// The fast checker: Embree decides most poses (a distance query that finds nothing within the
// head's bounding sphere proves freedom, a verified ray hit inside the head proves a collision)
// and FCL decides the rest exactly on the window of obstacles the distance query found.
// Material not yet printed is left out: each layer is its own Embree scene, instanced into the
// top scene once the print reaches it, and a filter drops the later part of the current layer.
// One checker per thread: sibling() gives another on the same scenes with its own counters.
#pragma once

#include <memory>

#include "maam/collision/collision.hpp"
#include "maam/collision/collision_model.hpp"

namespace maam {

class FastCollisionChecker : public ValidityChecker, public MotionValidator {
 public:
  explicit FastCollisionChecker(const CollisionModel& model);
  ~FastCollisionChecker() override;
  FastCollisionChecker(const FastCollisionChecker&) = delete;
  FastCollisionChecker& operator=(const FastCollisionChecker&) = delete;
  FastCollisionChecker(FastCollisionChecker&&) noexcept;

  //! A checker on this one's scenes with counters of its own, for another thread. Calls that run
  //! at once, on this checker and its siblings, must be for waypoints of one layer (the scenes
  //! hold the layers printed up to one).
  FastCollisionChecker sibling() const;
  //! Takes the layers the model gained since (CollisionModel::append_layer), for this checker and
  //! its siblings; runs beside no query.
  void add_layers();

  bool is_valid(const CandidatePose& pose) const override;
  double penetration_mm(const CandidatePose& pose,
                        double stop_above_mm = std::numeric_limits<double>::infinity()) const override;
  bool check_motion(const CandidatePose& from, const CandidatePose& to) const override;

  const CollisionStats& stats() const;

 private:
  struct Impl;
  explicit FastCollisionChecker(std::shared_ptr<Impl> impl);
  std::shared_ptr<Impl> impl_;
  mutable CollisionStats stats_;
};

}  // namespace maam
