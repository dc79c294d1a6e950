// What the collision checkers share: the head shapes, the obstacles in the part frame with their
// print order, where the head is for a machine pose, and how an edge is cut into sub-steps with a
// proven bound on the motion between them.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <functional>
#include <limits>
#include <optional>
#include <vector>

#include "maam/collision/bead.hpp"
#include "maam/collision/collision.hpp"
#include "maam/collision/collision_geometry.hpp"
#include "maam/io/mesh.hpp"
#include "maam/machine/machine_profile.hpp"
#include "maam/waypoint.hpp"

namespace maam {

struct CollisionSettings {
  //! The coarsest inflation of the edge bisection: an interval in which no head point moves more
  //! than twice this is decided by the head inflated by half its bound at its middle pose [mm].
  double sweep_inflation_mm = 0.2;
  int max_substeps = 20000;               //!< an edge needing more is treated as colliding
  //! The adaptive sweep halves a colliding interval down to this inflation before it calls the
  //! move colliding: a sweep passing within this of material counts as a collision [mm].
  double min_sweep_inflation_mm = 0.0125;
  //! False: only the printing nozzle is checked, the rest of the carriage ignored (the nozzle
  //! that is not printing among it). For measuring what checking the whole carriage changes.
  bool whole_carriage = true;
};

//! The counters the report carries.
struct CollisionStats {
  std::size_t pose_checks = 0;            //!< node poses and edge sub-step poses examined
  std::size_t edge_checks = 0;
  std::size_t rays_cast = 0;
  std::size_t point_queries = 0;
  std::size_t beads_tested = 0;           //!< beads the point queries tested one by one (not passed over with their chunk)
  std::size_t decided_free_early = 0;     //!< poses proven free by the distance query
  std::size_t decided_colliding_early = 0;  //!< poses proven colliding by a ray hit
  std::size_t edges_free_early = 0;       //!< whole edges proven free by one distance query
  //! Poses near material that the head's face planes prove free (no bead left to test).
  std::size_t decided_free_by_planes = 0;
  std::size_t decided_by_platform = 0;    //!< poses proven colliding by the exact platform-triangle test
  //! Poses proven colliding by a bead whose core point lies inside every face plane of the head.
  std::size_t decided_colliding_by_planes = 0;
  std::size_t passed_to_fcl = 0;          //!< poses handed to FCL (the beads near the head, the frame parts)
  std::size_t confirmed_colliding_by_fcl = 0;  //!< of those, found colliding
  CollisionStats& operator+=(const CollisionStats& o);
};

//! The profile's head, platform and further machine parts; InputError names the profile field
//! when one is missing.
struct CollisionMeshes {
  TriangleMesh head;
  TriangleMesh platform;
  std::vector<TriangleMesh> table_parts;  //!< ride with the part, like the platform
  std::vector<TriangleMesh> frame_parts;  //!< fixed in the machine frame
};
CollisionMeshes load_collision_meshes(const MachineProfile& profile);

class CollisionModel {
 public:
  //! `head_mesh`: the carriage with every tool's nozzle (carriage_parts). `platform_mesh`: machine
  //! frame, zero pose.
  CollisionModel(const MachineProfile& profile, const TriangleMesh& head_mesh, const TriangleMesh& platform_mesh,
                 const PrintJob& job, const CollisionSettings& settings = {});
  //! With the profile's further machine parts too.
  CollisionModel(const MachineProfile& profile, const CollisionMeshes& meshes, const PrintJob& job,
                 const CollisionSettings& settings = {});

  //! Adds a layer printed after all the model has (the G-code input grows its model unit by unit);
  //! its waypoint ids must run on from theirs. A FastCollisionChecker on the model then takes it
  //! with add_layers().
  void append_layer(const Layer& layer);

