#include "maam/sample_shapes.hpp"

#include <fmt/format.h>

#include <fstream>

#include "maam/error.hpp"

namespace maam {

double dome_height(const DomeOptions& o, int layer, double x, double y) {
  const double rho2 = x * x + y * y;
  const double k = double(layer);
  return o.base_z_mm + k * o.layer_step_mm + k * o.bump_mm * (1.0 - rho2 / (o.radius_mm * o.radius_mm));
}

namespace {

Vec3 dome_normal(const DomeOptions& o, int layer, double x, double y) {
  // Gradient of z - h(x, y): h_x = -2 k bump x / R^2.
  const double c = 2.0 * double(layer) * o.bump_mm / (o.radius_mm * o.radius_mm);
  return Vec3(c * x, c * y, 1.0).normalized();
}

TriangleMesh dome_surface(const DomeOptions& o, int layer) {
  // Polar grid slightly wider than the disc so rays from the rim still hit the layer below.
  constexpr int kRings = 48;
  constexpr int kSectors = 96;
  const double outer = o.radius_mm * 1.05;
  TriangleMesh mesh;
  mesh.vertices.emplace_back(0.0f, 0.0f, float(dome_height(o, layer, 0.0, 0.0)));
  for (int r = 1; r <= kRings; ++r) {
    const double rho = outer * double(r) / kRings;
    for (int s = 0; s < kSectors; ++s) {
      const double phi = 2.0 * kPi * double(s) / kSectors;
      const double x = rho * std::cos(phi), y = rho * std::sin(phi);
      mesh.vertices.emplace_back(float(x), float(y), float(dome_height(o, layer, x, y)));
    }
  }
  auto ring = [&](int r, int s) { return std::uint32_t(1 + (r - 1) * kSectors + (s % kSectors)); };
  for (int s = 0; s < kSectors; ++s) mesh.triangles.push_back({0, ring(1, s), ring(1, s + 1)});
  for (int r = 1; r < kRings; ++r)
    for (int s = 0; s < kSectors; ++s) {
      mesh.triangles.push_back({ring(r, s), ring(r + 1, s), ring(r + 1, s + 1)});
      mesh.triangles.push_back({ring(r, s), ring(r + 1, s + 1), ring(r, s + 1)});
    }
  return mesh;
}

}  // namespace

SampleModel make_dome(const DomeOptions& o) {
  SampleModel model;
  std::size_t id = 0;
  for (int k = 0; k < o.layers; ++k) {
    Layer layer;
    layer.name = std::to_string(k);
    Toolpath path;
    const bool along_x = k % 2 == 0;
    const int lines = int(std::floor(2.0 * o.radius_mm / o.line_spacing_mm));
    Vec3 last = Vec3::Constant(1e9);
    for (int j = 0; j < lines; ++j) {
      const double across = -o.radius_mm + o.line_spacing_mm * (double(j) + 0.5);
      const double half = std::sqrt(std::max(0.0, o.radius_mm * o.radius_mm - across * across));
      const int points = int(std::floor(2.0 * half / o.waypoint_spacing_mm)) + 1;
      if (points < 2) continue;
      for (int i = 0; i < points; ++i) {
        // Zigzag: odd lines run backwards.
        const int step = j % 2 == 0 ? i : points - 1 - i;
        const double along = -half + 2.0 * half * double(step) / double(points - 1);
        const double x = along_x ? along : across;
        const double y = along_x ? across : along;
        Waypoint w;
        w.position_mm = Vec3(x, y, dome_height(o, k, x, y));
        w.orientation = dome_normal(o, k, x, y);
        // The reference format splits toolpaths at jumps over 5 mm; mirror that here.
        if ((w.position_mm - last).norm() > 5.0 && !path.waypoints.empty()) {
          layer.toolpaths.push_back(std::move(path));
          path = {};
        }
        w.id = id++;
        w.source_line = std::uint32_t(i + 1);
        last = w.position_mm;
        path.waypoints.push_back(w);
      }
    }
    if (!path.waypoints.empty()) layer.toolpaths.push_back(std::move(path));
    model.job.layers.push_back(std::move(layer));
    model.surfaces.push_back(dome_surface(o, k));
  }
  model.job.waypoints_read = model.job.waypoint_count();
  return model;
}

void write_reference_model(const SampleModel& model, const std::filesystem::path& folder) {
  const auto waypoints = folder / "waypoint";
  const auto layers = folder / "layer";
  std::filesystem::create_directories(waypoints);
  std::filesystem::create_directories(layers);
  for (std::size_t l = 0; l < model.job.layers.size(); ++l) {
    const Layer& layer = model.job.layers[l];
    std::string text;
    for (const Toolpath& path : layer.toolpaths)
      for (const Waypoint& w : path.waypoints)
        fmt::format_to(std::back_inserter(text), "{:.6f} {:.6f} {:.6f} {:.6f} {:.6f} {:.6f}\n", w.position_mm.x(),
                       w.position_mm.y(), w.position_mm.z(), w.orientation.x(), w.orientation.y(), w.orientation.z());
    const auto file = waypoints / (layer.name + (layer.support ? "S" : "") + ".txt");
    std::ofstream out(file, std::ios::binary);
    out << text;
    if (!out) throw InputError(file.string(), "cannot write the sample layer; check the folder is writable");
    if (l < model.surfaces.size()) save_obj(model.surfaces[l], layers / (layer.name + (layer.support ? "S" : "") + ".obj"));
  }
}

}  // namespace maam
