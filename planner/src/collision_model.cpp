#include "maam/collision_model.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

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
  passed_exact += o.passed_exact;
  confirmed_colliding += o.confirmed_colliding;
  return *this;
}

CollisionModel::CollisionModel(const MachineProfile& profile, const TriangleMesh& head_mesh,
                               const TriangleMesh& platform_mesh, const PrintJob& job,
                               const CollisionSettings& settings)
    : profile_(profile), chain_(profile.chain()), settings_(settings) {
  if (!(settings.sweep_inflation_mm > 0.0)) throw std::invalid_argument("collision: sweep inflation must be > 0");
  head_ = make_head_shape(head_mesh, profile.tip_clearance_mm);
  swept_ = inflate_head_shape(head_, settings.sweep_inflation_mm);
  if (!(settings.min_sweep_inflation_mm > 0.0 && settings.min_sweep_inflation_mm <= settings.sweep_inflation_mm))
    throw std::invalid_argument("collision: the minimum sweep inflation must be in (0, sweep inflation]");
  for (double e = settings.sweep_inflation_mm;; e *= 0.5) {
    levels_.push_back(e);
    inflated_.push_back(inflate_head_shape(head_, e));
    if (e * 0.5 < settings.min_sweep_inflation_mm * (1.0 - 1e-9)) break;
  }
  for (const RotaryAxis& axis : profile.rotary) pivot_sum_mm_ += axis.pivot_mm.norm();

  for (std::size_t l = 0; l < job.layers.size(); ++l) {
    const Layer& layer = job.layers[l];
    std::size_t first = layer_first_id_.empty() ? 0 : layer_first_id_.back();
    bool found = false;
    for (const Toolpath& path : layer.toolpaths) {
      for (std::size_t i = 0; i < path.waypoints.size(); ++i) {
        const Waypoint& w = path.waypoints[i];
        if (!found) first = w.id, found = true;
        if (i == 0) continue;
        Bead bead = make_bead(path.waypoints[i - 1], w);
        bead.order = w.id;
        bead.layer = std::uint32_t(l);
        beads_.push_back(bead);
      }
    }
    layer_first_id_.push_back(first);
  }
  std::stable_sort(beads_.begin(), beads_.end(), [](const Bead& a, const Bead& b) { return a.order < b.order; });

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

bool CollisionModel::sweep_free(const AxisConfig& from, const AxisConfig& to_in, int tool,
                                const std::function<bool(const AxisConfig&, double)>& free) const {
  const AxisConfig to = unwrap_to(from, to_in);
  int budget = settings_.max_substeps;
  const double floor = levels_.back();
  // Depth first, start to end: the first colliding stretch ends the search.
  auto rec = [&](auto&& self, const AxisConfig& a, const AxisConfig& b) -> bool {
    AxisConfig mid;
    mid.linear_mm = 0.5 * (a.linear_mm + b.linear_mm);
    for (std::size_t k = 0; k < 2; ++k) mid.rotary_rad[k] = 0.5 * (a.rotary_rad[k] + b.rotary_rad[k]);
    const double e = 0.5 * motion_bound_mm(a, b, tool);
    if (--budget < 0) return false;
    if (free(mid, e)) return true;
    if (e <= floor) return false;
    return self(self, a, mid) && self(self, mid, b);
  };
  return rec(rec, from, to);
}

AxisConfig CollisionModel::unwrap_to(const AxisConfig& from, const AxisConfig& to) const {
  AxisConfig out = to;
  for (std::size_t a = 0; a < 2; ++a)
    if (profile_.rotary[a].continuous) out.rotary_rad[a] = unwrap_near(to.rotary_rad[a], from.rotary_rad[a]);
  return out;
}

double CollisionModel::motion_bound_mm(const AxisConfig& from, const AxisConfig& to_in, int tool) const {
  // A head point z moves relative to the part at most |dL| plus, per rotary axis, |dtheta| times
  // its distance from that axis; that distance is below |L| + |tool| + reach + 2 sum |pivot|.
  const AxisConfig to = unwrap_to(from, to_in);
  const double reach = std::max(head_.reach_mm, swept_.reach_mm) + profile_.tools[std::size_t(tool)].offset_mm.norm();
  const double lever = std::max(from.linear_mm.norm(), to.linear_mm.norm()) + reach + 2.0 * pivot_sum_mm_;
  double d = (to.linear_mm - from.linear_mm).norm();
  for (std::size_t a = 0; a < 2; ++a) d += std::abs(to.rotary_rad[a] - from.rotary_rad[a]) * lever;
  return d;
}

std::vector<AxisConfig> CollisionModel::substeps(const AxisConfig& from, const AxisConfig& to_in, int tool) const {
  const AxisConfig to = unwrap_to(from, to_in);
  const double d = motion_bound_mm(from, to, tool);
  // Every pose in between lies within d / (2N) of a sample: the inflation covers it.
  const double steps = std::ceil(d / (2.0 * settings_.sweep_inflation_mm));
  if (steps > double(settings_.max_substeps)) return {};
  const int n = std::max(1, int(steps));
  std::vector<AxisConfig> out(std::size_t(n) + 1);
  for (int k = 0; k <= n; ++k) {
    const double t = double(k) / double(n);
    AxisConfig& q = out[std::size_t(k)];
    q.linear_mm = from.linear_mm + t * (to.linear_mm - from.linear_mm);
    for (std::size_t a = 0; a < 2; ++a) q.rotary_rad[a] = from.rotary_rad[a] + t * (to.rotary_rad[a] - from.rotary_rad[a]);
  }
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

bool beyond_a_face(const ConvexPolytope& poly, const Bead& local) {
  const auto corners = core_corners(local);
  for (std::size_t j = 0; j < poly.normals.size(); ++j) {
    const Vec3& n = poly.normals[j];
    const double o = poly.offsets[j] + local.rounding_mm;
    if (n.dot(corners[0]) > o && n.dot(corners[1]) > o && n.dot(corners[2]) > o && n.dot(corners[3]) > o) return true;
  }
  return false;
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
                           const std::vector<const std::array<Vec3, 3>*>& triangles) {
  const Local local(head_to_part);
  double depth = 0.0;
  for (const Bead* bead : beads) {
    const Bead b = placed(*bead, local.to_head);
    if (bead_separated(head, b) || !bead_intersects(head.hull, b)) continue;
    // The face-plane bound equals the signed distance wherever the line is inside the head, and is
    // below it outside: exact for deep contact, an upper bound on the depth of shallow contact.
    // Taken on the rectangle's mid-line and long edges, it only ranks variants.
    double lowest = segment_plane_bound(head.hull, b.a_mm, b.b_mm);
    if (b.span_mm.squaredNorm() > 0.0) {
      lowest = std::min(lowest, segment_plane_bound(head.hull, b.a_mm + b.span_mm, b.b_mm + b.span_mm));
      lowest = std::min(lowest, segment_plane_bound(head.hull, b.a_mm - b.span_mm, b.b_mm - b.span_mm));
    }
    depth = std::max({depth, b.rounding_mm - lowest, 1e-6});
  }
  for (const auto* t : triangles) {
    const Vec3 a = local((*t)[0]), b = local((*t)[1]), c = local((*t)[2]);
    if (triangle_near(head, a, b, c) && triangle_intersects(head.hull, a, b, c))
      depth = std::max(depth, triangle_depth(head.hull, a, b, c));
  }
  return depth;
}

}  // namespace maam
