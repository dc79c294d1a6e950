#include "maam/collision/collision_fast.hpp"

#include <embree3/rtcore.h>
#include <fcl/geometry/shape/box.h>
#include <fcl/geometry/shape/capsule.h>
#include <fcl/geometry/shape/convex.h>
#include <fcl/geometry/bvh/BVH_model.h>
#include <fcl/math/bv/OBBRSS.h>
#include <fcl/narrowphase/collision.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <deque>
#include <limits>
#include <mutex>
#include <span>
#include <stdexcept>
#include <string>

namespace maam {
namespace {

constexpr unsigned kInvalid = RTC_INVALID_GEOMETRY_ID;
constexpr float kQueryPad_mm = 1e-3f;  // Embree culls in float: search a little wider, test in double
constexpr int kRays = 32;
constexpr int kProbeRays = 8;          // rays of an edge probe: it only has to find the likely hits
constexpr double kProbeLeaves = 32.0;  // intervals worth at least this many leaves get a probe

//! Consecutive beads of a layer under one box: a query near much material tests a face plane
//! once for the chunk, not once per bead, and Embree visits fewer leaves. A chunk stays small
//! (at most this many beads, its box's diagonal at most this long): a box larger than its beads
//! reaches spheres they do not, and its beads are then tested one by one.
constexpr std::size_t kChunkBeads = 16;
constexpr double kChunkDiagonalMm = 3.0;

//! A bead's core point counts as inside the head only this far within every face plane.
constexpr double kInsideMarginMm = 1e-9;

struct BeadChunk {
  Vec3 centre = Vec3::Zero();             //!< of the box around the beads' rectangles
  Vec3 half = Vec3::Zero();
  double rounding_mm = 0.0;               //!< the largest of its beads'
  std::size_t min_order = 0;              //!< its earliest bead: a pose printed before that skips it whole
  std::uint32_t first = 0, count = 0;     //!< beads of the layer's span
};

//! Embree's point queries skip curve primitives: the point-query scenes hold the bead chunks as
//! user geometry (bounds only; no ray is ever cast at them).
struct BeadSpan {
  const Bead* first = nullptr;            //!< while the scene is built; the model's array may move later
  std::vector<BeadChunk> chunks;
};

std::vector<BeadChunk> make_chunks(const Bead* first, std::size_t count) {
  std::vector<BeadChunk> chunks;
  chunks.reserve((count + kChunkBeads - 1) / kChunkBeads);
  for (std::size_t i = 0; i < count;) {
    BeadChunk c;
    c.first = std::uint32_t(i);
    Vec3 lo = Vec3::Constant(std::numeric_limits<double>::infinity()), hi = -lo;
    c.min_order = std::numeric_limits<std::size_t>::max();
    for (; i < count && c.count < kChunkBeads; ++i) {
      Vec3 l = lo, h = hi;
      for (const Vec3& p : core_corners(first[i])) l = l.cwiseMin(p), h = h.cwiseMax(p);
      if (c.count > 0 && (h - l).norm() > kChunkDiagonalMm) break;
      lo = l, hi = h;
      ++c.count;
      c.rounding_mm = std::max(c.rounding_mm, first[i].rounding_mm);
      c.min_order = std::min(c.min_order, first[i].order);
    }
    c.centre = 0.5 * (lo + hi);
    c.half = 0.5 * (hi - lo);
    chunks.push_back(c);
  }
  return chunks;
}

void chunk_box(const RTCBoundsFunctionArguments* args) {
  const BeadChunk& c = static_cast<const BeadSpan*>(args->geometryUserPtr)->chunks[args->primID];
  const Vec3 lo = c.centre - c.half - Vec3::Constant(c.rounding_mm), hi = c.centre + c.half + Vec3::Constant(c.rounding_mm);
  RTCBounds* o = args->bounds_o;
  o->lower_x = std::nextafter(float(lo.x()), -1e30f), o->lower_y = std::nextafter(float(lo.y()), -1e30f);
  o->lower_z = std::nextafter(float(lo.z()), -1e30f);
  o->upper_x = std::nextafter(float(hi.x()), 1e30f), o->upper_y = std::nextafter(float(hi.y()), 1e30f);
  o->upper_z = std::nextafter(float(hi.z()), 1e30f);
}
void no_intersect(const RTCIntersectFunctionNArguments*) {}
void no_occluded(const RTCOccludedFunctionNArguments*) {}

//! A bead for FCL: the box of its rectangle thickened by the rounding, and capsules on the
//! rectangle's edges (the mid-line alone when it has no width); together exactly the bead.
bool fcl_bead_collides(const fcl::Convexd& head, const fcl::Transform3d& tf_head, const Bead& b,
                       const fcl::CollisionRequestd& request) {
  const double r = b.rounding_mm;
  auto capsule = [&](const Vec3& p, const Vec3& q) {
    const Vec3 d = q - p;
    const double len = d.norm();
    const fcl::Capsuled shape(r, len);
    fcl::Transform3d tf = fcl::Transform3d::Identity();
    tf.translation() = 0.5 * (p + q);
    if (len > 0.0) tf.linear() = Eigen::Quaterniond::FromTwoVectors(Vec3::UnitZ(), d / len).toRotationMatrix();
    fcl::CollisionResultd result;
    return fcl::collide(&head, tf_head, &shape, tf, request, result) > 0;
  };
  const double span = b.span_mm.norm();
  if (!(span > 0.0)) return capsule(b.a_mm, b.b_mm);
  const Vec3 d = b.b_mm - b.a_mm;
  const double len = d.norm();
  if (len > 0.0) {
    const fcl::Boxd box(len, 2.0 * span, 2.0 * r);
    fcl::Transform3d tf = fcl::Transform3d::Identity();
    const Vec3 x = d / len, y = b.span_mm / span;
    tf.linear().col(0) = x;
    tf.linear().col(1) = y;
    tf.linear().col(2) = x.cross(y);
    tf.translation() = 0.5 * (b.a_mm + b.b_mm);
    fcl::CollisionResultd result;
    if (fcl::collide(&head, tf_head, &box, tf, request, result) > 0) return true;
  }
  const auto c = core_corners(b);
  for (std::size_t k = 0; k < 4; ++k)
    if (capsule(c[k], c[(k + 1) % 4])) return true;
  return false;
}

std::shared_ptr<fcl::Convexd> to_fcl(const ConvexPolytope& poly) {
  auto vertices = std::make_shared<std::vector<Eigen::Vector3d>>(poly.vertices.begin(), poly.vertices.end());
  auto faces = std::make_shared<std::vector<int>>();
  faces->reserve(poly.triangles.size() * 4);
  for (const auto& t : poly.triangles) faces->insert(faces->end(), {3, t[0], t[1], t[2]});
  return std::make_shared<fcl::Convexd>(vertices, int(poly.triangles.size()), faces);
}

}  // namespace

struct FastCollisionChecker::Impl {
  //! What a point query or ray filter needs to know; the Embree context is the first member.
  struct RayContext {
    RTCIntersectContext base;
    const Impl* self;
    std::size_t limit;
  };
  //! A screen's face planes moved into the part frame (normal, offset), each made when a query
  //! first needs it: most obstacles are settled by the first few. One per thread, reused.
  struct PartFramePlanes {
    std::vector<Eigen::Vector4d> planes;
    std::vector<std::uint64_t> made_in;   //!< the query a plane was made for
    std::uint64_t query = 0;
    void start(std::size_t count) {
      ++query;
      if (planes.size() < count) planes.resize(count), made_in.resize(count, 0);
    }
  };
  struct Window {
    std::vector<const Bead*> beads;
    std::vector<const std::array<Vec3, 3>*> triangles;
  };
  //! A distance query: is any obstacle of print order <= limit within `radius` of `centre`?
  struct Query {
    const Impl* self = nullptr;
    std::size_t limit = 0;
    Vec3 centre = Vec3::Zero();
    double radius = 0.0;
    Window* window = nullptr;             //!< set: collects every obstacle found, not just the first
    //! Set: beads the part's face planes separate from it are passed over. In a sweep's query each
    //! plane is pushed out by how far the part moves there: tip_grow, plus its points p moving by
    //! turn |p| (turn_grow_mm).
    const HeadShape* screen = nullptr;
    const Eigen::Isometry3d* to_head = nullptr;
    double tip_grow = 0.0;
    double turn = 0.0;
    bool found = false;                   //!< the answer
    bool near = false;                    //!< some obstacle's box came within the sphere
    //! Set (a pose's query, grow 0): a bead whose core point lies inside every face plane of the
    //! screen proves the pose colliding, and the query stops there (`proven`).
    bool prove_inside = false;
    bool proven = false;
    std::size_t beads = 0;                //!< beads tested one by one
    PartFramePlanes* planes = nullptr;    //!< the screen's face planes in the part frame
    std::size_t last_plane = 0;           //!< the face plane that separated last
  };

