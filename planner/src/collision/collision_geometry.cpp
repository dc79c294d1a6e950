#include "maam/collision/collision_geometry.hpp"

extern "C" {
#include <libqhull_r/qhull_ra.h>
}

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <set>
#include <stdexcept>

namespace maam {
namespace {

//! Golden-section minimum of a convex function on [0, 1]; stops early below `stop`.
template <class F>
double golden_minimum(F&& f, double stop) {
  constexpr double kInvPhi = 0.6180339887498949;
  double lo = 0.0, hi = 1.0;
  const double f0 = f(0.0);
  const double f1 = f(1.0);
  double best = std::min(f0, f1);
  if (best < stop) return best;
  double x1 = hi - kInvPhi * (hi - lo), x2 = lo + kInvPhi * (hi - lo);
  double y1 = f(x1), y2 = f(x2);
  while (hi - lo > 1e-9) {
    best = std::min({best, y1, y2});
    if (best < stop) return best;
    if (y1 <= y2) {
      hi = x2;
      x2 = x1;
      y2 = y1;
      x1 = hi - kInvPhi * (hi - lo);
      y1 = f(x1);
    } else {
      lo = x1;
      x1 = x2;
      y1 = y2;
      x2 = lo + kInvPhi * (hi - lo);
      y2 = f(x2);
    }
  }
  return std::min({best, y1, y2});
}

//! Where a convex function takes its smallest value on [lo, hi] (ternary search).
template <class F>
double argmin_convex(F&& f, double lo, double hi, double tolerance = 1e-10) {
  for (int i = 0; i < 200 && hi - lo > tolerance; ++i) {
    const double a = lo + (hi - lo) / 3.0, b = hi - (hi - lo) / 3.0;
    if (f(a) <= f(b)) hi = b; else lo = a;
  }
  return 0.5 * (lo + hi);
}

bool segment_hits_triangle(const Vec3& p, const Vec3& q, const Vec3& a, const Vec3& b, const Vec3& c) {
  // Moller-Trumbore on the segment, boundaries inclusive.
  const Vec3 d = q - p;
  const Vec3 e1 = b - a, e2 = c - a;
  const Vec3 h = d.cross(e2);
  const double det = e1.dot(h);
  constexpr double kTiny = 1e-14;
  if (std::abs(det) < kTiny) return false;  // parallel: edges of the other shape catch contact
  const double inv = 1.0 / det;
  const Vec3 s = p - a;
  const double u = inv * s.dot(h);
  if (u < 0.0 || u > 1.0) return false;
  const Vec3 qv = s.cross(e1);
  const double v = inv * d.dot(qv);
  if (v < 0.0 || u + v > 1.0) return false;
  const double t = inv * e2.dot(qv);
  return t >= 0.0 && t <= 1.0;
}

bool segment_intersects(const ConvexPolytope& poly, const Vec3& p, const Vec3& q) {
  // Cyrus-Beck: clip the parameter range by every face plane.
  double t0 = 0.0, t1 = 1.0;
  const Vec3 d = q - p;
  for (std::size_t j = 0; j < poly.normals.size(); ++j) {
    const double num = poly.offsets[j] - poly.normals[j].dot(p);
    const double den = poly.normals[j].dot(d);
    if (den == 0.0) {
      if (num < 0.0) return false;
    } else if (den > 0.0) {
      t1 = std::min(t1, num / den);
    } else {
      t0 = std::max(t0, num / den);
    }
    if (t0 > t1) return false;
  }
  return true;
}

}  // namespace

ConvexPolytope convex_hull(const std::vector<Vec3>& points) {
  if (points.size() < 4) throw std::invalid_argument("convex hull: need at least 4 points");
  std::vector<coordT> coords;
  coords.reserve(points.size() * 3);
  for (const Vec3& p : points) coords.insert(coords.end(), {p.x(), p.y(), p.z()});
  qhT qh_storage;
  qhT* qh = &qh_storage;
  qh_zero(qh, stderr);
  char flags[] = "qhull Qt";
  const int exit_code = qh_new_qhull(qh, 3, int(points.size()), coords.data(), False, flags, nullptr, stderr);
  ConvexPolytope poly;
  if (exit_code == 0) {
    std::map<int, int> index;  // qhull point id -> our vertex index, in point order for determinism
    facetT* facet;
    vertexT *vertex, **vertexp;
    FORALLfacets {
      FOREACHvertex_(facet->vertices) index.emplace(qh_pointid(qh, vertex->point), 0);
    }
    for (auto& [id, ours] : index) {
      ours = int(poly.vertices.size());
      poly.vertices.push_back(points[std::size_t(id)]);
    }
    FORALLfacets {
      std::array<int, 3> tri{};
      int k = 0;
      FOREACHvertex_(facet->vertices) if (k < 3) tri[std::size_t(k++)] = index[qh_pointid(qh, vertex->point)];
      if (k != 3) continue;
      const Vec3 n(facet->normal[0], facet->normal[1], facet->normal[2]);
      const Vec3& a = poly.vertices[std::size_t(tri[0])];
      const Vec3& b = poly.vertices[std::size_t(tri[1])];
      const Vec3& c = poly.vertices[std::size_t(tri[2])];
      if ((b - a).cross(c - a).dot(n) < 0.0) std::swap(tri[1], tri[2]);
      poly.triangles.push_back(tri);
      poly.normals.push_back(n);
      poly.offsets.push_back(-facet->offset);
    }
  }
  qh_freeqhull(qh, !qh_ALL);
  int curlong = 0, totlong = 0;
  qh_memfreeshort(qh, &curlong, &totlong);
  if (exit_code != 0 || poly.triangles.size() < 4)
    throw std::invalid_argument("convex hull: the points span no volume (qhull exit " + std::to_string(exit_code) + ")");
  std::set<std::array<int, 2>> edges;
  for (const auto& t : poly.triangles)
    for (int i = 0; i < 3; ++i) {
      const int a = t[std::size_t(i)], b = t[std::size_t((i + 1) % 3)];
      edges.insert({std::min(a, b), std::max(a, b)});
    }
  poly.edges.assign(edges.begin(), edges.end());
  std::vector<int> order(poly.normals.size());
  for (std::size_t j = 0; j < order.size(); ++j) order[j] = int(j);
  std::stable_sort(order.begin(), order.end(), [&](int a, int b) { return poly.normals[std::size_t(a)].z() < poly.normals[std::size_t(b)].z(); });
  for (const int j : order) {
    const Vec3& n = poly.normals[std::size_t(j)];
    const double o = poly.offsets[std::size_t(j)];
    const bool seen = std::any_of(poly.planes.begin(), poly.planes.end(), [&](int k) {
      return (poly.normals[std::size_t(k)] - n).squaredNorm() < 1e-18 && std::abs(poly.offsets[std::size_t(k)] - o) < 1e-9;
    });
    if (!seen) poly.planes.push_back(j);
  }
  return poly;
}

namespace {

//! The upper envelope over t >= 0 of the lines a + t b, a = n . v - o and b = |v| for the
//! polytope's vertices v and its face j: by slope, each line kept only where it is the highest.
std::vector<Eigen::Vector2d> turn_envelope(const ConvexPolytope& poly, std::size_t j) {
  const Vec3& n = poly.normals[j];
  std::vector<Eigen::Vector2d> lines;
  lines.reserve(poly.vertices.size());
  for (const Vec3& v : poly.vertices) lines.emplace_back(n.dot(v) - poly.offsets[j], v.norm());
  std::sort(lines.begin(), lines.end(), [](const Eigen::Vector2d& p, const Eigen::Vector2d& q) {
    return p.y() < q.y() || (p.y() == q.y() && p.x() > q.x());
  });
  std::vector<Eigen::Vector2d> hull;  // the envelope over all t, slopes increasing
  for (const Eigen::Vector2d& l : lines) {
    if (!hull.empty() && hull.back().y() == l.y()) continue;  // the same slope, lower
    // The last line is not needed when the new one overtakes it where it overtook the one before.
    while (hull.size() >= 2) {
      const Eigen::Vector2d& p = hull[hull.size() - 2];
      const Eigen::Vector2d& q = hull.back();
      if ((q.x() - p.x()) * (l.y() - q.y()) <= (l.x() - q.x()) * (q.y() - p.y())) hull.pop_back();
      else break;
    }
    hull.push_back(l);
  }
  // Lines that lead only at t < 0: the next one is higher already at t = 0.
  std::size_t first = 0;
  while (first + 1 < hull.size() && hull[first + 1].x() >= hull[first].x()) ++first;
  return {hull.begin() + std::ptrdiff_t(first), hull.end()};
}

//! The bounding sphere's centre and the core are searched on the vertical line through `axis_xy`:
//! the part's own axis (a nozzle standing beside the printing one has its own).
void finish_shape(HeadShape& s, const Eigen::Vector2d& axis_xy, bool for_sweeps) {
  const auto& v = s.hull.vertices;
  const auto on_axis = [&](double z) { return Vec3(axis_xy.x(), axis_xy.y(), z); };
  double zmin = std::numeric_limits<double>::infinity(), zmax = -zmin;
  for (const Vec3& p : v) {
    zmin = std::min(zmin, p.z());
    zmax = std::max(zmax, p.z());
    s.reach_mm = std::max(s.reach_mm, p.norm());
  }
  auto radius_at = [&](double h) {
    double r = 0.0;
    for (const Vec3& p : v) r = std::max(r, (p - on_axis(h)).norm());
    return r;
  };
  const double h = argmin_convex(radius_at, zmin, zmax);
  s.centre_mm = on_axis(h);
  s.bounding_radius_mm = radius_at(h) * (1.0 + 1e-12) + 1e-9;
  auto depth_at = [&](const Vec3& c) { return -plane_distance(s.hull, c); };
  const double hc = argmin_convex([&](double z) { return -depth_at(on_axis(z)); }, zmin, zmax);
  Vec3 centroid = Vec3::Zero();
  for (const Vec3& p : v) centroid += p;
  centroid /= double(v.size());
  s.core_mm = depth_at(on_axis(hc)) >= depth_at(centroid) ? on_axis(hc) : centroid;
  s.inradius_mm = depth_at(s.core_mm);
  if (!(s.inradius_mm > 0.0)) throw std::invalid_argument("head shape: the hull has no interior");
  s.turn_envelope.clear();
  s.turn_spheres.clear();
  if (!for_sweeps) return;
  for (const int j : s.hull.planes) s.turn_envelope.push_back(turn_envelope(s.hull, std::size_t(j)));
  std::vector<double> lever(v.size());  // each vertex's distance from the tip, once for every rung
  for (std::size_t k = 0; k < v.size(); ++k) lever[k] = v[k].norm();
  // Turns from 1e-3 rad up by 1.2 a step: a turn between two rungs costs at most a fifth of its
  // reach on the sphere's radius.
  for (double t = 0.0; t < 1.0; t = t > 0.0 ? 1.2 * t : 1e-3) {
    const auto turned_radius_at = [&](double z) {
      double r = 0.0;
      for (std::size_t k = 0; k < v.size(); ++k) r = std::max(r, (v[k] - on_axis(z)).norm() + t * lever[k]);
      return r;
    };
    const double at = t > 0.0 ? argmin_convex(turned_radius_at, zmin, zmax, 1e-4) : h;
    s.turn_spheres.push_back(
        {t, on_axis(at), t > 0.0 ? turned_radius_at(at) * (1.0 + 1e-12) + 1e-9 : s.bounding_radius_mm});
  }
}

}  // namespace

HeadShape make_head_shape(const TriangleMesh& head_mesh, double clearance_mm) {
  std::vector<Vec3> points;
  points.reserve(head_mesh.vertices.size());
  for (const auto& p : head_mesh.vertices) points.push_back(p.cast<double>());
  return make_head_shape(points, clearance_mm, Eigen::Vector2d::Zero());
}

HeadShape make_head_shape(const std::vector<Vec3>& points, double clearance_mm, const Eigen::Vector2d& axis_xy) {
  const ConvexPolytope full = convex_hull(points);
  std::vector<Vec3> kept;
  for (const Vec3& p : full.vertices)
    if (p.z() >= clearance_mm) kept.push_back(p);
  for (const auto& e : full.edges) {
    const Vec3& a = full.vertices[std::size_t(e[0])];
    const Vec3& b = full.vertices[std::size_t(e[1])];
    if ((a.z() - clearance_mm) * (b.z() - clearance_mm) < 0.0) {
      const double t = (clearance_mm - a.z()) / (b.z() - a.z());
      kept.push_back(a + t * (b - a));
    }
  }
  HeadShape s;
  try {
    s.hull = convex_hull(kept);
  } catch (const std::invalid_argument&) {
    throw std::invalid_argument("head mesh: nothing of it lies above the tip clearance");
  }
  finish_shape(s, axis_xy, true);
  return s;
}

HeadShape inflate_head_shape(const HeadShape& shape, double inflate_mm) {
  HeadShape s;
  s.hull = shape.hull;
  const double scale = 1.0 + inflate_mm / shape.inradius_mm;
  for (Vec3& p : s.hull.vertices) p = shape.core_mm + scale * (p - shape.core_mm);
  for (std::size_t j = 0; j < s.hull.normals.size(); ++j) {
    const Vec3& n = s.hull.normals[j];
    s.hull.offsets[j] = n.dot(shape.core_mm) + scale * (shape.hull.offsets[j] - n.dot(shape.core_mm));
  }
  finish_shape(s, shape.centre_mm.head<2>(), false);
  return s;
}

double turn_grow_mm(const HeadShape& shape, std::size_t i, double turn_rad) {
  if (shape.turn_envelope.empty()) return turn_rad * shape.reach_mm;  // an inflated shape: no table
  double g = -std::numeric_limits<double>::infinity();
  for (const Eigen::Vector2d& l : shape.turn_envelope[i]) g = std::max(g, l.x() + turn_rad * l.y());
  return g;
}

Sphere turned_sphere(const HeadShape& shape, double tip_mm, double turn_rad) {
  // The highest rung at or below the turn; the rest of the turn moves no point more than reach.
  const auto& ladder = shape.turn_spheres;
  if (ladder.empty()) return {shape.centre_mm, shape.bounding_radius_mm + tip_mm + turn_rad * shape.reach_mm};
  auto rung = std::upper_bound(ladder.begin(), ladder.end(), std::max(turn_rad, 0.0),
                               [](double t, const HeadShape::TurnSphere& s) { return t < s.turn_rad; });
  const HeadShape::TurnSphere& s = *std::prev(rung);
  return {s.centre_mm, s.radius_mm + tip_mm + std::max(0.0, turn_rad - s.turn_rad) * shape.reach_mm};
}

Vec3 closest_point_on_segment(const Vec3& p, const Vec3& a, const Vec3& b) {
  const Vec3 d = b - a;
  const double len2 = d.squaredNorm();
  if (len2 <= 0.0) return a;
  return a + std::clamp((p - a).dot(d) / len2, 0.0, 1.0) * d;
}

Vec3 closest_point_on_triangle(const Vec3& p, const Vec3& a, const Vec3& b, const Vec3& c) {
  // Voronoi regions of the vertices, then the edges, then the face.
  const Vec3 ab = b - a, ac = c - a, ap = p - a;
  const double d1 = ab.dot(ap), d2 = ac.dot(ap);
  if (d1 <= 0.0 && d2 <= 0.0) return a;
  const Vec3 bp = p - b;
  const double d3 = ab.dot(bp), d4 = ac.dot(bp);
  if (d3 >= 0.0 && d4 <= d3) return b;
  const double vc = d1 * d4 - d3 * d2;
  if (vc <= 0.0 && d1 >= 0.0 && d3 <= 0.0) return a + d1 / (d1 - d3) * ab;
  const Vec3 cp = p - c;
  const double d5 = ab.dot(cp), d6 = ac.dot(cp);
  if (d6 >= 0.0 && d5 <= d6) return c;
  const double vb = d5 * d2 - d1 * d6;
  if (vb <= 0.0 && d2 >= 0.0 && d6 <= 0.0) return a + d2 / (d2 - d6) * ac;
  const double va = d3 * d6 - d5 * d4;
  if (va <= 0.0 && d4 - d3 >= 0.0 && d5 - d6 >= 0.0) return b + (d4 - d3) / ((d4 - d3) + (d5 - d6)) * (c - b);
  const double denom = 1.0 / (va + vb + vc);
  return a + ab * (vb * denom) + ac * (vc * denom);
}

double plane_distance(const ConvexPolytope& poly, const Vec3& p) {
  double g = -std::numeric_limits<double>::infinity();
  for (const int j : poly.planes) g = std::max(g, poly.normals[std::size_t(j)].dot(p) - poly.offsets[std::size_t(j)]);
  return g;
}

double signed_distance(const ConvexPolytope& poly, const Vec3& p) {
  const double g = plane_distance(poly, p);
  if (g <= 0.0) return g;
  // Outside: the nearest boundary point lies on a face whose plane p is in front of.
  double best2 = std::numeric_limits<double>::infinity();
  for (std::size_t j = 0; j < poly.normals.size(); ++j) {
    if (poly.normals[j].dot(p) - poly.offsets[j] <= 0.0) continue;
    const auto& t = poly.triangles[j];
    const Vec3 q = closest_point_on_triangle(p, poly.vertices[std::size_t(t[0])], poly.vertices[std::size_t(t[1])],
                                             poly.vertices[std::size_t(t[2])]);
    best2 = std::min(best2, (q - p).squaredNorm());
  }
  return std::sqrt(best2);
}

double segment_plane_bound(const ConvexPolytope& poly, const Vec3& a, const Vec3& b) {
  const Vec3 d = b - a;
  return golden_minimum([&](double t) { return plane_distance(poly, a + t * d); }, -1e300);
}

double segment_signed_distance(const ConvexPolytope& poly, const Vec3& a, const Vec3& b, double stop_below_mm) {
  // The plane bound max_j(n_j x - o_j) is below the distance everywhere and cheap: when its
  // minimum along the segment stays above the threshold, so does the distance.
  const double lower = segment_plane_bound(poly, a, b);
  if (stop_below_mm > -1e299 && lower > 0.0 && lower >= stop_below_mm + 1e-6) return lower;  // outside, and farther than asked
  const Vec3 d = b - a;
  return golden_minimum([&](double t) { return signed_distance(poly, a + t * d); }, stop_below_mm);
}

bool triangle_intersects(const ConvexPolytope& poly, const Vec3& a, const Vec3& b, const Vec3& c) {
  // A face plane with the whole triangle strictly in front of it, or the triangle's plane with the
  // whole polytope strictly on one side, separates them: cheap, and settles most pairs.
  for (std::size_t j = 0; j < poly.normals.size(); ++j) {
    const Vec3& n = poly.normals[j];
    const double o = poly.offsets[j];
    if (n.dot(a) > o && n.dot(b) > o && n.dot(c) > o) return false;
  }
  const Vec3 tn = (b - a).cross(c - a);
  if (tn.squaredNorm() > 0.0) {
    double lo = std::numeric_limits<double>::infinity(), hi = -lo;
    for (const Vec3& v : poly.vertices) {
      const double h = tn.dot(v - a);
      lo = std::min(lo, h), hi = std::max(hi, h);
    }
    if (lo > 0.0 || hi < 0.0) return false;
  }
  // Either an edge of the triangle passes through the polytope, or the polytope's boundary
  // crosses the triangle's interior, and then one of its edges does.
  if (segment_intersects(poly, a, b) || segment_intersects(poly, b, c) || segment_intersects(poly, c, a)) return true;
  for (const auto& e : poly.edges)
    if (segment_hits_triangle(poly.vertices[std::size_t(e[0])], poly.vertices[std::size_t(e[1])], a, b, c)) return true;
  return false;
}

}  // namespace maam
