#include "maam/plan/collision_count.hpp"

#include <algorithm>

#include "plan/worker_pool.hpp"

namespace maam {

TrajectoryCollisionCounter::TrajectoryCollisionCounter(
    std::vector<std::pair<const ValidityChecker*, const MotionValidator*>> checkers)
    : checkers_(std::move(checkers)) {
  if (checkers_.size() > 1) pool_ = std::make_unique<WorkerPool>(checkers_.size() - 1);
}

TrajectoryCollisionCounter::~TrajectoryCollisionCounter() = default;

void TrajectoryCollisionCounter::path(const TrajectoryPath& path) {
  const std::vector<TrajectoryPoint>& pts = path.points;
  if (pts.empty() || checkers_.empty()) return;
  // Per point: its pose and the sweep into it from the point before.
  std::vector<unsigned char> pose_free(pts.size()), edge_free(pts.size(), 1);
  const auto check = [&](std::size_t i) {
    const auto& [validity, motion] = checkers_[pool_ ? WorkerPool::worker() : 0];
    const CandidatePose pose{&pts[i].waypoint, pts[i].axes, path.tool};
    pose_free[i] = validity->is_valid(pose);
    if (i > 0) edge_free[i] = motion->check_motion({&pts[i - 1].waypoint, pts[i - 1].axes, path.tool}, pose);
  };
  if (pool_) pool_->run(pts.size(), check);
  else for (std::size_t i = 0; i < pts.size(); ++i) check(i);
  count_.poses += pts.size();
  count_.edges += pts.size() - 1;
  count_.colliding_poses += std::size_t(std::count(pose_free.begin(), pose_free.end(), 0));
  count_.colliding_edges += std::size_t(std::count(edge_free.begin(), edge_free.end(), 0));
}

}  // namespace maam