  //! The carriage's convex parts while `tool` prints, in its tip frame: [0] is the tool's own
  //! nozzle (cut at the tip clearance), then the rest of the carriage, idle nozzles raised.
  const std::vector<HeadShape>& head_parts(int tool) const { return tools_[std::size_t(tool)].parts; }
  //! Those parts inflated by inflation_levels()[level].
  const std::vector<HeadShape>& inflated_parts(int tool, std::size_t level) const {
    return tools_[std::size_t(tool)].inflated[level];
  }
  std::size_t tool_count() const { return tools_.size(); }
  //! Tool 0's nozzle, and the same inflated by the coarsest sweep inflation.
  const HeadShape& head() const { return tools_.front().parts.front(); }
  const HeadShape& swept_head() const { return tools_.front().inflated.front().front(); }
  //! Inflation levels of the adaptive sweep: sweep_inflation_mm halved down to the minimum.
  const std::vector<double>& inflation_levels() const { return levels_; }
  //! The finest level whose inflation covers `inflation_mm`; none when it exceeds the coarsest.
  std::optional<std::size_t> level_for(double inflation_mm) const;
  const std::vector<Bead>& beads() const { return beads_; }  //!< sorted by order
  //! Platform and table parts, part frame.
  const std::vector<std::array<Vec3, 3>>& platform() const { return platform_; }
  //! Machine parts fixed in the frame, machine frame.
  const std::vector<std::array<Vec3, 3>>& frame_parts() const { return frame_; }
  const CollisionSettings& settings() const { return settings_; }
  std::size_t layer_count() const { return layer_first_id_.size(); }
  //! Layer of a waypoint id (print order).
  std::uint32_t layer_of(std::size_t id) const;

  //! The head's frame (tip at the active tool's tip) in the part frame.
  Eigen::Isometry3d head_to_part(const AxisConfig& q, int tool) const;
  //! The same frame in the machine frame, where the fixed parts are.
  Eigen::Isometry3d head_to_machine(const AxisConfig& q, int tool) const;
  //! Bound D on how far the (swept) head moves relative to the part, and relative to the machine
  //! frame when parts are fixed there, along the straight machine move from `from` to `to`
  //! (continuous axes take the shorter way) [mm]: at every pose of the move each head point is
  //! within D / 2 of its place at the middle pose. With `part`, the bound for that part of
  //! head_parts(tool) alone: a nozzle near its tip moves far less than the idle one beside it.
  double motion_bound_mm(const AxisConfig& from, const AxisConfig& to, int tool,
                         std::optional<std::size_t> part = std::nullopt) const;

  //! The sweep of that move, cut by bisection. The poses of an interval with motion bound D lie
  //! within D / 2 of its middle pose. An interval with D / 2 within the coarsest inflation level
  //! is a leaf: `leaf_free(mid, level)` decides the head inflated by the finest level covering
  //! D / 2 at the middle pose. A colliding leaf above the finest level is halved again, so a move
  //! counts as colliding only where it passes within the finest inflation of material, or when it
  //! needs more than max_substeps leaves (or four times as many intervals). Intervals are visited
  //! level by level, so coarse probes come before fine leaves. `interval_test(mid, D)` may settle a
  //! longer interval whole: free when the head at every pose inside (within D / 2 of its place at
  //! `mid`) is free; colliding when the head at some pose of the move collides. With `part`, the
  //! bounds are that part's alone, and the tests must test that part alone.
  enum class Interval { unknown, free, colliding };
  //! An interval's bound D, and its shares relative to the part: a point p of the swept part
  //! (tip frame) stays within (tip_mm + turns_rad |p|) / 2 of its place at the middle pose; D is
  //! at least tip_mm + turns_rad times the farthest |p|.
  struct MotionBound {
    double mm = 0.0;
    double tip_mm = 0.0;
    double turns_rad = 0.0;
  };
  using IntervalTest = std::function<Interval(const AxisConfig& mid, const MotionBound& bound)>;
  using LeafTest = std::function<bool(const AxisConfig& q, std::size_t level)>;
  bool sweep_free(const AxisConfig& from, const AxisConfig& to, int tool, const IntervalTest& interval_test,
                  const LeafTest& leaf_free, std::optional<std::size_t> part = std::nullopt) const;
  //! The leaf poses of that bisection (level by level). Empty when the move counts as colliding.
  std::vector<AxisConfig> substeps(const AxisConfig& from, const AxisConfig& to, int tool) const;
  //! `to` with continuous axes unwrapped next to `from`.
  AxisConfig unwrap_to(const AxisConfig& from, const AxisConfig& to) const;