  //! Shape ids: the carriage's parts themselves, and the parts inflated at the model's level k.
  static constexpr std::size_t kHead = 0;
  static constexpr std::size_t inflated(std::size_t level) { return 1 + level; }

  //! One convex part of the carriage as the tests need it.
  struct Part {
    const HeadShape* shape = nullptr;
    std::shared_ptr<fcl::Convexd> convex;
    std::vector<Vec3> rays;               //!< ray ends in the tip frame
    std::vector<Vec3> probe_rays;         //!< a few of the uninflated part's, for edge probes
  };

  explicit Impl(const CollisionModel& m) : model(m) {
    device = rtcNewDevice("threads=1");
    if (!device) throw std::runtime_error("Embree: cannot create a device");
    top = rtcNewScene(device);
    top_points = rtcNewScene(device);
    // The platform is geometry 0 of the top scenes; layer l is instance l + 1.
    if (!model.platform().empty()) {
      attach_platform(top, 0);
      attach_platform(top_points, 0);
    }
    add_layers();

    if (!model.frame_parts().empty()) {
      frame_mesh = std::make_shared<fcl::BVHModel<fcl::OBBRSSd>>();
      frame_mesh->beginModel(int(model.frame_parts().size()), int(3 * model.frame_parts().size()));
      frame_lo = frame_hi = model.frame_parts().front()[0];
      for (const auto& t : model.frame_parts()) {
        frame_mesh->addTriangle(t[0], t[1], t[2]);
        for (const Vec3& p : t) frame_lo = frame_lo.cwiseMin(p), frame_hi = frame_hi.cwiseMax(p);
      }
      frame_mesh->endModel();
    }
    const auto add = [](std::vector<std::vector<Part>>& by_shape, const std::vector<HeadShape>& shapes) {
      auto& out = by_shape.emplace_back();
      for (const HeadShape& shape : shapes) {
        Part& p = out.emplace_back();
        p.shape = &shape;
        p.convex = to_fcl(shape.hull);
        const auto& v = shape.hull.vertices;
        const std::size_t n = std::min<std::size_t>(kRays, v.size());
        for (std::size_t k = 0; k < n; ++k) p.rays.push_back(v[k * v.size() / n]);
        for (std::size_t k = 0; k < p.rays.size(); k += p.rays.size() / kProbeRays + 1) p.probe_rays.push_back(p.rays[k]);
      }
    };
    for (std::size_t t = 0; t < model.tool_count(); ++t) {
      auto& by_shape = parts.emplace_back();  // kHead, then each level at inflated(level)
      add(by_shape, model.head_parts(int(t)));
      for (std::size_t k = 0; k < model.inflation_levels().size(); ++k) add(by_shape, model.inflated_parts(int(t), k));
    }
  }

