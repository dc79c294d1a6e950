// How many of a trajectory's printed poses and sweeps collide: the comparison strategy is
// planned without collision checking, and this says what that costs, against the same checkers
// the plan was checked with.
#pragma once

#include <cstddef>
#include <memory>
#include <utility>
#include <vector>

#include "maam/collision/collision.hpp"
#include "maam/trajectory.hpp"

namespace maam {

struct CollisionCount {
  std::size_t poses = 0;                  //!< trajectory points checked
  std::size_t colliding_poses = 0;
  std::size_t edges = 0;                  //!< printed segments checked as sweeps
  std::size_t colliding_edges = 0;
};

class WorkerPool;

//! Fed paths in print order (each within one layer). Each checker pair is called from a thread of
//! its own, a path's checks spread over them; the counts do not depend on how many there are.
class TrajectoryCollisionCounter {
 public:
  explicit TrajectoryCollisionCounter(
      std::vector<std::pair<const ValidityChecker*, const MotionValidator*>> checkers);
  ~TrajectoryCollisionCounter();
  TrajectoryCollisionCounter(const TrajectoryCollisionCounter&) = delete;
  TrajectoryCollisionCounter& operator=(const TrajectoryCollisionCounter&) = delete;

  void path(const TrajectoryPath& path);
  const CollisionCount& count() const { return count_; }

 private:
  std::vector<std::pair<const ValidityChecker*, const MotionValidator*>> checkers_;
  std::unique_ptr<WorkerPool> pool_;
  CollisionCount count_;
};

}  // namespace maam
