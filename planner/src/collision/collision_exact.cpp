#include "maam/collision/collision_exact.hpp"

#include <algorithm>
#include <cmath>

namespace maam {
namespace {

std::array<std::int64_t, 3> cell_of(const Vec3& p, double cell) {
  return {std::int64_t(std::floor(p.x() / cell)), std::int64_t(std::floor(p.y() / cell)),
          std::int64_t(std::floor(p.z() / cell))};
}

std::uint64_t key(std::int64_t x, std::int64_t y, std::int64_t z) {
  // 21 bits per axis: +-4 km at 4 mm cells.
  auto bits = [](std::int64_t v) { return std::uint64_t(v + (1 << 20)) & 0x1FFFFFu; };
  return bits(x) | bits(y) << 21 | bits(z) << 42;
}

}  // namespace

ExactCollisionChecker::ExactCollisionChecker(const CollisionModel& model) : model_(model) {
  const auto& beads = model.beads();
  boxes_.resize(beads.size());
  for (std::size_t i = 0; i < beads.size(); ++i) {
    auto& [lo, hi] = boxes_[i];
    bead_bounds(beads[i], lo, hi);
    const auto a = cell_of(lo, cell_mm_), b = cell_of(hi, cell_mm_);
    for (std::int64_t x = a[0]; x <= b[0]; ++x)
      for (std::int64_t y = a[1]; y <= b[1]; ++y)
        for (std::int64_t z = a[2]; z <= b[2]; ++z) cells_[key(x, y, z)].push_back(std::uint32_t(i));
  }
  seen_.assign(beads.size(), 0);
  for (const auto& t : model.platform()) {
    platform_.push_back(&t);
    platform_boxes_.push_back({t[0].cwiseMin(t[1]).cwiseMin(t[2]), t[0].cwiseMax(t[1]).cwiseMax(t[2])});
  }
  for (const auto& t : model.frame_parts()) frame_.push_back(&t);
}

ExactCollisionChecker::Obstacles ExactCollisionChecker::near(const HeadShape& head,
                                                             const Eigen::Isometry3d& head_to_part,
                                                             std::size_t order_limit) const {
  Obstacles o;
  Vec3 lo = head_to_part * head.hull.vertices.front(), hi = lo;
  for (const Vec3& v : head.hull.vertices) {
    const Vec3 p = head_to_part * v;
    lo = lo.cwiseMin(p), hi = hi.cwiseMax(p);
  }
  for (std::size_t i = 0; i < platform_.size(); ++i) {
    const auto& [tlo, thi] = platform_boxes_[i];
    if ((tlo.array() <= hi.array()).all() && (thi.array() >= lo.array()).all()) o.triangles.push_back(platform_[i]);
  }
  if (++query_ == 0) std::fill(seen_.begin(), seen_.end(), 0), query_ = 1;
  const auto& beads = model_.beads();
  const auto a = cell_of(lo, cell_mm_), b = cell_of(hi, cell_mm_);
  for (std::int64_t x = a[0]; x <= b[0]; ++x)
    for (std::int64_t y = a[1]; y <= b[1]; ++y)
      for (std::int64_t z = a[2]; z <= b[2]; ++z) {
        const auto it = cells_.find(key(x, y, z));
        if (it == cells_.end()) continue;
        for (const std::uint32_t i : it->second) {
          if (beads[i].order > order_limit) break;  // the rest of the cell is printed later
          if (seen_[i] == query_) continue;
          seen_[i] = query_;
          const auto& [blo, bhi] = boxes_[i];
          if ((blo.array() <= hi.array()).all() && (bhi.array() >= lo.array()).all()) o.beads.push_back(&beads[i]);
        }
      }
  return o;
}

bool ExactCollisionChecker::pose_free(const AxisConfig& q, int tool, std::size_t order_limit) const {
  return free_with(model_.head_parts(tool), q, tool, order_limit);
}

bool ExactCollisionChecker::inflated_pose_free(const AxisConfig& q, int tool, std::size_t order_limit,
                                               std::size_t level) const {
  return free_with(model_.inflated_parts(tool, level), q, tool, order_limit);
}

bool ExactCollisionChecker::free_with(const std::vector<HeadShape>& parts, const AxisConfig& q, int tool,
                                      std::size_t order_limit) const {
  const Eigen::Isometry3d to_part = model_.head_to_part(q, tool), to_machine = model_.head_to_machine(q, tool);
  for (const HeadShape& head : parts) {
    const Obstacles o = near(head, to_part, order_limit);
    if (head_collides(head, to_part, o.beads, o.triangles) || head_collides(head, to_machine, {}, frame_)) return false;
  }
  return true;
}

bool ExactCollisionChecker::is_valid(const CandidatePose& pose) const {
  return pose_free(pose.axes, pose.tool, pose.waypoint->id);
}

double ExactCollisionChecker::penetration_mm(const CandidatePose& pose, double stop_above_mm) const {
  const Eigen::Isometry3d to_part = model_.head_to_part(pose.axes, pose.tool);
  const Eigen::Isometry3d to_machine = model_.head_to_machine(pose.axes, pose.tool);
  double depth = 0.0;
  for (const HeadShape& head : model_.head_parts(pose.tool)) {
    const Obstacles o = near(head, to_part, pose.waypoint->id);
    depth = std::max(depth, head_penetration_mm(head, to_part, o.beads, o.triangles, stop_above_mm));
    if (depth > stop_above_mm) return depth;
    depth = std::max(depth, head_penetration_mm(head, to_machine, {}, frame_, stop_above_mm));
    if (depth > stop_above_mm) return depth;
  }
  return depth;
}

bool ExactCollisionChecker::check_motion(const CandidatePose& from, const CandidatePose& to) const {
  const std::size_t limit = std::max(from.waypoint->id, to.waypoint->id);
  return model_.sweep_free(from.axes, to.axes, to.tool, nullptr, [&](const AxisConfig& q, std::size_t level) {
    return inflated_pose_free(q, to.tool, limit, level);
  });
}

}  // namespace maam
