#include "maam/collision_exact.hpp"

#include <algorithm>

namespace maam {
namespace {

struct Obstacles {
  std::vector<const Bead*> beads;
  std::vector<const std::array<Vec3, 3>*> triangles;
};

Obstacles everything_before(const CollisionModel& model, std::size_t order_limit) {
  Obstacles o;
  const auto& beads = model.beads();
  const auto end = std::upper_bound(beads.begin(), beads.end(), order_limit,
                                    [](std::size_t limit, const Bead& b) { return limit < b.order; });
  o.beads.reserve(std::size_t(end - beads.begin()));
  for (auto it = beads.begin(); it != end; ++it) o.beads.push_back(&*it);
  for (const auto& t : model.platform()) o.triangles.push_back(&t);
  return o;
}

}  // namespace

bool ExactCollisionChecker::pose_free(const AxisConfig& q, int tool, std::size_t order_limit, bool swept) const {
  const Obstacles o = everything_before(model_, order_limit);
  return !head_collides(swept ? model_.swept_head() : model_.head(), model_.head_to_part(q, tool), o.beads, o.triangles);
}

bool ExactCollisionChecker::is_valid(const CandidatePose& pose) const {
  return pose_free(pose.axes, pose.tool, pose.waypoint->id, false);
}

double ExactCollisionChecker::penetration_mm(const CandidatePose& pose, double stop_above_mm) const {
  const Obstacles o = everything_before(model_, pose.waypoint->id);
  return head_penetration_mm(model_.head(), model_.head_to_part(pose.axes, pose.tool), o.beads, o.triangles,
                             stop_above_mm);
}

bool ExactCollisionChecker::check_motion(const CandidatePose& from, const CandidatePose& to) const {
  const std::size_t limit = std::max(from.waypoint->id, to.waypoint->id);
  return model_.sweep_free(from.axes, to.axes, to.tool, nullptr,
                           [&](const AxisConfig& q) { return pose_free(q, to.tool, limit, true); });
}

}  // namespace maam
