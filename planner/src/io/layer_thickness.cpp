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

}  // namespace

ThicknessStats assign_layer_thickness(PrintJob& job, const ThicknessOptions& options, bool up_axis_y) {
  const unsigned threads = options.threads != 0 ? options.threads : std::max(1u, std::thread::hardware_concurrency());
  const std::size_t layer_count = job.layers.size();
  ThicknessStats stats;

  // Which layers have a surface file.
  std::vector<std::filesystem::path> surface_files(layer_count);
  std::size_t surfaces_found = 0;
  std::error_code ec;
  if (!options.layer_folder.empty() && std::filesystem::is_directory(options.layer_folder, ec)) {
    for (std::size_t i = 0; i < layer_count; ++i) {
      auto file = options.layer_folder / (job.layers[i].name + ".obj");
      if (std::filesystem::is_regular_file(file, ec)) {
        surface_files[i] = std::move(file);
        ++surfaces_found;
      }
    }
  }
  const bool use_surfaces = surfaces_found > 0;
  stats.source = use_surfaces ? "layer_surfaces" : "earlier_waypoints";

  // Load the surfaces in parallel; a broken file is reported first in print order.
  std::vector<TriangleMesh> meshes(layer_count);
  if (use_surfaces) {
    std::vector<std::exception_ptr> errors(layer_count);
    std::atomic<std::size_t> next{0};
    run_parallel(threads, layer_count, [&](unsigned, std::size_t, std::size_t) {
      for (std::size_t i; (i = next.fetch_add(1)) < layer_count;) {
        if (surface_files[i].empty()) continue;
        try {
          meshes[i] = load_obj(surface_files[i]);
        } catch (...) {
          errors[i] = std::current_exception();
        }
      }
    });
    for (const auto& error : errors)
      if (error) std::rethrow_exception(error);
  }

  Device device(threads);
  Scene scene(device.device);
  rtcSetSceneFlags(scene.scene, RTC_SCENE_FLAG_CONTEXT_FILTER_FUNCTION);

  // Waypoint centres per layer for layers represented by points, to turn a sphere hit into the
  // distance along the ray to the bead centre rather than to the sphere's skin.
  std::vector<std::vector<Vec3>> centres(layer_count);
  for (std::size_t i = 0; i < layer_count; ++i) {
    const TriangleMesh& mesh = meshes[i];
    RTCGeometry geometry = nullptr;
    if (!mesh.triangles.empty()) {
      geometry = rtcNewGeometry(device.device, RTC_GEOMETRY_TYPE_TRIANGLE);
      auto* vertices = static_cast<float*>(rtcSetNewGeometryBuffer(
          geometry, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3, 3 * sizeof(float), mesh.vertices.size()));
      for (std::size_t v = 0; v < mesh.vertices.size(); ++v) {
        const Eigen::Vector3f p = to_part_frame(mesh.vertices[v], up_axis_y);
        vertices[3 * v] = p.x();
        vertices[3 * v + 1] = p.y();
        vertices[3 * v + 2] = p.z();
      }
      auto* indices = static_cast<std::uint32_t*>(rtcSetNewGeometryBuffer(
          geometry, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3, 3 * sizeof(std::uint32_t), mesh.triangles.size()));
      std::copy_n(mesh.triangles.front().data(), 3 * mesh.triangles.size(), indices);
      ++stats.surfaces_loaded;
      stats.triangles += mesh.triangles.size();
    } else {
      if (use_surfaces) {
        ++stats.fallback_layers;
        stats.missing_surfaces.push_back(job.layers[i].name);
      }
      auto& points = centres[i];
      std::vector<float> radii;
      for (const auto& path : job.layers[i].toolpaths)
        for (const auto& w : path.waypoints) {
          points.push_back(w.position_mm);
          radii.push_back(static_cast<float>(0.5 * w.width_mm));
        }
      if (points.empty()) continue;
      geometry = rtcNewGeometry(device.device, RTC_GEOMETRY_TYPE_SPHERE_POINT);
      auto* vertices = static_cast<float*>(rtcSetNewGeometryBuffer(
          geometry, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT4, 4 * sizeof(float), points.size()));
      for (std::size_t v = 0; v < points.size(); ++v) {
        vertices[4 * v] = static_cast<float>(points[v].x());
        vertices[4 * v + 1] = static_cast<float>(points[v].y());
        vertices[4 * v + 2] = static_cast<float>(points[v].z());
        vertices[4 * v + 3] = radii[v];
      }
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
      const Vec3& p = w.position_mm;
      const Vec3 down = -w.orientation.normalized();
      double thickness = std::numeric_limits<double>::quiet_NaN();
      if (items[k].layer > 0) {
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
        context.layer = items[k].layer;
        rtcIntersect1(scene.scene, &context.base, &rayhit);
        ++tally.rays;
        if (rayhit.hit.geomID != RTC_INVALID_GEOMETRY_ID) {
          const auto& points = centres[rayhit.hit.geomID];
          if (points.empty()) {
            thickness = rayhit.ray.tfar;
          } else {
            thickness = (points[rayhit.hit.primID] - p).dot(down);
            ++tally.waypoint_hits;
          }
        }
      }
      if (std::isnan(thickness)) {
        ++tally.platform;
        const double height = p.z() - options.platform_z_mm;
        // Along the ray when it goes down to the plane, else straight down.
        thickness = (down.z() < -1e-9 && height >= 0.0) ? height / -down.z() : height;
      }
      if (thickness < options.min_mm) {
        thickness = options.min_mm;
        ++tally.clamped_low;
      } else if (thickness > options.max_mm) {
        thickness = options.max_mm;
        ++tally.clamped_high;
      }
      w.thickness_mm = thickness;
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