  const std::vector<Part>& parts_of(int tool, std::size_t shape_id) const { return parts[std::size_t(tool)][shape_id]; }

  //! Scenes for the model's layers that have none yet (all, on construction). Runs beside no query.
  void add_layers() {
    const auto& beads = model.beads();
    const std::size_t built = instances.size(), layers = model.layer_count();
    layer_offset.assign(layers + 1, beads.size());
    for (std::size_t i = beads.size(); i-- > 0;) layer_offset[beads[i].layer] = i;
    for (std::size_t l = layers; l-- > 0;) layer_offset[l] = std::min(layer_offset[l], layer_offset[l + 1]);
    instances.resize(layers, nullptr);
    point_instances.resize(layers, nullptr);
    spans.resize(layers);
    for (std::size_t l = built; l < layers; ++l) {
      const std::size_t first = layer_offset[l], count = layer_offset[l + 1] - first;
      if (count == 0) continue;
      instances[l] = attach_layer(top, ray_scene(beads.data() + first, count), l);
      spans[l].first = beads.data() + first;
      point_instances[l] = attach_layer(top_points, point_scene(spans[l], count), l);
    }
    rtcCommitScene(top);
    rtcCommitScene(top_points);
    check("building the obstacle scenes");
  }

  //! Rays meet each bead's rectangle, a quad inside the bead: a hit lies in material. One
  //! primitive per bead, in a compact tree: these scenes are most of the model's memory.
  RTCScene ray_scene(const Bead* first, std::size_t count) {
    RTCScene scene = rtcNewScene(device);
    rtcSetSceneFlags(scene, RTC_SCENE_FLAG_COMPACT);
    RTCGeometry g = rtcNewGeometry(device, RTC_GEOMETRY_TYPE_QUAD);
    auto* v = static_cast<float*>(rtcSetNewGeometryBuffer(g, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3,
                                                          3 * sizeof(float), 4 * count));
    auto* index = static_cast<unsigned*>(rtcSetNewGeometryBuffer(g, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT4,
                                                                 4 * sizeof(unsigned), count));
    for (std::size_t k = 0; k < count; ++k) {
      const auto corners = core_corners(first[k]);
      for (std::size_t c = 0; c < 4; ++c)
        for (int x = 0; x < 3; ++x) v[12 * k + 3 * c + std::size_t(x)] = float(corners[c][x]);
      for (unsigned c = 0; c < 4; ++c) index[4 * k + c] = unsigned(4 * k) + c;
    }
    rtcSetGeometryIntersectFilterFunction(g, &Impl::printed_only);
    return commit_alone(scene, g);
  }

  //! Distance queries see each bead as a user primitive: its box, no intersection.
  RTCScene point_scene(BeadSpan& span, std::size_t count) {
    RTCScene scene = rtcNewScene(device);
    RTCGeometry u = rtcNewGeometry(device, RTC_GEOMETRY_TYPE_USER);
    span.chunks = make_chunks(span.first, count);
    rtcSetGeometryUserPrimitiveCount(u, unsigned(span.chunks.size()));
    rtcSetGeometryUserData(u, &span);
    rtcSetGeometryBoundsFunction(u, &chunk_box, nullptr);
    rtcSetGeometryIntersectFunction(u, &no_intersect);
    rtcSetGeometryOccludedFunction(u, &no_occluded);
    return commit_alone(scene, u);
  }

  //! `scene` holding `g` alone, committed and kept for release.
  RTCScene commit_alone(RTCScene scene, RTCGeometry g) {
    rtcCommitGeometry(g);
    rtcAttachGeometry(scene, g);
    rtcReleaseGeometry(g);
    rtcCommitScene(scene);
    layer_scenes.push_back(scene);
    return scene;
  }

  //! Layer l's scene as instance l + 1 of `top_scene`, disabled until the print reaches it.
  RTCGeometry attach_layer(RTCScene top_scene, RTCScene scene, std::size_t l) {
    RTCGeometry inst = rtcNewGeometry(device, RTC_GEOMETRY_TYPE_INSTANCE);
    rtcSetGeometryInstancedScene(inst, scene);
    const float identity[12] = {1, 0, 0, 0, 1, 0, 0, 0, 1, 0, 0, 0};
    rtcSetGeometryTransform(inst, 0, RTC_FORMAT_FLOAT3X4_COLUMN_MAJOR, identity);
    rtcCommitGeometry(inst);
    rtcAttachGeometryByID(top_scene, inst, unsigned(l + 1));
    rtcDisableGeometry(inst);
    return inst;
  }

