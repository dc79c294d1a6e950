#include "maam/collision/carriage.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>
#include <numeric>
#include <optional>
#include <stdexcept>
#include <string>
#include <unordered_map>

#include "maam/error.hpp"

namespace maam {

std::vector<std::vector<Vec3>> mesh_shells(const TriangleMesh& mesh) {
  // One id per distinct place, then union-find over the triangles' corners.
  std::unordered_map<std::string, std::uint32_t> at;
  std::vector<std::uint32_t> place(mesh.vertices.size());
  std::vector<Vec3> points;
  for (std::size_t v = 0; v < mesh.vertices.size(); ++v) {
    std::string key(sizeof(float) * 3, '\0');
    const Eigen::Vector3f p = mesh.vertices[v] + Eigen::Vector3f::Zero();  // -0 and 0 are one place
    std::memcpy(key.data(), p.data(), key.size());
    const auto [it, added] = at.emplace(std::move(key), std::uint32_t(points.size()));
    if (added) points.push_back(mesh.vertices[v].cast<double>());
    place[v] = it->second;
  }
  std::vector<std::uint32_t> parent(points.size());
  std::iota(parent.begin(), parent.end(), 0u);
  const auto root = [&](std::uint32_t x) {
    while (parent[x] != x) x = parent[x] = parent[parent[x]];
    return x;
  };
  for (const auto& t : mesh.triangles) {
    const std::uint32_t a = root(place[t[0]]);
    for (std::size_t k = 1; k < 3; ++k) parent[root(place[t[k]])] = a;
  }
  // Shells in the order of their first triangle; each place once.
  std::vector<std::vector<Vec3>> shells;
  std::unordered_map<std::uint32_t, std::size_t> shell_of;
  std::vector<bool> taken(points.size(), false);
  for (const auto& t : mesh.triangles)
    for (const std::uint32_t v : t) {
      const std::uint32_t p = place[v];
      if (taken[p]) continue;
      taken[p] = true;
      const auto [it, added] = shell_of.emplace(root(p), shells.size());
      if (added) shells.emplace_back();
      shells[it->second].push_back(points[p]);
    }
  return shells;
}

namespace {

constexpr double kTipToleranceMm = 1e-3;  // mesh vertices are floats

std::string vec(const Vec3& v) { return fmt::format("[{:g}, {:g}, {:g}]", v.x(), v.y(), v.z()); }

//! The shell whose lowest point is the tip, if one is.
std::optional<std::size_t> nozzle_at(const std::vector<std::vector<Vec3>>& shells, const Vec3& tip) {
  for (std::size_t s = 0; s < shells.size(); ++s) {
    double lowest = std::numeric_limits<double>::infinity(), nearest = lowest;
    for (const Vec3& p : shells[s]) lowest = std::min(lowest, p.z()), nearest = std::min(nearest, (p - tip).norm());
    if (nearest <= kTipToleranceMm && lowest >= tip.z() - kTipToleranceMm) return s;
  }
  return std::nullopt;
}

//! A whole part whose lowest point is a vertex (a nozzle's tip) gets a flat foot of kFootMm
//! there: its face plane, tried first, separates everything below the part at once, where the
//! steep faces around a point would each be tried in turn. The part grows by at most kFootMm.
void add_foot(std::vector<Vec3>& points) {
  constexpr double kFootMm = 0.01;
  const auto lowest = std::min_element(points.begin(), points.end(), [](const Vec3& a, const Vec3& b) { return a.z() < b.z(); });
  if (lowest == points.end()) return;
  const Vec3 p = *lowest;
  for (int k = 0; k < 3; ++k) {
    const double a = 2.0 * kPi * k / 3.0;
    points.push_back(p + kFootMm * Vec3(std::cos(a), std::sin(a), 0.0));
  }
}

}  // namespace

std::vector<CarriageParts> carriage_parts(const MachineProfile& profile, const TriangleMesh& head_mesh) {
  const std::string where = profile.head_mesh.empty() ? std::string("head mesh") : profile.head_mesh.string();
  const std::vector<std::vector<Vec3>> shells = mesh_shells(head_mesh);
  if (shells.empty()) throw InputError(where, "the head mesh holds no triangles; draw the carriage with its nozzles");
  const auto tool_field = [&](std::size_t t) {
    return fmt::format("{}: tools/{} (\"{}\")", profile.source.string(), t, profile.tools[t].name);
  };

  std::vector<std::size_t> nozzle(profile.tools.size());
  std::vector<int> tool_of(shells.size(), -1);
  for (std::size_t t = 0; t < profile.tools.size(); ++t) {
    const Vec3& tip = profile.tools[t].offset_mm;
    const auto s = nozzle_at(shells, tip);
    if (!s)
      throw InputError(where, fmt::format("no shell of the head mesh has its lowest point at the tip of {}, offset_mm {}. "
                                          "The head mesh is the whole carriage: draw each tool's nozzle as a closed "
                                          "shell of its own with its tip at the tool's offset_mm, or correct the offset",
                                          tool_field(t), vec(tip)));
    if (tool_of[*s] >= 0)
      throw InputError(where, fmt::format("{} and {} have their tips on one shell of the head mesh; draw each nozzle "
                                          "as a closed shell of its own (shells touching at a vertex are one shell)",
                                          tool_field(std::size_t(tool_of[*s])), tool_field(t)));
    tool_of[*s] = int(t);
    nozzle[t] = *s;
  }

  std::vector<CarriageParts> out(profile.tools.size());
  for (std::size_t t = 0; t < profile.tools.size(); ++t) {
    const Vec3& tip = profile.tools[t].offset_mm;
    const auto part = [&](std::size_t s, double clearance_mm) {
      const double lift = tool_of[s] >= 0 && std::size_t(tool_of[s]) != t
                              ? profile.tools[std::size_t(tool_of[s])].idle_lift_mm
                              : 0.0;
      std::vector<Vec3> points;
      points.reserve(shells[s].size());
      for (const Vec3& p : shells[s]) points.push_back(p - tip + Vec3(0.0, 0.0, lift));
      // The printing nozzle's axis is the tip frame's; another part's is taken through its box's middle.
      Eigen::Vector2d axis = Eigen::Vector2d::Zero();
      if (s != nozzle[t]) {
        add_foot(points);
        Eigen::Vector2d lo = points.front().head<2>(), hi = lo;
        for (const Vec3& p : points) lo = lo.cwiseMin(p.head<2>()), hi = hi.cwiseMax(p.head<2>());
        axis = 0.5 * (lo + hi);
      }
      try {
        return make_head_shape(points, clearance_mm, axis);
      } catch (const std::invalid_argument& e) {
        throw InputError(where, fmt::format("shell {} of the head mesh{}: {}; each shell must be a closed solid", s + 1,
                                            tool_of[s] >= 0 ? " (the nozzle of " + tool_field(std::size_t(tool_of[s])) + ")" : "",
                                            e.what()));
      }
    };
    out[t].parts.push_back(part(nozzle[t], profile.tip_clearance_mm));
    for (std::size_t s = 0; s < shells.size(); ++s)
      if (s != nozzle[t]) out[t].parts.push_back(part(s, -std::numeric_limits<double>::infinity()));
  }
  return out;
}

}  // namespace maam