 private:
  const MachineProfile& profile_;
  KinematicChain chain_;
  CollisionSettings settings_;
  struct ToolHead {
    std::vector<HeadShape> parts;
    std::vector<std::vector<HeadShape>> inflated;  //!< per level, per part
    double reach_mm = 0.0;                         //!< farthest point of the swept parts from the tip
  };
  //! The farthest a point of the swept part (all of them without one) gets from the tool's tip.
  double reach_mm(int tool, std::optional<std::size_t> part) const;
  std::vector<ToolHead> tools_;
  std::vector<double> levels_;
  std::vector<Bead> beads_;
  std::vector<std::array<Vec3, 3>> platform_;
  std::vector<std::array<Vec3, 3>> frame_;
  std::vector<std::size_t> layer_first_id_;
  //! Rotary axes from the one nearest the head out (the order their rotations act on a head point
  //! on its way to the part frame), and whether the linear axes act before each.
  std::array<std::size_t, 2> inner_first_{0, 1};
  std::array<bool, 2> linear_inside_{true, true};

  //! A pose with its tip in the part and machine frames and, per rotary axis, the tip's distance
  //! from that axis, measured in the frame that axis turns about.
  struct SweepEnd {
    AxisConfig q;
    double reach_mm = 0.0;  //!< of the swept parts, from the tip
    Vec3 tip_part_mm = Vec3::Zero();
    Vec3 tip_machine_mm = Vec3::Zero();
    std::array<double, 2> axis_distance_mm{0.0, 0.0};
  };
  SweepEnd sweep_end(const AxisConfig& q, int tool, double reach_mm) const;
  MotionBound bound_between(const SweepEnd& a, const SweepEnd& b) const;
  void add_table_mesh(const TriangleMesh& mesh);
  void add_layer(const Layer& layer);
};


//! True when the head's bounding sphere or a face plane of the head separates the bead (given in
//! the head frame): a cheap proof of freedom that spares the exact test.
bool bead_separated(const HeadShape& head, const Bead& local);

//! True when a face plane of the polytope, pushed out by `grow_mm`, has the whole bead (in the
//! polytope's frame) beyond it: the bead misses the polytope grown by a ball of that radius.
bool beyond_a_face(const ConvexPolytope& poly, const Bead& local, double grow_mm = 0.0);

//! True when one of the bead's own directions (its rectangle's normal, across and along its
//! mid-line) separates it from the polytope grown by `grow_mm`: a head tilted over a layer has no
//! face plane that clears the flat bead beneath it, but the layer's normal does.
bool beyond_its_faces(const ConvexPolytope& poly, const Bead& local, double grow_mm = 0.0);

//! Exact: whether the polytope and the bead share a point.
bool bead_intersects(const ConvexPolytope& poly, const Bead& local);

//! Exact test of one placed head against given obstacles (head frame -> part frame transform).
bool head_collides(const HeadShape& head, const Eigen::Isometry3d& head_to_part, const std::vector<const Bead*>& beads,
                   const std::vector<const std::array<Vec3, 3>*>& triangles);
//! Deepest penetration of the head into those obstacles [mm] (0 when free). Stops at the first
//! obstacle deeper than `stop_above_mm` and returns its depth. `beads_in_contact`: the caller has
//! already found every bead in contact (the contact search is skipped).
double head_penetration_mm(const HeadShape& head, const Eigen::Isometry3d& head_to_part,
                           const std::vector<const Bead*>& beads,
                           const std::vector<const std::array<Vec3, 3>*>& triangles,
                           double stop_above_mm = std::numeric_limits<double>::infinity(),
                           bool beads_in_contact = false);

}  // namespace maam