  void attach_platform(RTCScene scene, unsigned id) {
    const auto& platform = model.platform();
    RTCGeometry g = rtcNewGeometry(device, RTC_GEOMETRY_TYPE_TRIANGLE);
    auto* v = static_cast<float*>(rtcSetNewGeometryBuffer(g, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3,
                                                          3 * sizeof(float), 3 * platform.size()));
    auto* index = static_cast<unsigned*>(rtcSetNewGeometryBuffer(g, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3,
                                                                 3 * sizeof(unsigned), platform.size()));
    for (std::size_t t = 0; t < platform.size(); ++t)
      for (int k = 0; k < 3; ++k) {
        const Vec3& p = platform[t][std::size_t(k)];
        float* out = v + 9 * t + 3 * std::size_t(k);
        out[0] = float(p.x()), out[1] = float(p.y()), out[2] = float(p.z());
        index[3 * t + std::size_t(k)] = unsigned(3 * t + std::size_t(k));
      }
    rtcCommitGeometry(g);
    rtcAttachGeometryByID(scene, g, id);
    rtcReleaseGeometry(g);
  }

  ~Impl() {
    for (RTCGeometry inst : instances)
      if (inst) rtcReleaseGeometry(inst);
    for (RTCGeometry inst : point_instances)
      if (inst) rtcReleaseGeometry(inst);
    rtcReleaseScene(top);
    rtcReleaseScene(top_points);
    for (RTCScene s : layer_scenes) rtcReleaseScene(s);
    rtcReleaseDevice(device);
  }

  void check(const char* what) const {
    if (const RTCError e = rtcGetDeviceError(device); e != RTC_ERROR_NONE)
      throw std::runtime_error(std::string("Embree: ") + what + " failed (error " + std::to_string(int(e)) + ")");
  }

  //! Instances of the layers up to the one being printed are in the top scene, later ones not.
  //! Siblings share the scenes: the first call for a new layer switches them (calls at once are
  //! for one layer, so none is traversing them meanwhile).
  void activate(std::size_t order_limit) const {
    const std::size_t layer = model.layer_of(order_limit);
    if (active_layer.load(std::memory_order_acquire) == layer) return;
    const std::lock_guard lock(activation);
    const std::size_t current = active_layer.load(std::memory_order_relaxed);
    if (current == layer) return;
    for (std::size_t l = 0; l < instances.size(); ++l) {
      if (!instances[l]) continue;
      const bool on = l <= layer;
      const bool was = current != kNone && l <= current;
      if (on && !was) rtcEnableGeometry(instances[l]), rtcEnableGeometry(point_instances[l]);
      if (!on && was) rtcDisableGeometry(instances[l]), rtcDisableGeometry(point_instances[l]);
    }
    rtcCommitScene(top);
    rtcCommitScene(top_points);
    active_layer.store(layer, std::memory_order_release);
  }

  const Bead& bead(unsigned layer, unsigned prim) const { return model.beads()[layer_offset[layer] + prim]; }

  static void printed_only(const RTCFilterFunctionNArguments* args) {
    const auto* ctx = reinterpret_cast<const RayContext*>(args->context);
    for (unsigned i = 0; i < args->N; ++i) {
      if (args->valid[i] != -1) continue;
      const unsigned layer = RTCHitN_instID(args->hit, args->N, i, 0) - 1;
      const unsigned prim = RTCHitN_primID(args->hit, args->N, i);
      if (ctx->self->bead(layer, prim).order > ctx->limit) args->valid[i] = 0;
    }
  }

  //! The screen's face plane i (in its order) in the part frame, made when the query first needs it.
  static const Eigen::Vector4d& plane(Query& q, std::size_t i) {
    PartFramePlanes& cache = *q.planes;
    if (cache.made_in[i] != cache.query) {
      // n . (T x) <= o in the head frame is (R^T n) . x <= o - n . t in the part frame.
      const ConvexPolytope& hull = q.screen->hull;
      const std::size_t j = std::size_t(hull.planes[i]);
      const Vec3& n = hull.normals[j];
      const Vec3 m = q.to_head->linear().transpose() * n;
      const double grow =
          q.tip_grow > 0.0 || q.turn > 0.0 ? q.tip_grow + std::max(0.0, turn_grow_mm(*q.screen, i, q.turn)) : 0.0;
      cache.planes[i] = Eigen::Vector4d(m.x(), m.y(), m.z(), hull.offsets[j] - n.dot(q.to_head->translation()) + grow);
      cache.made_in[i] = cache.query;
    }
    return cache.planes[i];
  }

  //! Whether one of the screen's first `tried` face planes separates, starting with the one that
  //! separated last (neighbouring obstacles mostly share it); that one is remembered.
  template <typename Separates>
  static bool a_plane_separates(Query& q, std::size_t tried, Separates separates) {
    const std::size_t count = q.screen->hull.planes.size();
    if (q.last_plane < count && separates(plane(q, q.last_plane))) return true;
    for (std::size_t i = 0; i < std::min(count, tried); ++i)
      if (i != q.last_plane && separates(plane(q, i))) {
        q.last_plane = i;
        return true;
      }
    return false;
  }

