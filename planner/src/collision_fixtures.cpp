#include "maam/collision_fixtures.hpp"

#include <cmath>
#include <string>

namespace maam {
namespace {

constexpr double kLayer_mm = 0.4;
constexpr double kLine_mm = 0.7;
constexpr double kStep_mm = 0.5;

void add_line(Layer& layer, const Vec3& from, const Vec3& to, const Vec3& n, std::size_t& id) {
  Toolpath path;
  const double len = (to - from).norm();
  const int steps = std::max(1, int(std::round(len / kStep_mm)));
  for (int k = 0; k <= steps; ++k) {
    Waypoint w;
    w.position_mm = from + (to - from) * (double(k) / double(steps));
    w.orientation = n.normalized();
    w.id = id++;
    w.source_line = std::uint32_t(k + 1);
    path.waypoints.push_back(w);
  }
  layer.toolpaths.push_back(std::move(path));
}

//! Zigzag raster over [0, side] x [0, side] at height z: one toolpath, lines along x.
void add_raster(Layer& layer, double side, double z, const Vec3& n, std::size_t& id) {
  Toolpath path;
  const int lines = int(side / kLine_mm);
  const int steps = int(side / kStep_mm);
  for (int j = 0; j <= lines; ++j)
    for (int k = 0; k <= steps; ++k) {
      const double x = (j % 2 == 0 ? double(k) : double(steps - k)) * kStep_mm;
      Waypoint w;
      w.position_mm = Vec3(x - 0.5 * side, double(j) * kLine_mm - 0.5 * side, z);
      w.orientation = n.normalized();
      w.id = id++;
      w.source_line = std::uint32_t(path.waypoints.size() + 1);
      path.waypoints.push_back(w);
    }
  layer.toolpaths.push_back(std::move(path));
}

void finish(SampleModel& m) {
  for (std::size_t l = 0; l < m.job.layers.size(); ++l) m.job.layers[l].name = std::to_string(l);
  m.job.waypoints_read = m.job.waypoint_count();  // no surfaces: thickness comes from earlier waypoints
}

Vec3 tilted(double deg, const Vec3& toward) {
  const double a = deg_to_rad(deg);
  return (std::cos(a) * Vec3::UnitZ() + std::sin(a) * toward.normalized()).normalized();
}

}  // namespace

SampleModel make_leaning_plate(double side_mm, double lean_deg) {
  SampleModel m;
  std::size_t id = 0;
  m.job.layers.resize(2);
  add_raster(m.job.layers[0], side_mm, 0.5 * kLayer_mm, Vec3::UnitZ(), id);
  add_raster(m.job.layers[1], side_mm, 1.5 * kLayer_mm, tilted(lean_deg, Vec3(1, 1, 0)), id);
  finish(m);
  return m;
}

SampleModel make_wall_and_leaning_path(int wall_layers, double gap_mm, double lean_deg) {
  SampleModel m;
  std::size_t id = 0;
  m.job.layers.resize(std::size_t(wall_layers) + 1);
  for (int l = 0; l < wall_layers; ++l)
    add_line(m.job.layers[std::size_t(l)], Vec3(0, -4, (l + 0.5) * kLayer_mm), Vec3(0, 4, (l + 0.5) * kLayer_mm),
             Vec3::UnitZ(), id);
  // Beside the wall on the platform, leaning toward it.
  add_line(m.job.layers.back(), Vec3(gap_mm, -3, 0.5 * kLayer_mm), Vec3(gap_mm, 3, 0.5 * kLayer_mm),
           tilted(lean_deg, -Vec3::UnitX()), id);
  finish(m);
  return m;
}

SampleModel make_overhang(int layers, double shift_mm, double lean_deg) {
  SampleModel m;
  std::size_t id = 0;
  m.job.layers.resize(std::size_t(layers) + 1);
  for (int l = 0; l < layers; ++l) {
    const double x = l * shift_mm, z = (l + 0.5) * kLayer_mm;
    add_line(m.job.layers[std::size_t(l)], Vec3(x, -4, z), Vec3(x, 4, z), tilted(lean_deg, Vec3::UnitX()), id);
  }
  // Under the overhang's edge on the platform, leaning back under it.
  const double edge = (layers - 1) * shift_mm + 4.0;
  add_line(m.job.layers.back(), Vec3(edge, -3, 0.5 * kLayer_mm), Vec3(edge, 3, 0.5 * kLayer_mm),
           tilted(50.0, -Vec3::UnitX()), id);
  finish(m);
  return m;
}

}  // namespace maam
