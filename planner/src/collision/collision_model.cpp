#include "maam/collision/collision_model.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "maam/collision/carriage.hpp"
#include "maam/error.hpp"

namespace maam {

CollisionStats& CollisionStats::operator+=(const CollisionStats& o) {
  pose_checks += o.pose_checks;
  edge_checks += o.edge_checks;
  rays_cast += o.rays_cast;
  point_queries += o.point_queries;
  decided_free_early += o.decided_free_early;
  decided_colliding_early += o.decided_colliding_early;
  edges_free_early += o.edges_free_early;
  decided_free_by_planes += o.decided_free_by_planes;
  decided_by_platform += o.decided_by_platform;
  decided_colliding_by_planes += o.decided_colliding_by_planes;
  passed_to_fcl += o.passed_to_fcl;
  confirmed_colliding_by_fcl += o.confirmed_colliding_by_fcl;
  beads_tested += o.beads_tested;
  return *this;
}

CollisionModel::CollisionModel(const MachineProfile& profile, const TriangleMesh& head_mesh,
                               const TriangleMesh& platform_mesh, const PrintJob& job,
                               const CollisionSettings& settings)
    : profile_(profile), chain_(profile.chain()), settings_(settings) {
  if (!(settings.sweep_inflation_mm > 0.0)) throw std::invalid_argument("collision: sweep inflation must be > 0");
  if (!(settings.min_sweep_inflation_mm > 0.0 && settings.min_sweep_inflation_mm <= settings.sweep_inflation_mm))
    throw std::invalid_argument("collision: the minimum sweep inflation must be in (0, sweep inflation]");
  for (double e = settings.sweep_inflation_mm;; e *= 0.5) {
    levels_.push_back(e);
    if (e * 0.5 < settings.min_sweep_inflation_mm * (1.0 - 1e-9)) break;
  }
  for (CarriageParts& carriage : carriage_parts(profile, head_mesh)) {
    ToolHead& t = tools_.emplace_back();
    t.parts = std::move(carriage.parts);
    if (!settings.whole_carriage) t.parts.resize(1);
    for (const double e : levels_) {
      auto& level = t.inflated.emplace_back();
      for (const HeadShape& part : t.parts) level.push_back(inflate_head_shape(part, e));
    }
    for (const HeadShape& part : t.inflated.front())
      for (const Vec3& v : part.hull.vertices) t.reach_mm = std::max(t.reach_mm, v.norm());
  }
  // A head point reaches the part frame through the head-side rotations (the last listed first),
  // the linear axes, then the table-side ones (the first listed, nearest the base, first).
  std::size_t placed = 0;
  for (std::size_t a = 2; a-- > 0;)
    if (profile.rotary[a].side == AxisSide::head) inner_first_[placed++] = a;
  for (std::size_t a = 0; a < 2; ++a)
    if (profile.rotary[a].side == AxisSide::table) inner_first_[placed++] = a;
  for (std::size_t a = 0; a < 2; ++a) linear_inside_[a] = profile.rotary[a].side == AxisSide::table;

  std::size_t bead_count = 0;  // reserved: a growing array would copy itself and hold both
  for (const Layer& layer : job.layers)
    for (const Toolpath& path : layer.toolpaths) bead_count += path.waypoints.empty() ? 0 : path.waypoints.size() - 1;
  beads_.reserve(bead_count);
  for (const Layer& layer : job.layers) add_layer(layer);
  // Ids run in print order, so this is nearly always sorted already; sorting would take a buffer
  // as large as the beads.
  const auto by_order = [](const Bead& a, const Bead& b) { return a.order < b.order; };
  if (!std::is_sorted(beads_.begin(), beads_.end(), by_order)) std::stable_sort(beads_.begin(), beads_.end(), by_order);

  add_table_mesh(platform_mesh);
}

CollisionModel::CollisionModel(const MachineProfile& profile, const CollisionMeshes& meshes, const PrintJob& job,
                               const CollisionSettings& settings)
    : CollisionModel(profile, meshes.head, meshes.platform, job, settings) {
  for (const TriangleMesh& part : meshes.table_parts) add_table_mesh(part);
  for (const TriangleMesh& part : meshes.frame_parts)
    for (const auto& t : part.triangles) {
      std::array<Vec3, 3> tri;
      for (std::size_t k = 0; k < 3; ++k) tri[k] = part.vertices[t[k]].cast<double>();
      frame_.push_back(tri);
    }
}

void CollisionModel::add_layer(const Layer& layer) {
  const std::uint32_t l = std::uint32_t(layer_first_id_.size());
  std::size_t first = layer_first_id_.empty() ? 0 : layer_first_id_.back();
  bool found = false;
  for (const Toolpath& path : layer.toolpaths) {
    for (std::size_t i = 0; i < path.waypoints.size(); ++i) {
      const Waypoint& w = path.waypoints[i];
      if (!found) first = w.id, found = true;
      if (i == 0) continue;
      Bead bead = make_bead(path.waypoints[i - 1], w);
      bead.order = w.id;
      bead.layer = l;
      beads_.push_back(bead);
    }
  }
  layer_first_id_.push_back(first);
}

void CollisionModel::append_layer(const Layer& layer) {
  const std::size_t before = beads_.size();
  const std::size_t last_order = beads_.empty() ? 0 : beads_.back().order;
  add_layer(layer);
  for (std::size_t k = before; k < beads_.size(); ++k)
    if (beads_[k].order < last_order || (k > before && beads_[k].order < beads_[k - 1].order))
      throw std::invalid_argument("collision: an appended layer's waypoint ids must run on in print order");
}

void CollisionModel::add_table_mesh(const TriangleMesh& mesh) {
  // The platform and what is clamped to it ride on the table with the part: fixed in the part frame.
  platform_.reserve(platform_.size() + mesh.triangles.size());
  for (const auto& t : mesh.triangles) {
    std::array<Vec3, 3> tri;
    for (std::size_t k = 0; k < 3; ++k) tri[k] = mesh.vertices[t[k]].cast<double>() - profile_.part_origin_mm;
    platform_.push_back(tri);
  }
}

std::uint32_t CollisionModel::layer_of(std::size_t id) const {
  const auto it = std::upper_bound(layer_first_id_.begin(), layer_first_id_.end(), id);
  return it == layer_first_id_.begin() ? 0u : std::uint32_t(it - layer_first_id_.begin() - 1);
}

Eigen::Isometry3d CollisionModel::head_to_part(const AxisConfig& q, int tool) const {
  return chain_.part_to_machine(q.rotary_rad).inverse(Eigen::Isometry) * head_to_machine(q, tool);
}

Eigen::Isometry3d CollisionModel::head_to_machine(const AxisConfig& q, int tool) const {
  Eigen::Isometry3d tip = Eigen::Isometry3d::Identity();
  tip.translate(profile_.tools[std::size_t(tool)].offset_mm);
  return chain_.head_to_machine(q) * tip;
}

std::optional<std::size_t> CollisionModel::level_for(double inflation_mm) const {
  if (inflation_mm > levels_.front()) return std::nullopt;
  std::size_t k = 0;
  while (k + 1 < levels_.size() && levels_[k + 1] >= inflation_mm) ++k;
  return k;
}

AxisConfig CollisionModel::unwrap_to(const AxisConfig& from, const AxisConfig& to) const {
  AxisConfig out = to;
  out.rotary_rad = unwrap_rotary(to.rotary_rad, from.rotary_rad, {profile_.rotary[0].continuous, profile_.rotary[1].continuous});
  return out;
}

namespace {

AxisConfig midpoint(const AxisConfig& a, const AxisConfig& b) {
  AxisConfig mid;
  mid.linear_mm = 0.5 * (a.linear_mm + b.linear_mm);
  for (std::size_t j = 0; j < 2; ++j) mid.rotary_rad[j] = 0.5 * (a.rotary_rad[j] + b.rotary_rad[j]);
  return mid;
}

}  // namespace

double CollisionModel::reach_mm(int tool, std::optional<std::size_t> part) const {
  const ToolHead& t = tools_[std::size_t(tool)];
  return part ? t.inflated.front()[*part].reach_mm : t.reach_mm;
}

CollisionModel::SweepEnd CollisionModel::sweep_end(const AxisConfig& q, int tool, double reach_mm) const {
  SweepEnd e;
  e.q = q;
  e.reach_mm = reach_mm;
  const Vec3 tip = profile_.tools[std::size_t(tool)].offset_mm;  // carriage frame
  const Eigen::Isometry3d to_machine = chain_.head_to_machine(q);
  const Vec3 machine = to_machine * tip;
  e.tip_machine_mm = machine;
  e.tip_part_mm = chain_.part_to_machine(q.rotary_rad).inverse(Eigen::Isometry) * machine;
  const auto& axes = profile_.rotary;
  for (std::size_t j = 0; j < 2; ++j) {
    // Axis j turns about its zero-pose line in the frame reached after the rotations (and, for a
    // table axis, the linear move) that act on a head point before it.
    Vec3 y;
    if (axes[j].side == AxisSide::head) {
      y = tip;
      if (j == 0 && axes[1].side == AxisSide::head) y = rotation_about(axes[1], q.rotary_rad[1]) * y;
    } else {
      y = machine;  // the table axis nearest the base turns the machine frame itself
      if (j == 1 && axes[0].side == AxisSide::table) y = rotation_about(axes[0], -q.rotary_rad[0]) * y;
    }
    const Vec3 r = y - axes[j].pivot_mm;
    e.axis_distance_mm[j] = (r - r.dot(axes[j].direction) * axes[j].direction).norm();
  }
  return e;
}

CollisionModel::MotionBound CollisionModel::bound_between(const SweepEnd& a, const SweepEnd& b) const {
  // The head moves rigidly: a head point p (head frame, tip at the origin) is at tip(t) + R(t) p.
  // R turns by at most the summed rotary turns between any two poses of the move, so R(t) p stays
  // within turns * |p| / 2 of R(mid) p. The tip runs from one end's tip to the other's, off the
  // chord by at most a/8, a bounding its acceleration (f(0) = f(1) = 0 gives |f| <= max|f''| / 8):
  // it stays within chord / 2 + a / 4 of its place at mid. The acceleration comes through the
  // chain, axis by axis from the tip out: a rotation at rate w about a line at distance r adds
  // w^2 r + 2 w v to a point moving at speed v, and w r to its speed; the linear move adds only
  // speed. r is the larger end's distance plus half the speed the point has in that axis' frame.
  // Parts fixed in the machine frame see the head move by the head-side axes and the linear move
  // alone (far more than the part does when the table turns): the bound covers that motion too.
  const double dl = (b.q.linear_mm - a.q.linear_mm).norm();
  double speed = 0.0, accel = 0.0, turns = 0.0;
  double head_accel = 0.0, head_turns = 0.0;  // the head-side axes alone
  bool linear_added = false;
  for (const std::size_t j : inner_first_) {
    if (linear_inside_[j] && !linear_added) head_accel = accel, head_turns = turns, speed += dl, linear_added = true;
    const double w = std::abs(b.q.rotary_rad[j] - a.q.rotary_rad[j]);
    const double lever = std::max(a.axis_distance_mm[j], b.axis_distance_mm[j]) + 0.5 * speed;
    accel += w * w * lever + 2.0 * w * speed;
    speed += w * lever;
    turns += w;
  }
  if (!linear_added) head_accel = accel, head_turns = turns;
  MotionBound bound;
  bound.tip_mm = (b.tip_part_mm - a.tip_part_mm).norm() + 0.5 * accel;
  bound.turns_rad = turns;
  bound.mm = bound.tip_mm + turns * a.reach_mm;
  if (!frame_.empty())
    bound.mm = std::max(bound.mm, (b.tip_machine_mm - a.tip_machine_mm).norm() + 0.5 * head_accel + head_turns * a.reach_mm);
  return bound;
}

double CollisionModel::motion_bound_mm(const AxisConfig& from, const AxisConfig& to_in, int tool,
                                       std::optional<std::size_t> part) const {
  const double reach = reach_mm(tool, part);
  return bound_between(sweep_end(from, tool, reach), sweep_end(unwrap_to(from, to_in), tool, reach)).mm;
}

bool CollisionModel::sweep_free(const AxisConfig& from, const AxisConfig& to_in, int tool,
                                const IntervalTest& interval_test, const LeafTest& leaf_free,
                                std::optional<std::size_t> part) const {
  struct Part {
    SweepEnd a, b;
  };
  const double reach = reach_mm(tool, part);
  const SweepEnd a = sweep_end(from, tool, reach), b = sweep_end(unwrap_to(from, to_in), tool, reach);
  const double whole = bound_between(a, b).mm;
  if (std::ceil(whole / (2.0 * settings_.sweep_inflation_mm)) > double(settings_.max_substeps)) return false;
  // Refining colliding leaves may take a few times the leaves the coarse level asks for.
  const double budget = 4.0 * double(settings_.max_substeps);
  double leaves = 0.0;
  // A colliding leaf above the finest level may only graze material the head misses: its halves
  // are looked at closer, depth first, so a real collision is confirmed in a few checks.
  auto leaf = [&](auto&& self, const SweepEnd& p, const SweepEnd& q, double d) -> bool {
    const std::size_t k = *level_for(0.5 * d);
    const AxisConfig mid = midpoint(p.q, q.q);
    if (++leaves > budget) return false;
    if (leaf_free(mid, k)) return true;
    if (k + 1 == levels_.size()) return false;  // within the finest inflation of material
    const SweepEnd m = sweep_end(mid, tool, reach);
    return self(self, p, m, bound_between(p, m).mm) && self(self, m, q, bound_between(m, q).mm);
  };
  std::vector<Part> level{{a, b}}, next;
  double intervals = 0.0;
  while (!level.empty()) {
    next.clear();
    for (const Part& p : level) {
      if (++intervals > budget) return false;
      const MotionBound bound = bound_between(p.a, p.b);
      const double d = bound.mm;
      const AxisConfig mid = midpoint(p.a.q, p.b.q);
      if (level_for(0.5 * d)) {
        if (!leaf(leaf, p.a, p.b, d)) return false;
        continue;
      }
      if (interval_test) {
        const Interval found = interval_test(mid, bound);
        if (found == Interval::free) continue;
        if (found == Interval::colliding) return false;
      }
      const SweepEnd m = sweep_end(mid, tool, reach);
      next.push_back({p.a, m});
      next.push_back({m, p.b});
    }
    std::swap(level, next);
  }
  return true;
}

std::vector<AxisConfig> CollisionModel::substeps(const AxisConfig& from, const AxisConfig& to, int tool) const {
  std::vector<AxisConfig> out;
  const bool ok = sweep_free(from, to, tool, nullptr, [&](const AxisConfig& q, std::size_t) {
    out.push_back(q);
    return true;
  });
  if (!ok) out.clear();
  return out;
}

CollisionMeshes load_collision_meshes(const MachineProfile& profile) {
  if (profile.head_mesh.empty())
    throw InputError(profile.source.string() + ": head.mesh",
                     "collision checking needs the head mesh; add it or plan with --no-collision");
  if (profile.platform_mesh.empty())
    throw InputError(profile.source.string() + ": platform.mesh",
                     "collision checking needs the platform mesh; add it or plan with --no-collision");
  CollisionMeshes m{load_obj(profile.head_mesh), load_obj(profile.platform_mesh), {}, {}};
  for (const MachineProfile::Part& part : profile.machine_parts)
    (part.on_table ? m.table_parts : m.frame_parts).push_back(load_obj(part.mesh));
  return m;
}

namespace {

//! Obstacles in the head frame, so the polytope stays as built.
struct Local {
  const Eigen::Isometry3d to_head;
  explicit Local(const Eigen::Isometry3d& head_to_part) : to_head(head_to_part.inverse(Eigen::Isometry)) {}
  Vec3 operator()(const Vec3& p) const { return to_head * p; }
};

bool bead_near(const HeadShape& head, const Bead& local) {
  return bead_distance(local, head.centre_mm) <= head.bounding_radius_mm;
}



//! Whether the polytope meets the box of the rectangle thickened by the rounding on both sides.
bool slab_intersects(const ConvexPolytope& poly, const Bead& local) {
  const Vec3 d = local.b_mm - local.a_mm;
  const Vec3 m = d.cross(local.span_mm);
  if (m.squaredNorm() <= 0.0) return false;  // no area: the edge capsules are the whole bead
  const Vec3 h = m.normalized() * local.rounding_mm;
  const auto c = core_corners(local);
  const std::array<Vec3, 8> v{c[0] - h, c[1] - h, c[2] - h, c[3] - h, c[0] + h, c[1] + h, c[2] + h, c[3] + h};
  static constexpr int kFaces[6][4] = {{0, 1, 2, 3}, {4, 5, 6, 7}, {0, 1, 5, 4}, {1, 2, 6, 5}, {2, 3, 7, 6}, {3, 0, 4, 7}};
  for (const auto& f : kFaces) {
    const Vec3 &p0 = v[std::size_t(f[0])], &p1 = v[std::size_t(f[1])], &p2 = v[std::size_t(f[2])], &p3 = v[std::size_t(f[3])];
    if (triangle_intersects(poly, p0, p1, p2) || triangle_intersects(poly, p0, p2, p3)) return true;
  }
  // No face meets the polytope: they are apart, or the polytope lies wholly inside the box.
  const Vec3 x = poly.vertices.front() - local.a_mm;
  const double ss = local.span_mm.squaredNorm();
  const double s = x.dot(d) / d.squaredNorm(), t = x.dot(local.span_mm) / ss, w = x.dot(h) / h.squaredNorm();
  return s >= 0.0 && s <= 1.0 && std::abs(t) <= 1.0 && std::abs(w) <= 1.0;
}

bool triangle_near(const HeadShape& head, const Vec3& a, const Vec3& b, const Vec3& c) {
  return (closest_point_on_triangle(head.centre_mm, a, b, c) - head.centre_mm).norm() <= head.bounding_radius_mm;
}

double triangle_depth(const ConvexPolytope& poly, const Vec3& a, const Vec3& b, const Vec3& c) {
  // Deepest hull vertex behind the triangle's plane whose projection falls inside the triangle.
  const Vec3 n = (b - a).cross(c - a).normalized();
  double depth = 1e-6;  // touching counts as a little penetration
  for (const Vec3& v : poly.vertices) {
    const double h = n.dot(v - a);
    if (h >= 0.0) continue;
    const Vec3 p = v - h * n;
    if ((closest_point_on_triangle(p, a, b, c) - p).squaredNorm() < 1e-18) depth = std::max(depth, -h);
  }
  return depth;
}

}  // namespace

bool beyond_a_face(const ConvexPolytope& poly, const Bead& local, double grow_mm) {
  const auto corners = core_corners(local);
  for (const int j : poly.planes) {
    const Vec3& n = poly.normals[std::size_t(j)];
    const double o = poly.offsets[std::size_t(j)] + local.rounding_mm + grow_mm;
    if (n.dot(corners[0]) > o && n.dot(corners[1]) > o && n.dot(corners[2]) > o && n.dot(corners[3]) > o) return true;
  }
  return false;
}

bool beyond_its_faces(const ConvexPolytope& poly, const Bead& local, double grow_mm) {
  std::array<Vec3, 3> axes;
  std::size_t count = 0;
  const Vec3 d = local.b_mm - local.a_mm;
  const double len = d.norm(), span = local.span_mm.norm();
  if (len > 0.0) axes[count++] = d / len;
  if (span > 0.0) axes[count++] = local.span_mm / span;
  if (count == 2) axes[count++] = axes[0].cross(axes[1]);  // the span is perpendicular to the mid-line
  const auto corners = core_corners(local);
  for (std::size_t k = 0; k < count; ++k) {
    const Vec3& u = axes[k];
    double lo = u.dot(corners[0]), hi = lo;
    for (std::size_t c = 1; c < 4; ++c) lo = std::min(lo, u.dot(corners[c])), hi = std::max(hi, u.dot(corners[c]));
    lo -= local.rounding_mm + grow_mm, hi += local.rounding_mm + grow_mm;
    bool below = true, above = true;  // every vertex under the bead's interval, or every one over it
    for (const Vec3& v : poly.vertices) {
      const double x = u.dot(v);
      below = below && x < lo, above = above && x > hi;
      if (!below && !above) break;
    }
    if (below || above) return true;
  }
  return false;
}

bool bead_separated(const HeadShape& head, const Bead& local) {
  return !bead_near(head, local) || beyond_a_face(head.hull, local);
}

bool bead_intersects(const ConvexPolytope& poly, const Bead& local) {
  // The points within r of a rectangle: the rectangle thickened by r, and capsules of radius r on
  // its edges (on the mid-line alone when the rectangle has no width).
  const double r = local.rounding_mm;
  if (local.span_mm.squaredNorm() <= 0.0) return segment_signed_distance(poly, local.a_mm, local.b_mm, r) <= r;
  const auto c = core_corners(local);
  for (std::size_t k = 0; k < 4; ++k)
    if (segment_signed_distance(poly, c[k], c[(k + 1) % 4], r) <= r) return true;
  return slab_intersects(poly, local);
}

bool head_collides(const HeadShape& head, const Eigen::Isometry3d& head_to_part, const std::vector<const Bead*>& beads,
                   const std::vector<const std::array<Vec3, 3>*>& triangles) {
  const Local local(head_to_part);
  for (const Bead* bead : beads) {
    const Bead b = placed(*bead, local.to_head);
    if (!bead_separated(head, b) && bead_intersects(head.hull, b)) return true;
  }
  for (const auto* t : triangles) {
    const Vec3 a = local((*t)[0]), b = local((*t)[1]), c = local((*t)[2]);
    if (triangle_near(head, a, b, c) && triangle_intersects(head.hull, a, b, c)) return true;
  }
  return false;
}

double head_penetration_mm(const HeadShape& head, const Eigen::Isometry3d& head_to_part,
                           const std::vector<const Bead*>& beads,
                           const std::vector<const std::array<Vec3, 3>*>& triangles, double stop_above_mm,
                           bool beads_in_contact) {
  const Local local(head_to_part);
  double depth = 0.0;
  for (const Bead* bead : beads) {
    const Bead b = placed(*bead, local.to_head);
    if (!beads_in_contact && (bead_separated(head, b) || !bead_intersects(head.hull, b))) continue;
    // The face-plane bound equals the signed distance wherever the line is inside the head, and is
    // below it outside: exact for deep contact, an upper bound on the depth of shallow contact.
    // Taken on the rectangle's mid-line and long edges, it only ranks variants.
    double lowest = segment_plane_bound(head.hull, b.a_mm, b.b_mm);
    if (b.span_mm.squaredNorm() > 0.0) {
      lowest = std::min(lowest, segment_plane_bound(head.hull, b.a_mm + b.span_mm, b.b_mm + b.span_mm));
      lowest = std::min(lowest, segment_plane_bound(head.hull, b.a_mm - b.span_mm, b.b_mm - b.span_mm));
    }
    depth = std::max({depth, b.rounding_mm - lowest, 1e-6});
    if (depth > stop_above_mm) return depth;  // already ranked below the best candidate
  }
  for (const auto* t : triangles) {
    const Vec3 a = local((*t)[0]), b = local((*t)[1]), c = local((*t)[2]);
    if (triangle_near(head, a, b, c) && triangle_intersects(head.hull, a, b, c))
      depth = std::max(depth, triangle_depth(head.hull, a, b, c));
    if (depth > stop_above_mm) return depth;
  }
  return depth;
}

}  // namespace maam