  //! Whether one face plane of the screen, pushed out by the chunk's rounding, has
  //! the chunk's whole box beyond it: then it has each of its beads beyond it too. A chunk wholly
  //! inside the query's sphere tries every plane (each of its beads would); one across the
  //! sphere's edge, whose beads may lie outside and need no plane at all, only the last and the
  //! first few. A chunk left is settled bead by bead, which is exact, so this only saves work.
  static bool chunk_beyond_a_face(Query& q, const BeadChunk& c, bool inside) {
    constexpr std::size_t kTried = 16;
    return a_plane_separates(q, inside ? q.screen->hull.planes.size() : kTried, [&](const Eigen::Vector4d& p) {
      const Vec3 n = p.head<3>();
      return n.dot(c.centre) - n.cwiseAbs().dot(c.half) > p.w() + c.rounding_mm;
    });
  }

  //! beyond_a_face for the bead in the part frame: three products a plane instead of moving the
  //! bead into the head frame first. Every plane is tried. When none separates, `core_inside`
  //! (if given) says whether a point of the bead's core (an end or the middle of its mid-line, a
  //! corner of its rectangle) lies inside every plane: inside the screen, so the bead meets it.
  static bool bead_beyond_a_face(Query& q, const Bead& b, bool* core_inside = nullptr) {
    // Per point, its largest plane distance so far: a, b, the middle, a -+ span, b -+ span.
    std::array<double, 7> deepest;
    deepest.fill(-std::numeric_limits<double>::infinity());
    const bool separated = a_plane_separates(q, q.screen->hull.planes.size(), [&](const Eigen::Vector4d& p) {
      const Vec3 n = p.head<3>();
      const double da = n.dot(b.a_mm) - p.w(), db = n.dot(b.b_mm) - p.w(), ds = n.dot(b.span_mm);
      if (core_inside) {
        const std::array<double, 7> at{da, db, 0.5 * (da + db), da - ds, da + ds, db - ds, db + ds};
        for (std::size_t k = 0; k < at.size(); ++k) deepest[k] = std::max(deepest[k], at[k]);
      }
      return std::min(da, db) - std::abs(ds) > b.rounding_mm;
    });
    if (!separated && core_inside)
      *core_inside = *std::min_element(deepest.begin(), deepest.end()) < -kInsideMarginMm;
    return separated;
  }

  //! Whether one face plane of the screen has the whole triangle beyond it.
  static bool triangle_beyond_a_face(Query& q, const std::array<Vec3, 3>& t) {
    return a_plane_separates(q, q.screen->hull.planes.size(), [&](const Eigen::Vector4d& p) {
      const Vec3 n = p.head<3>();
      const double o = p.w();
      return n.dot(t[0]) > o && n.dot(t[1]) > o && n.dot(t[2]) > o;
    });
  }

  //! Whether the bead counts for the query: within the sphere, of order <= limit and not screened
  //! off; collected or answered.
  static bool visit_bead(RTCPointQueryFunctionArguments* args, Query& q, const Bead& b) {
    if (b.order > q.limit) return false;
    ++q.beads;
    if (bead_distance(b, q.centre) > q.radius) return false;
    bool inside = false;
    if (q.screen && bead_beyond_a_face(q, b, q.prove_inside ? &inside : nullptr)) return false;
    // The bead's own directions, the hull grown by how far any of its points moves in the interval.
    if (q.screen && !inside &&
        beyond_its_faces(q.screen->hull, placed(b, *q.to_head), q.tip_grow + q.turn * q.screen->reach_mm))
      return false;
    q.found = true;
    if (inside) {
      q.proven = true;
      args->query->radius = 0.0f;  // the pose collides: nothing else is needed
      return true;
    }
    if (q.window) {
      q.window->beads.push_back(&b);
      return false;
    }
    args->query->radius = 0.0f;  // one is enough: stop the traversal
    return true;
  }

  static bool visit(RTCPointQueryFunctionArguments* args) {
    auto* q = static_cast<Query*>(args->userPtr);
    const RTCPointQueryContext* ctx = args->context;
    const unsigned layer = ctx->instStackSize > 0 ? ctx->instID[ctx->instStackSize - 1] - 1 : kInvalid;
    if (layer != kInvalid) {
      const BeadSpan& span = q->self->spans[layer];
      const BeadChunk& c = span.chunks[args->primID];
      if (c.min_order > q->limit) return false;
      const Vec3 offset = (q->centre - c.centre).cwiseAbs();
      if ((offset - c.half).cwiseMax(0.0).norm() - c.rounding_mm > q->radius) return false;
      q->near = true;
      if (q->screen && chunk_beyond_a_face(*q, c, (offset + c.half).norm() + c.rounding_mm <= q->radius)) return false;
      // The model's bead array, not the span's pointer: it may have moved as layers were added.
      for (std::uint32_t k = c.first; k < c.first + c.count; ++k)
        if (visit_bead(args, *q, q->self->bead(layer, k))) return true;
      return false;
    }
    const std::array<Vec3, 3>* t = &q->self->model.platform()[args->primID];
    if ((closest_point_on_triangle(q->centre, (*t)[0], (*t)[1], (*t)[2]) - q->centre).norm() > q->radius) return false;
    q->near = true;
    // A triangle wholly beyond a face plane misses the shape (a raised nozzle above the platform).
    if (q->screen && triangle_beyond_a_face(*q, *t)) return false;
    q->found = true;
    if (q->window) {
      q->window->triangles.push_back(t);
      return false;
    }
    args->query->radius = 0.0f;
    return true;
  }

  //! Whether any obstacle of order <= limit comes within `radius` of `centre`; with `window`,
  //! collects all of them.
  bool any_within(CollisionStats& stats, const Vec3& centre, double radius, std::size_t limit, Window* window) const {
    Query q{.self = this, .limit = limit, .centre = centre, .radius = radius, .window = window};
    return run(stats, q);
  }

