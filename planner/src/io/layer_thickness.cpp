#include "maam/io/layer_thickness.hpp"

#include <embree3/rtcore.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <exception>
#include <limits>
#include <stdexcept>
#include <string>
#include <system_error>
#include <thread>

#include "maam/io/mesh.hpp"

namespace maam {

namespace {

constexpr float kRayNear_mm = 1e-4f;  // skips the surface the ray starts on, not the one below it

struct Device {
  explicit Device(unsigned threads) {
    // Huge pages for the BVH: page faults are a large share of a one-shot build.
    const std::string config = "threads=" + std::to_string(threads) + ",hugepages=1";
    device = rtcNewDevice(config.c_str());
    if (!device) throw std::runtime_error("Embree: cannot create a device");
  }
  ~Device() { rtcReleaseDevice(device); }
  Device(const Device&) = delete;
  Device& operator=(const Device&) = delete;
  void check(const char* what) const {
    if (const RTCError error = rtcGetDeviceError(device); error != RTC_ERROR_NONE)
      throw std::runtime_error(std::string("Embree: ") + what + " failed (error " +
                               std::to_string(static_cast<int>(error)) + ")");
  }
  RTCDevice device;
};

struct Scene {
  explicit Scene(RTCDevice device) : scene(rtcNewScene(device)) {}
  ~Scene() {
    if (scene) rtcReleaseScene(scene);
  }
  Scene(const Scene&) = delete;
  Scene& operator=(const Scene&) = delete;
  RTCScene scene;
};

//! The geometry of each layer has geomID == its print index; a ray carries the index of the layer
//! it starts from and sees only geometries printed before it.
struct LayerContext {
  RTCIntersectContext base;  // first member: Embree hands this pointer back to the filter
  unsigned layer = 0;
};

void earlier_layers_only(const RTCFilterFunctionNArguments* args) {
  const auto* context = reinterpret_cast<const LayerContext*>(args->context);
  for (unsigned i = 0; i < args->N; ++i) {
    if (args->valid[i] != -1) continue;
    if (RTCHitN_geomID(args->hit, args->N, i) >= context->layer) args->valid[i] = 0;
  }
}

Eigen::Vector3f to_part_frame(const Eigen::Vector3f& v, bool up_axis_y) {
  return up_axis_y ? Eigen::Vector3f(v.x(), -v.z(), v.y()) : v;
}

template <class Work>
void run_parallel(unsigned threads, std::size_t count, Work&& work) {
  threads = static_cast<unsigned>(std::min<std::size_t>(std::max(1u, threads), std::max<std::size_t>(count, 1)));
  if (threads == 1) {
    work(0u, std::size_t{0}, count);
    return;
  }
  std::vector<std::jthread> pool;
  for (unsigned t = 0; t < threads; ++t)
    pool.emplace_back([&, t] { work(t, count * t / threads, count * (t + 1) / threads); });
}

struct Tally {
  std::size_t rays = 0, platform = 0, clamped_low = 0, clamped_high = 0, waypoint_hits = 0;
};

//! Each layer's <name>.obj in the layer folder, or an empty path where it has none.
std::vector<std::filesystem::path> find_surface_files(const PrintJob& job, const std::filesystem::path& folder) {
  std::vector<std::filesystem::path> files(job.layers.size());
  std::error_code ec;
  if (folder.empty() || !std::filesystem::is_directory(folder, ec)) return files;
  for (std::size_t i = 0; i < job.layers.size(); ++i) {
    auto file = folder / (job.layers[i].name + ".obj");
    if (std::filesystem::is_regular_file(file, ec)) files[i] = std::move(file);
  }
  return files;
}

//! The surfaces loaded in parallel; a broken file is reported first in print order.
std::vector<TriangleMesh> load_surfaces(const std::vector<std::filesystem::path>& files, unsigned threads) {
  const std::size_t count = files.size();
  std::vector<TriangleMesh> meshes(count);
  std::vector<std::exception_ptr> errors(count);
  std::atomic<std::size_t> next{0};
  run_parallel(threads, count, [&](unsigned, std::size_t, std::size_t) {
    for (std::size_t i; (i = next.fetch_add(1)) < count;) {
      if (files[i].empty()) continue;
      try {
        meshes[i] = load_obj(files[i]);
      } catch (...) {
        errors[i] = std::current_exception();
      }
    }
  });
  for (const auto& error : errors)
    if (error) std::rethrow_exception(error);
  return meshes;
}

RTCGeometry surface_geometry(RTCDevice device, const TriangleMesh& mesh, bool up_axis_y) {
  RTCGeometry geometry = rtcNewGeometry(device, RTC_GEOMETRY_TYPE_TRIANGLE);
  auto* vertices = static_cast<float*>(rtcSetNewGeometryBuffer(geometry, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3,
                                                               3 * sizeof(float), mesh.vertices.size()));
  for (std::size_t v = 0; v < mesh.vertices.size(); ++v) {
    const Eigen::Vector3f p = to_part_frame(mesh.vertices[v], up_axis_y);
    vertices[3 * v] = p.x();
    vertices[3 * v + 1] = p.y();
    vertices[3 * v + 2] = p.z();
  }
  auto* indices = static_cast<std::uint32_t*>(rtcSetNewGeometryBuffer(
      geometry, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3, 3 * sizeof(std::uint32_t), mesh.triangles.size()));
  std::copy_n(mesh.triangles.front().data(), 3 * mesh.triangles.size(), indices);
  return geometry;
}

//! A layer without a surface: a sphere of half the bead width about each waypoint, whose centres
//! go to `points` (a hit then counts to the bead centre rather than to the sphere's skin). Null
//! when the layer has no waypoint.
RTCGeometry waypoint_geometry(RTCDevice device, const Layer& layer, std::vector<Vec3>& points) {
  std::vector<float> radii;
  for (const auto& path : layer.toolpaths)
    for (const auto& w : path.waypoints) {
      points.push_back(w.position_mm);
      radii.push_back(static_cast<float>(0.5 * w.width_mm));
    }
  if (points.empty()) return nullptr;
  RTCGeometry geometry = rtcNewGeometry(device, RTC_GEOMETRY_TYPE_SPHERE_POINT);
  auto* vertices = static_cast<float*>(rtcSetNewGeometryBuffer(geometry, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT4,
                                                               4 * sizeof(float), points.size()));
  for (std::size_t v = 0; v < points.size(); ++v) {
    vertices[4 * v] = static_cast<float>(points[v].x());
    vertices[4 * v + 1] = static_cast<float>(points[v].y());
    vertices[4 * v + 2] = static_cast<float>(points[v].z());
    vertices[4 * v + 3] = radii[v];
  }
  return geometry;
}

//! Distance along -n from the waypoint to the nearest geometry of an earlier layer, or NaN when the
//! ray meets none (the first layer casts none).
double ray_thickness(RTCScene scene, LayerContext& context, const Waypoint& w, unsigned layer,
                     const std::vector<std::vector<Vec3>>& centres, Tally& tally) {
  if (layer == 0) return std::numeric_limits<double>::quiet_NaN();
  const Vec3& p = w.position_mm;
  const Vec3 down = -w.orientation.normalized();
  RTCRayHit rayhit{};
  rayhit.ray.org_x = static_cast<float>(p.x());
  rayhit.ray.org_y = static_cast<float>(p.y());
  rayhit.ray.org_z = static_cast<float>(p.z());
  rayhit.ray.dir_x = static_cast<float>(down.x());
  rayhit.ray.dir_y = static_cast<float>(down.y());
  rayhit.ray.dir_z = static_cast<float>(down.z());
  rayhit.ray.tnear = kRayNear_mm;
  rayhit.ray.tfar = std::numeric_limits<float>::infinity();
  rayhit.ray.mask = 0xFFFFFFFFu;
  rayhit.hit.geomID = RTC_INVALID_GEOMETRY_ID;
  rayhit.hit.instID[0] = RTC_INVALID_GEOMETRY_ID;
  context.layer = layer;
  rtcIntersect1(scene, &context.base, &rayhit);
  ++tally.rays;
  if (rayhit.hit.geomID == RTC_INVALID_GEOMETRY_ID) return std::numeric_limits<double>::quiet_NaN();
  const auto& points = centres[rayhit.hit.geomID];
  if (points.empty()) return rayhit.ray.tfar;
  ++tally.waypoint_hits;
  return (points[rayhit.hit.primID] - p).dot(down);
}

//! The thickness of a waypoint whose ray met nothing: its height above the platform, along the
//! ray when it goes down to the plane, else straight down.
double platform_thickness(const Waypoint& w, double platform_z_mm) {
  const Vec3 down = -w.orientation.normalized();
  const double height = w.position_mm.z() - platform_z_mm;
  return (down.z() < -1e-9 && height >= 0.0) ? height / -down.z() : height;
}

double clamp_thickness(double thickness, const ThicknessOptions& options, Tally& tally) {
  if (thickness < options.min_mm) {
    ++tally.clamped_low;
    return options.min_mm;
  }
  if (thickness > options.max_mm) {
    ++tally.clamped_high;
    return options.max_mm;
  }
  return thickness;
}

}  // namespace

ThicknessStats assign_layer_thickness(PrintJob& job, const ThicknessOptions& options, bool up_axis_y) {
  const unsigned threads = options.threads != 0 ? options.threads : std::max(1u, std::thread::hardware_concurrency());
  const std::size_t layer_count = job.layers.size();
  ThicknessStats stats;

  const std::vector<std::filesystem::path> surface_files = find_surface_files(job, options.layer_folder);
  const bool use_surfaces =
      std::any_of(surface_files.begin(), surface_files.end(), [](const auto& f) { return !f.empty(); });
  stats.source = use_surfaces ? "layer_surfaces" : "earlier_waypoints";
  std::vector<TriangleMesh> meshes = use_surfaces ? load_surfaces(surface_files, threads) : std::vector<TriangleMesh>(layer_count);

  // One geometry per layer, its id the layer's print index: a surface, or the waypoints' spheres.
  Device device(threads);
  Scene scene(device.device);
  rtcSetSceneFlags(scene.scene, RTC_SCENE_FLAG_CONTEXT_FILTER_FUNCTION);
  std::vector<std::vector<Vec3>> centres(layer_count);  // per layer represented by waypoints
  for (std::size_t i = 0; i < layer_count; ++i) {
    RTCGeometry geometry = nullptr;
    if (!meshes[i].triangles.empty()) {
      geometry = surface_geometry(device.device, meshes[i], up_axis_y);
      ++stats.surfaces_loaded;
      stats.triangles += meshes[i].triangles.size();
    } else {
      if (use_surfaces) {
        ++stats.fallback_layers;
        stats.missing_surfaces.push_back(job.layers[i].name);
      }
      geometry = waypoint_geometry(device.device, job.layers[i], centres[i]);
      if (!geometry) continue;
    }
    rtcCommitGeometry(geometry);
    rtcAttachGeometryByID(scene.scene, geometry, static_cast<unsigned>(i));
    rtcReleaseGeometry(geometry);
    meshes[i] = {};
  }
  device.check("building the layer geometries");
  rtcCommitScene(scene.scene);
  device.check("building the scene");

  struct Item {
    Waypoint* waypoint;
    unsigned layer;
  };
  std::vector<Item> items;
  items.reserve(job.waypoint_count());
  for (std::size_t i = 0; i < layer_count; ++i)
    for (auto& path : job.layers[i].toolpaths)
      for (auto& w : path.waypoints) items.push_back({&w, static_cast<unsigned>(i)});

  // Each waypoint is measured on its own, so a static split gives the same numbers for any count.
  std::vector<Tally> tallies(threads);
  run_parallel(threads, items.size(), [&](unsigned t, std::size_t begin, std::size_t end) {
    Tally& tally = tallies[t];
    LayerContext context;
    rtcInitIntersectContext(&context.base);
    context.base.filter = earlier_layers_only;
    for (std::size_t k = begin; k < end; ++k) {
      Waypoint& w = *items[k].waypoint;
      double thickness = ray_thickness(scene.scene, context, w, items[k].layer, centres, tally);
      if (std::isnan(thickness)) {
        ++tally.platform;
        thickness = platform_thickness(w, options.platform_z_mm);
      }
      w.thickness_mm = clamp_thickness(thickness, options, tally);
    }
  });
  for (const Tally& tally : tallies) {
    stats.rays += tally.rays;
    stats.platform += tally.platform;
    stats.clamped_low += tally.clamped_low;
    stats.clamped_high += tally.clamped_high;
    stats.waypoint_hits += tally.waypoint_hits;
  }
  device.check("casting the thickness rays");
  return stats;
}

}  // namespace maam