  bool run(CollisionStats& stats, Query& q) const {
    ++stats.point_queries;
    thread_local PartFramePlanes planes;
    if (q.screen) planes.start(q.screen->hull.planes.size());
    q.planes = &planes;
    RTCPointQuery pq;
    pq.x = float(q.centre.x()), pq.y = float(q.centre.y()), pq.z = float(q.centre.z());
    pq.radius = float(q.radius) * (1.0f + 1e-6f) + kQueryPad_mm;
    pq.time = 0.0f;
    RTCPointQueryContext ctx;
    rtcInitPointQueryContext(&ctx);
    rtcPointQuery(top_points, &pq, &ctx, &Impl::visit, &q);
    stats.beads_tested += q.beads;
    return q.found;
  }

  //! Whether the part is proven free of the obstacles of order <= limit at every pose of an
  //! interval whose middle pose places it by `to_part`: nothing within a sphere holding its
  //! points as they move, or only obstacles one of its face planes separates, each plane pushed
  //! out by how far the part's points on its side move (the cut above the tip moves little).
  bool swept_clear(CollisionStats& stats, const HeadShape& shape, const Eigen::Isometry3d& to_part,
                   const CollisionModel::MotionBound& bound, std::size_t limit) const {
    const Eigen::Isometry3d to_head = to_part.inverse(Eigen::Isometry);
    const Sphere sphere = turned_sphere(shape, 0.5 * bound.tip_mm, 0.5 * bound.turns_rad);
    Query q{.self = this,
            .limit = limit,
            .centre = to_part * sphere.centre_mm,
            .radius = sphere.radius_mm,
            .screen = &shape,
            .to_head = &to_head,
            .tip_grow = 0.5 * bound.tip_mm,
            .turn = 0.5 * bound.turns_rad};
    return !run(stats, q);
  }

  //! A ray from the core to a hull vertex lies inside the head; a hit on it, checked again in
  //! double precision a little inside the obstacle, proves a collision.
  bool ray_proves_collision(CollisionStats& stats, const HeadShape& shape, const std::vector<Vec3>& ends,
                            const Eigen::Isometry3d& to_part, std::size_t limit) const {
    const Eigen::Isometry3d to_head = to_part.inverse(Eigen::Isometry);
    const Vec3 origin = to_part * shape.core_mm;
    for (const Vec3& end_head : ends) {
      const Vec3 end = to_part * end_head;
      const Vec3 dir = end - origin;
      const double len = dir.norm();
      if (len <= 0.0) continue;
      ++stats.rays_cast;
      RayContext ctx;
      rtcInitIntersectContext(&ctx.base);
      ctx.self = this;
      ctx.limit = limit;
      RTCRayHit rh{};
      rh.ray.org_x = float(origin.x()), rh.ray.org_y = float(origin.y()), rh.ray.org_z = float(origin.z());
      rh.ray.dir_x = float(dir.x() / len), rh.ray.dir_y = float(dir.y() / len), rh.ray.dir_z = float(dir.z() / len);
      rh.ray.tnear = 0.0f;
      rh.ray.tfar = float(len);
      rh.ray.mask = 0xFFFFFFFFu;
      rh.hit.geomID = kInvalid;
      rh.hit.instID[0] = kInvalid;
      rtcIntersect1(top, &ctx.base, &rh);
      if (rh.hit.geomID == kInvalid) continue;
      const Vec3 x = origin + (double(rh.ray.tfar) / len) * dir;
      Vec3 inside;
      if (rh.hit.instID[0] != kInvalid) {
        // The hit, moved onto the rectangle in double precision, lies inside the bead.
        const Bead& b = bead(rh.hit.instID[0] - 1, rh.hit.primID);
        inside = closest_point_on_core(b, x);
        if ((inside - x).norm() > 1e-2 || !(b.rounding_mm > 0.0)) continue;
      } else {
        const auto& t = model.platform()[rh.hit.primID];
        inside = closest_point_on_triangle(x, t[0], t[1], t[2]);
        if ((inside - x).norm() > 1e-2) continue;
      }
      if (plane_distance(shape.hull, to_head * inside) < 0.0) return true;
    }
    return false;
  }

  //! Whether the part placed by `to_part` meets one of the beads, exactly. Platform triangles
  //! never get here: the pose check tests them itself. `screened`: the beads passed
  //! bead_separated already.
  static bool fcl_collides(const Part& part, const Eigen::Isometry3d& to_part, const std::vector<const Bead*>& beads,
                           bool screened = false) {
    const fcl::Convexd& head = *part.convex;
    const fcl::Transform3d tf_head(to_part.matrix());
    fcl::CollisionRequestd request;
    const Eigen::Isometry3d to_head = to_part.inverse(Eigen::Isometry);
    const HeadShape& shape = *part.shape;
    for (const Bead* b : beads) {
      if (!screened && bead_separated(shape, placed(*b, to_head))) continue;
      if (fcl_bead_collides(head, tf_head, *b, request)) return true;
    }
    return false;
  }

  //! Whether the sphere misses the box around the parts fixed in the frame (machine frame).
  bool frame_clear(const Vec3& centre_machine, double radius) const {
    if (!frame_mesh) return true;
    const Vec3 nearest = centre_machine.cwiseMax(frame_lo).cwiseMin(frame_hi);
    return (nearest - centre_machine).norm() > radius;
  }

  //! The parts fixed in the frame are few and static: a sphere against their box first, FCL on
  //! their BVH after.
  bool frame_free(CollisionStats& stats, const Eigen::Isometry3d& to_machine, const Part& part) const {
    if (!frame_mesh) return true;
    const HeadShape& shape = *part.shape;
    if (frame_clear(to_machine * shape.centre_mm, shape.bounding_radius_mm)) return true;
    ++stats.passed_to_fcl;
    const fcl::Convexd& head = *part.convex;
    fcl::CollisionRequestd request;
    fcl::CollisionResultd result;
    if (fcl::collide(&head, fcl::Transform3d(to_machine.matrix()), frame_mesh.get(), fcl::Transform3d::Identity(),
                     request, result) == 0)
      return true;
    ++stats.confirmed_colliding_by_fcl;
    return false;
  }

  //! These parts at q against obstacles of order <= limit (all of a shape for a pose, one when a
  //! sweep is cut part by part). A colliding part decides the pose; a free pose counts the
  //! costliest test a part needed.
  bool pose_free(CollisionStats& stats, const AxisConfig& q, int tool, std::size_t limit,
                 std::span<const Part> ps) const {
    ++stats.pose_checks;
    if (frame_mesh) {
      const Eigen::Isometry3d to_machine = model.head_to_machine(q, tool);
      for (const Part& p : ps)
        if (!frame_free(stats, to_machine, p)) return false;
    }
    activate(limit);
    const Eigen::Isometry3d to_part = model.head_to_part(q, tool);
    const Eigen::Isometry3d to_head = to_part.inverse(Eigen::Isometry);
    Decided free = Decided::free_early;
    for (const Part& p : ps) {
      const Decided d = part_decided(stats, p, to_part, to_head, limit);
      if (d >= Decided::colliding_by_planes) return count(stats, d), false;
      free = std::max(free, d);
    }
    count(stats, free);
    return true;
  }

  //! What decided a part, in the order of the tests' cost; free ones before colliding ones.
  enum class Decided { free_early, free_by_planes, free_by_fcl, colliding_by_planes, colliding_by_platform,
                       colliding_by_rays, colliding_by_fcl };

  static void count(CollisionStats& stats, Decided d) {
    switch (d) {
      case Decided::free_early: ++stats.decided_free_early; break;
      case Decided::free_by_planes: ++stats.decided_free_by_planes; break;
      case Decided::free_by_fcl: ++stats.passed_to_fcl; break;
      case Decided::colliding_by_planes: ++stats.decided_colliding_by_planes; break;
      case Decided::colliding_by_platform: ++stats.decided_by_platform; break;
      case Decided::colliding_by_rays: ++stats.decided_colliding_early; break;
      case Decided::colliding_by_fcl: ++stats.passed_to_fcl, ++stats.confirmed_colliding_by_fcl; break;
    }
  }

  //! One part placed by `to_part` against the obstacles of order <= limit.
  Decided part_decided(CollisionStats& stats, const Part& part, const Eigen::Isometry3d& to_part,
                       const Eigen::Isometry3d& to_head, std::size_t limit) const {
    const HeadShape& shape = *part.shape;
    // One query collects what lies within the part's sphere and no face plane of the part
    // separates from it (near material the pose is most often free: rays and FCL see only
    // those beads). With nothing near it costs what a stop-at-the-first query would.
    Window w;
    Query query{.self = this,
                .limit = limit,
                .centre = to_part * shape.centre_mm,
                .radius = shape.bounding_radius_mm,
                .window = &w,
                .screen = &shape,
                .to_head = &to_head,
                .prove_inside = true};
    run(stats, query);
    if (query.proven) return Decided::colliding_by_planes;
    if (!query.near) return Decided::free_early;
    // The platform's triangles get the exact test itself (few reach the window).
    for (const auto* t : w.triangles)
      if (triangle_intersects(shape.hull, to_head * (*t)[0], to_head * (*t)[1], to_head * (*t)[2]))
        return Decided::colliding_by_platform;
    const std::vector<const Bead*>& near = w.beads;
    if (near.empty()) return Decided::free_by_planes;
    if (ray_proves_collision(stats, shape, part.rays, to_part, limit)) return Decided::colliding_by_rays;
    return fcl_collides(part, to_part, near, true) ? Decided::colliding_by_fcl : Decided::free_by_fcl;
  }

  static constexpr std::size_t kNone = std::numeric_limits<std::size_t>::max();
  const CollisionModel& model;
  RTCDevice device = nullptr;
  RTCScene top = nullptr;                 //!< for rays: each bead's rectangle as two triangles
  RTCScene top_points = nullptr;          //!< for distance queries: beads as user geometry
  std::vector<RTCScene> layer_scenes;
  std::vector<RTCGeometry> instances;     //!< per layer, null when it has no bead
  std::vector<RTCGeometry> point_instances;
  std::deque<BeadSpan> spans;             //!< a deque: the geometries keep pointers to their span
  std::vector<std::size_t> layer_offset;  //!< first bead of each layer (beads are in print order)
  std::vector<std::vector<std::vector<Part>>> parts;  //!< per tool, per shape id
  std::shared_ptr<fcl::BVHModel<fcl::OBBRSSd>> frame_mesh;  //!< null without parts fixed in the frame
  Vec3 frame_lo = Vec3::Zero(), frame_hi = Vec3::Zero();
  mutable std::atomic<std::size_t> active_layer{kNone};
  mutable std::mutex activation;
};

FastCollisionChecker::FastCollisionChecker(const CollisionModel& model) : impl_(std::make_shared<Impl>(model)) {}
FastCollisionChecker::FastCollisionChecker(std::shared_ptr<Impl> impl) : impl_(std::move(impl)) {}

void FastCollisionChecker::add_layers() { impl_->add_layers(); }
FastCollisionChecker::FastCollisionChecker(FastCollisionChecker&&) noexcept = default;

FastCollisionChecker FastCollisionChecker::sibling() const { return FastCollisionChecker(impl_); }
FastCollisionChecker::~FastCollisionChecker() = default;

const CollisionStats& FastCollisionChecker::stats() const { return stats_; }

bool FastCollisionChecker::is_valid(const CandidatePose& pose) const {
  return impl_->pose_free(stats_, pose.axes, pose.tool, pose.waypoint->id, impl_->parts_of(pose.tool, Impl::kHead));
}

double FastCollisionChecker::penetration_mm(const CandidatePose& pose, double stop_above_mm) const {
  const std::size_t limit = pose.waypoint->id;
  impl_->activate(limit);
  const Eigen::Isometry3d to_part = impl_->model.head_to_part(pose.axes, pose.tool);
  const Eigen::Isometry3d to_machine = impl_->model.head_to_machine(pose.axes, pose.tool);
  double depth = 0.0;
  std::vector<const Bead*> one(1);
  for (const Impl::Part& part : impl_->parts_of(pose.tool, Impl::kHead)) {
    const HeadShape& shape = *part.shape;
    Impl::Window w;
    impl_->any_within(stats_, to_part * shape.centre_mm, shape.bounding_radius_mm, limit, &w);
    // FCL tells which beads are in contact, so the costly contact search is skipped for them; the
    // depth is known bead by bead and the ranking needs no more once it passes the bound.
    depth = std::max(depth, head_penetration_mm(shape, to_part, {}, w.triangles, stop_above_mm));
    for (const Bead* b : w.beads) {
      if (depth > stop_above_mm) return depth;
      one[0] = b;
      if (!Impl::fcl_collides(part, to_part, one)) continue;
      depth = std::max(depth, head_penetration_mm(shape, to_part, one, {}, stop_above_mm, true));
    }
    if (depth <= stop_above_mm && !impl_->frame_free(stats_, to_machine, part)) {
      std::vector<const std::array<Vec3, 3>*> frame;
      for (const auto& t : impl_->model.frame_parts()) frame.push_back(&t);
      depth = std::max(depth, head_penetration_mm(shape, to_machine, {}, frame, stop_above_mm));
    }
    if (depth > stop_above_mm) return depth;
  }
  return depth;
}

bool FastCollisionChecker::check_motion(const CandidatePose& from, const CandidatePose& to) const {
  const Impl& m = *impl_;
  ++stats_.edge_checks;
  const std::size_t limit = std::max(from.waypoint->id, to.waypoint->id);
  const CollisionModel& model = m.model;
  m.activate(limit);
  // Part by part: the nozzle's sweep is mostly settled whole, while a part passing material
  // close by is cut finer, and those leaves then test that part alone.
  const std::vector<Impl::Part>& parts = m.parts_of(to.tool, Impl::kHead);
  bool free_whole = true;  // every part's sweep settled by its first interval, the whole move
  for (std::size_t k = 0; k < parts.size(); ++k) {
    const Impl::Part& part = parts[k];
    const HeadShape& shape = *part.shape;
    bool whole = true;
    // Every pose of an interval holds the part within half the bound of its place at the middle pose.
    const auto interval_test = [&](const AxisConfig& mid, const CollisionModel::MotionBound& bound) {
      const Eigen::Isometry3d to_part = model.head_to_part(mid, to.tool);
      const bool first = whole;
      whole = false;
      // The machine-frame pose is needed only for parts fixed there.
      const bool frame_ok = !m.frame_mesh || m.frame_clear(model.head_to_machine(mid, to.tool) * shape.centre_mm,
                                                           shape.bounding_radius_mm + 0.5 * bound.mm);
      if (frame_ok && m.swept_clear(stats_, shape, to_part, bound, limit)) return CollisionModel::Interval::free;
      if (first) free_whole = false;
      // The part itself at the middle pose of a long interval: a proven hit settles the edge before
      // its many fine leaves. Shorter intervals are split without one (failed probes cost more).
      if (bound.mm < kProbeLeaves * 2.0 * model.settings().sweep_inflation_mm) return CollisionModel::Interval::unknown;
      ++stats_.pose_checks;
      if (m.ray_proves_collision(stats_, shape, part.probe_rays, to_part, limit)) {
        ++stats_.decided_colliding_early;
        return CollisionModel::Interval::colliding;
      }
      return CollisionModel::Interval::unknown;
    };
    const auto leaf_free = [&](const AxisConfig& q, std::size_t level) {
      return m.pose_free(stats_, q, to.tool, limit, std::span(&m.parts_of(to.tool, Impl::inflated(level))[k], 1));
    };
    if (!model.sweep_free(from.axes, to.axes, to.tool, interval_test, leaf_free, k)) return false;
    if (whole) free_whole = false;  // the move was cut into leaves from the start
  }
  if (free_whole) ++stats_.edges_free_early;
  return true;
}

}  // namespace maam
