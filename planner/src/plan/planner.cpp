#include "maam/plan/planner.hpp"

#include <algorithm>
#include <cstdint>
#include <limits>
#include <memory>
#include <optional>

#include "maam/machine/feed.hpp"
#include "maam/plan/candidate_graph.hpp"
#include "maam/plan/lazy_path_search.hpp"
#include "maam/plan/travel_check.hpp"
#include "plan/worker_pool.hpp"

namespace maam {

PlannerSettings PlannerSettings::from_profile(const MachineProfile& profile) {
  PlannerSettings s;
  s.singular_angle_rad = profile.singular_angle_rad;
  s.target_speed_mm_s = profile.target_speed_mm_s;
  s.singular_axis_rate = singular_axis_rate_settings(profile, profile.target_speed_mm_s);
  return s;
}

SingularAxisRateSettings singular_axis_rate_settings(const MachineProfile& profile, double target_speed_mm_s) {
  SingularAxisRateSettings s;
  if (!(profile.singular_axis_tolerance_rad > 0.0) || !(target_speed_mm_s > 0.0)) return s;
  // The singular axis turns at most at its top speed while the tip runs at the target speed; a
  // controller that stops after every line that turns it holds a turn of a t^2 / 2 per line.
  const RotaryAxis& axis = profile.rotary[std::size_t(profile.chain().singular_axis())];
  const double v = target_speed_mm_s;
  s.tolerance_rad = profile.singular_axis_tolerance_rad;
  s.max_rad_per_mm = axis.max_speed_rad_s / v;
  if (profile.controller == Controller::linuxcnc) s.max_rad_per_mm2 = axis.max_accel_rad_s2 / (2.0 * v * v);
  return s;
}

namespace {

constexpr double kAngleEps = 1e-9;

//! Everything about the machine the planner needs per waypoint, derived once.
class MachineModel {
 public:
  MachineModel(const MachineProfile& profile) : profile_(profile), chain_(profile.chain()) {
    for (int i = 0; i < 2; ++i) continuous_[std::size_t(i)] = profile.rotary[std::size_t(i)].continuous;
  }

  const KinematicChain& chain() const { return chain_; }
  const std::array<bool, 2>& continuous() const { return continuous_; }
  const MachineProfile& profile() const { return profile_; }

  //! Every in-range representative of the IK solutions of `n` at `p` for `tool`.
  void candidates(const Vec3& p, const Vec3& n, int tool, double hint_rad, int variant,
                  CandidateColumn& out) const {
    constexpr int kMaxTurns = 8;  // representatives of one angle inside a limited range
    const OrientationSolutions s = chain_.inverse_orientation(n, hint_rad);
    for (int k = 0; k < s.count; ++k) {
      std::array<std::array<double, kMaxTurns>, 2> values{};
      std::array<int, 2> count{0, 0};
      for (std::size_t a = 0; a < 2; ++a) {
        const RotaryAxis& axis = profile_.rotary[a];
        const double v = s.rotary_rad[std::size_t(k)][a];
        if (axis.continuous) {
          values[a][0] = v;
          count[a] = 1;
          continue;
        }
        // Limited axes: every turn of the principal value that lies in the range.
        const double first = v - 2.0 * kPi * std::ceil((v - axis.min_rad) / (2.0 * kPi) - kAngleEps);
        for (double x = first; x <= axis.max_rad + kAngleEps && count[a] < kMaxTurns; x += 2.0 * kPi)
          if (x >= axis.min_rad - kAngleEps) values[a][std::size_t(count[a]++)] = std::clamp(x, axis.min_rad, axis.max_rad);
      }
      for (int i0 = 0; i0 < count[0]; ++i0)
        for (int i1 = 0; i1 < count[1]; ++i1) {
          const std::array<double, 2> r{values[0][std::size_t(i0)], values[1][std::size_t(i1)]};
          const Vec3 xyz = chain_.linear_for(p, r, tool_offset(tool));
          if (!linear_in_range(xyz)) continue;
          out.push_back({r, xyz, variant});
        }
    }
  }

  bool linear_in_range(const Vec3& xyz) const { return profile_.linear_in_range(xyz); }

  const Vec3& tool_offset(int tool) const { return profile_.tools[std::size_t(tool)].offset_mm; }

  AxisConfig config(const Vec3& p, const std::array<double, 2>& rotary, int tool) const {
    AxisConfig q;
    q.rotary_rad = rotary;
    q.linear_mm = chain_.linear_for(p, rotary, tool_offset(tool));
    return q;
  }

  //! Continuous axes take the turn nearest `previous`; limited axes keep their absolute value.
  std::array<double, 2> unwrap(const std::array<double, 2>& r, const std::array<double, 2>& previous) const {
    return unwrap_rotary(r, previous, continuous_);
  }

 private:
  const MachineProfile& profile_;
  KinematicChain chain_;
  std::array<bool, 2> continuous_{};
};

//! Poses or sweeps checked per batch of the lazy search: enough to keep the cores busy between
//! hand-overs, few enough that little is checked past a failure. Fixed, so which checks run does
//! not depend on the thread count.
constexpr std::size_t kCheckBatch = 128;

class Planner {
 public:
  Planner(const PrintJob& job, const MachineProfile& profile, const PlannerSettings& settings)
      : job_(job), model_(profile), settings_(settings), machine_rotary_(settings.start_rotary_rad) {
    if (settings.validity && !settings.parallel_checkers.empty()) {
      pool_ = std::make_unique<WorkerPool>(settings.parallel_checkers.size());
      for_each_ = [this](std::size_t count, const std::function<void(std::size_t)>& body) { pool_->run(count, body); };
    }
  }

  PlanResult run() {
    result_.summary.collision.enabled = settings_.validity != nullptr;
    result_.trajectory.layer_names.reserve(job_.layers.size());
    for (const Layer& layer : job_.layers) result_.trajectory.layer_names.push_back(layer.name);
    std::size_t done = 0;
    for (std::size_t l = 0; l < job_.layers.size(); ++l) {
      const Layer& layer = job_.layers[l];
      const int tool = layer.support ? model_.profile().support_tool : 0;
      for (std::size_t t = 0; t < layer.toolpaths.size(); ++t) {
        check_deadline(settings_.deadline, "a toolpath");
        ++result_.summary.toolpaths;
        const std::size_t first_path = result_.trajectory.paths.size();
        plan_toolpath(l, t, layer.toolpaths[t], tool);
        if (settings_.motion && settings_.check_travels) route_travels(first_path);
        if (settings_.paths_planned) {
          settings_.paths_planned(result_.trajectory.paths);
          result_.trajectory.paths.clear();
        }
        done += layer.toolpaths[t].waypoints.size();
        if (settings_.progress) settings_.progress(done);
      }
    }
    if (settings_.motion && settings_.check_travels && last_end_) check_final_lift();
    return std::move(result_);
  }

 private:
  //! What the planner settled on for one waypoint.
  struct Choice {
    CandidateNode node;                   //!< rotary (not yet unwrapped) and linear axes
    Vec3 orientation = Vec3::UnitZ();     //!< the nozzle axis those rotary values give
  };
  using Choices = std::vector<std::optional<Choice>>;

  void plan_toolpath(std::size_t l, std::size_t t, const Toolpath& path, int tool) {
    const std::size_t n = path.waypoints.size();
    if (n == 0) return;
    std::vector<Vec3> orientation(n);
    for (std::size_t i = 0; i < n; ++i) orientation[i] = path.waypoints[i].orientation.normalized();
    smooth_orientations(orientation, settings_.smoothing);

    const int sa = model_.chain().singular_axis();
    for (std::size_t i = 0; i < n; ++i)
      if (model_.chain().singular_angle(orientation[i]) <= settings_.singular_angle_rad)
        ++result_.summary.singular_waypoints;

    Choices chosen(n);
    if (settings_.strategy == Strategy::baseline) {
      choose_baseline(path, orientation, tool, chosen);
    } else {
      const auto runs = process_singular_runs(orientation, model_.chain(), settings_.singular_angle_rad,
                                              machine_rotary_[std::size_t(sa)]);
      singular_hint_.assign(n, machine_rotary_[std::size_t(sa)]);
      if (settings_.singular_axis_rate.enabled()) {
        std::vector<Vec3> tips(n);
        for (std::size_t i = 0; i < n; ++i) tips[i] = path.waypoints[i].position_mm;
        result_.summary.rate_shaped_waypoints +=
            shape_singular_axis_rate(orientation, tips, model_.chain(), settings_.singular_axis_rate,
                                     machine_rotary_[std::size_t(sa)], singular_hint_);
      }
      std::vector<bool> processed(n, false);
      for (const SingularRun& run : runs) {
        result_.summary.singular_runs.push_back(
            {l, path.waypoints[run.first].id, path.waypoints[run.last].id, run.kind});
        for (std::size_t k = run.first; k <= run.last; ++k) processed[k] = true;
      }
      choose_shortest_path(l, path, orientation, processed, tool, chosen);
    }
    emit(l, t, path, tool, chosen);
  }

  //! Shortest path over the IK candidates, per stretch of reachable waypoints.
  void choose_shortest_path(std::size_t l, const Toolpath& path, const std::vector<Vec3>& orientation,
                            const std::vector<bool>& processed, int tool, Choices& chosen) {
    const std::size_t n = path.waypoints.size();
    fill_columns(path, orientation, tool);
    std::array<double, 2> start = machine_rotary_;
    for (std::size_t i = 0; i < n;) {
      if (columns_[i].empty()) {
        if (!skipped_[i])
          not_printed(path.waypoints[i], "unreachable: no IK solution of its orientation lies within the axis ranges");
        ++i;
        continue;
      }
      std::size_t end = i;
      while (end < n && !columns_[end].empty()) ++end;
      const std::span<const CandidateColumn> stretch(columns_.data() + i, end - i);
      std::vector<int> picks;
      if (settings_.validity) {
        std::optional<std::vector<int>> found = checked_stretch_path(l, path, processed, tool, i, stretch, start);
        if (!found) continue;  // a column changed: the stretch is searched again
        picks = std::move(*found);
      } else {
        picks = shortest_path(stretch, start, model_.continuous());
      }
      for (std::size_t k = i; k < end; ++k) {
        const CandidateNode& node = stretch[k - i][std::size_t(picks[k - i])];
        chosen[k] = Choice{node, directions_[k][std::size_t(node.variant)]};
      }
      start = chosen[end - 1]->node.rotary_rad;
      i = end;
    }
  }

  //! Every waypoint's IK candidates for its own orientation, in the scratch columns.
  void fill_columns(const Toolpath& path, const std::vector<Vec3>& orientation, int tool) {
    const std::size_t n = path.waypoints.size();
    if (columns_.size() < n) columns_.resize(n);  // reused across toolpaths: no allocation per waypoint
    if (directions_.size() < n) directions_.resize(n);
    skipped_.assign(n, false);
    force_break_.assign(n, false);
    edge_widened_.assign(n, false);
    if (node_free_.size() < n) node_free_.resize(n);
    if (edge_known_.size() < n) edge_known_.resize(n);
    for (std::size_t i = 0; i < n; ++i) {
      CandidateColumn& column = columns_[i];
      column.clear();
      directions_[i].assign(1, orientation[i]);
      model_.candidates(path.waypoints[i].position_mm, orientation[i], tool, singular_hint_[i], 0, column);
      node_free_[i].assign(column.size(), -1);
      edge_known_[i].clear();
      result_.summary.nodes += column.size();
    }
  }

  //! The shortest collision-free path over the stretch of columns starting at waypoint `first`.
  //! Poses and sweeps are checked lazily, on the paths the search tries: the other IK branch of a
  //! waypoint is rarely looked at. Empty when a waypoint had no free pose and its column was
  //! replaced by orientation variants (or emptied): the caller searches again.
  std::optional<std::vector<int>> checked_stretch_path(std::size_t l, const Toolpath& path,
                                                       const std::vector<bool>& processed, int tool, std::size_t first,
                                                       std::span<const CandidateColumn> stretch,
                                                       const std::array<double, 2>& start) {
    // The search numbers its columns from the stretch's first.
    const NodeFilter node_ok = [&](std::size_t column, std::size_t node) {
      const std::size_t k = first + column;
      signed char& known = node_free_[k][node];
      if (known < 0) known = validity().is_valid(pose(path.waypoints[k], columns_[k][node], tool)) ? 1 : 0;
      return known == 1;
    };
    const EdgeFilter edge_ok = [&](std::size_t column, std::size_t a, std::size_t b) {
      const std::size_t k = first + column;
      const MotionValidator* motion = this->motion();
      if (!motion) return true;
      // A stretch searched again (after a column got variants) asks about the same moves.
      std::vector<KnownEdge>& known = edge_known_[k];
      for (const KnownEdge& e : known)
        if (e.from == a && e.to == b) return e.free;
      const bool free = motion->check_motion(pose(path.waypoints[k], columns_[k][a], tool),
                                             pose(path.waypoints[k + 1], columns_[k + 1][b], tool));
      known.push_back({std::uint32_t(a), std::uint32_t(b), free});
      return free;
    };
    LazyPathResult found = lazy_shortest_path(stretch, start, model_.continuous(), node_ok, edge_ok, for_each_, kCheckBatch);
    if (found.no_free_node) {
      // Every pose of this waypoint collides: its column becomes the free variants (or the
      // least-penetrating pose, or nothing when skipped).
      const std::size_t k = first + *found.no_free_node;
      resolve_collision(l, path.waypoints[k], processed[k], tool, CandidateColumn(columns_[k]), k);
      node_free_[k].assign(columns_[k].size(), 1);  // free variants, or the pose settled for
      return std::nullopt;
    }
    if (found.edges_blocked && settings_.variants.widen_blocked_moves &&
        widen_blocked_ends(path, processed, tool, first, found.failing_edges))
      return std::nullopt;  // the ends of the blocked moves have more orientations now
    if (found.edges_blocked) {
      // No chain of free edges: keep every waypoint, take the shortest path over the free
      // poses, and break the toolpath at each colliding edge (the head reorients off the part
      // during the travel).
      ++result_.summary.collision.edge_fallbacks;
      for (const std::size_t c : found.failing_edges) {
        force_break_[first + c] = true;
        ++result_.summary.collision.breaks_for_collision;
      }
    }
    return std::move(found.picks);
  }

  //! The waypoint's own orientation collides: draw variants on a spherical cap around it, widen
  //! the cap while none is free, and fall back to the least-penetrating pose (or skip) when none is.
  void resolve_collision(std::size_t l, const Waypoint& w, bool processed, int tool, const CandidateColumn& own,
                         std::size_t i) {
    CollisionSummary& summary = result_.summary.collision;
    ++summary.waypoints_colliding;
    summary.needing_variants.push_back({l, w.id});
    columns_[i].clear();
    // Its candidates are numbered anew: what was known about the moves into and out of it is not.
    edge_known_[i].clear();
    if (i > 0) edge_known_[i - 1].clear();
    // Depths are costly and only matter when no variant is free: the colliding candidates are
    // collected now (the waypoint's own poses first) and ranked at the end.
    CandidateColumn colliding(own.begin(), own.end());
    if (i > 0) try_neighbour_variants(w, tool, i, i - 1);
    draw_cap_variants(w, processed, tool, i, colliding);
    if (!columns_[i].empty()) {
      ++summary.waypoints_freed;
      return;
    }
    settle_unavoidable(l, w, tool, i, colliding);
  }

  //! Free poses at both ends of a move that collides in every pairing: the two waypoints get free
  //! orientation variants near their own (the neighbours' first, then one round on a small cap),
  //! once each, so the search may find a chain the head sweeps free before a break is needed.
  //! Whether any waypoint got one.
  bool widen_blocked_ends(const Toolpath& path, const std::vector<bool>& processed, int tool, std::size_t first,
                          const std::vector<std::size_t>& failing_edges) {
    bool widened = false;
    for (const std::size_t c : failing_edges)
      for (const std::size_t k : {first + c - 1, first + c}) {
        if (edge_widened_[k]) continue;
        edge_widened_[k] = true;
        const std::size_t before = columns_[k].size();
        if (k > 0) try_neighbour_variants(path.waypoints[k], tool, k, k - 1);
        if (k + 1 < path.waypoints.size()) try_neighbour_variants(path.waypoints[k], tool, k, k + 1);
        draw_near_variants(path.waypoints[k], processed[k], tool, k);
        if (columns_[k].size() == before) continue;
        node_free_[k].resize(columns_[k].size(), 1);  // add_variants keeps only free candidates
        ++result_.summary.collision.waypoints_widened_for_moves;
        widened = true;
      }
    return widened;
  }

  //! One round of directions on a small cap around the waypoint's orientation, kept beside its
  //! own candidates: what turns a blocked move free is a small change of tilt, not a large one.
  void draw_near_variants(const Waypoint& w, bool processed, int tool, std::size_t i) {
    const auto& vs = settings_.variants;
    const double beta = processed ? vs.singular_cap_rad : std::min(vs.cap_rad, vs.move_cap_rad);
    const double cos_beta = std::cos(beta);
    std::vector<Vec3> drawn;
    for (int k = 0; k < vs.count; ++k) {
      // Draws of their own (another stream than the colliding pose's rounds).
      const std::uint64_t h = mix(~vs.seed ^ mix(std::uint64_t(w.id) * 0x9E3779B97F4A7C15ull + std::uint64_t(k)));
      const Vec3 v = cap_direction(directions_[i][0], cos_beta, h);
      if (model_.chain().singular_angle(v) <= settings_.singular_angle_rad) continue;
      ++result_.summary.collision.variants_drawn;
      drawn.push_back(v);
    }
    add_variants(w, drawn, tool, i, nullptr);
  }

  //! The free variants of a neighbour (`from`, the waypoint before for a colliding pose) come
  //! first: neighbours that share an orientation keep the edges between them short, and short
  //! sweeps stay free where random draws jump.
  void try_neighbour_variants(const Waypoint& w, int tool, std::size_t i, std::size_t from) {
    const std::vector<Vec3>& dirs = directions_[i];
    std::vector<Vec3> taken;
    const auto known = [](const auto& list, std::size_t from_index, const Vec3& v) {
      return std::any_of(list.begin() + std::ptrdiff_t(from_index), list.end(),
                         [&](const Vec3& d) { return (d - v).squaredNorm() < 1e-24; });
    };
    for (const CandidateNode& other : columns_[from]) {
      if (other.variant == 0) continue;
      const Vec3 v = directions_[from][std::size_t(other.variant)];
      if (!known(dirs, 1, v) && !known(taken, 0, v)) taken.push_back(v);
    }
    add_variants(w, taken, tool, i, nullptr);
  }

  //! Rounds of random directions on a cap around the waypoint's orientation, the cap widening each
  //! round, until one round yields a free pose (or the rounds run out).
  void draw_cap_variants(const Waypoint& w, bool processed, int tool, std::size_t i, CandidateColumn& colliding) {
    const auto& vs = settings_.variants;
    CollisionSummary& summary = result_.summary.collision;
    double beta = processed ? vs.singular_cap_rad : vs.cap_rad;
    for (int round = 0; round < vs.max_rounds && columns_[i].empty(); ++round, beta *= vs.widen) {
      ++summary.variant_rounds;
      const double cos_beta = std::cos(std::min(beta, kPi));
      std::vector<Vec3> drawn;
      for (int k = 0; k < vs.count; ++k) {
        const std::uint64_t h = mix(vs.seed ^ mix(std::uint64_t(w.id) * 0x9E3779B97F4A7C15ull + std::uint64_t(round) * 131u + std::uint64_t(k)));
        const Vec3 v = cap_direction(directions_[i][0], cos_beta, h);
        if (model_.chain().singular_angle(v) <= settings_.singular_angle_rad) continue;
        ++summary.variants_drawn;
        drawn.push_back(v);
      }
      add_variants(w, drawn, tool, i, &colliding);
    }
  }

  //! The directions become the next variants of waypoint i, in order: their free IK candidates
  //! join the column, the colliding ones `colliding` (when given). Their poses are checked spread
  //! over the cores; what joins where does not depend on how many there are.
  void add_variants(const Waypoint& w, const std::vector<Vec3>& directions, int tool, std::size_t i,
                    CandidateColumn* colliding) {
    std::vector<Vec3>& dirs = directions_[i];
    const int sa = model_.chain().singular_axis();
    variant_scratch_.clear();
    for (const Vec3& v : directions) {
      model_.candidates(w.position_mm, v, tool, machine_rotary_[std::size_t(sa)], int(dirs.size()), variant_scratch_);
      dirs.push_back(v);
    }
    variant_free_.assign(variant_scratch_.size(), 0);
    const auto check = [&](std::size_t k) {
      variant_free_[k] = validity().is_valid(pose(w, variant_scratch_[k], tool)) ? 1 : 0;
    };
    if (for_each_) for_each_(variant_scratch_.size(), check);
    else for (std::size_t k = 0; k < variant_scratch_.size(); ++k) check(k);
    for (std::size_t k = 0; k < variant_scratch_.size(); ++k) {
      if (variant_free_[k]) columns_[i].push_back(variant_scratch_[k]);
      else if (colliding) colliding->push_back(variant_scratch_[k]);
    }
  }

  //! No variant is free: the least-penetrating candidate is printed, or the waypoint is left out
  //! when the settings ask; either way it is reported.
  void settle_unavoidable(std::size_t l, const Waypoint& w, int tool, std::size_t i, const CandidateColumn& colliding) {
    const auto& vs = settings_.variants;
    double best_depth = std::numeric_limits<double>::infinity();
    std::optional<CandidateNode> best;
    // Branch and bound: a candidate is dropped as soon as it is known to go deeper than the best
    // so far (the waypoint's own poses, first in the list, usually set a low bound).
    for (const CandidateNode& node : colliding) {
      const double depth = settings_.validity->penetration_mm(pose(w, node, tool), best_depth);
      if (depth < best_depth) best_depth = depth, best = node;
    }
    result_.summary.collision.unavoidable.push_back({l, w.id, best ? best_depth : 0.0, vs.skip_unavoidable || !best});
    if (vs.skip_unavoidable || !best) {
      skipped_[i] = true;
      not_printed(w, "collision unavoidable: no free orientation variant (skipped as the settings ask)");
      return;
    }
    columns_[i].push_back(*best);
  }

  //! The direction draw `h` gives on the cap n'.n >= cos_beta, uniform in area.
  static Vec3 cap_direction(const Vec3& n, double cos_beta, std::uint64_t h) {
    const Vec3 e1 = (std::abs(n.x()) < 0.9 ? n.cross(Vec3::UnitX()) : n.cross(Vec3::UnitY())).normalized();
    const Vec3 e2 = n.cross(e1);
    const double u1 = double(h >> 11) * 0x1.0p-53;
    const double u2 = double(mix(h) >> 11) * 0x1.0p-53;
    const double cos_t = 1.0 - u1 * (1.0 - cos_beta);
    const double sin_t = std::sqrt(std::max(0.0, 1.0 - cos_t * cos_t));
    const double phi = 2.0 * kPi * u2;
    return (cos_t * n + sin_t * (std::cos(phi) * e1 + std::sin(phi) * e2)).normalized();
  }

  static std::uint64_t mix(std::uint64_t x) {  // splitmix64 finaliser: platform-independent draws
    x += 0x9E3779B97F4A7C15ull;
    x = (x ^ (x >> 30)) * 0xBF58476D1CE4E5B9ull;
    x = (x ^ (x >> 27)) * 0x94D049BB133111EBull;
    return x ^ (x >> 31);
  }

  //! The checkers of the thread asking: the pool's helpers have their own.
  const ValidityChecker& validity() const {
    const std::size_t w = WorkerPool::worker();
    return w == 0 ? *settings_.validity : *settings_.parallel_checkers[w - 1].first;
  }
  const MotionValidator* motion() const {
    const std::size_t w = WorkerPool::worker();
    return w == 0 ? settings_.motion : settings_.parallel_checkers[w - 1].second;
  }

  CandidatePose pose(const Waypoint& w, const CandidateNode& node, int tool) const {
    AxisConfig q;
    q.linear_mm = node.linear_mm;
    q.rotary_rad = node.rotary_rad;
    return {&w, q, tool};
  }

  //! The comparison strategy: canonical IK, B and C held inside singular regions.
  void choose_baseline(const Toolpath& path, const std::vector<Vec3>& orientation, int tool, Choices& chosen) {
    const std::size_t n = path.waypoints.size();
    const KinematicChain& chain = model_.chain();
    const int sa = chain.singular_axis();
    std::vector<bool> singular(n);
    std::optional<std::size_t> first_regular;
    for (std::size_t i = 0; i < n; ++i) {
      singular[i] = chain.singular_angle(orientation[i]) <= settings_.singular_angle_rad;
      if (!singular[i] && !first_regular) first_regular = i;
    }
    std::array<double, 2> previous = machine_rotary_;
    if (first_regular)
      previous = model_.unwrap(canonical_solution(chain, orientation[*first_regular], previous[std::size_t(sa)]),
                               previous);
    CandidateColumn column;
    for (std::size_t i = 0; i < n; ++i) {
      std::array<double, 2> r = previous;  // held inside singular regions
      if (!singular[i]) r = model_.unwrap(canonical_solution(chain, orientation[i], previous[std::size_t(sa)]), previous);
      const Vec3 held = chain.orientation(r);
      column.clear();
      model_.candidates(path.waypoints[i].position_mm, held, tool, r[std::size_t(sa)], 0, column);
      // Keep the held/canonical solution when it is in range, else any in-range one.
      const CandidateNode* pick = nullptr;
      for (const CandidateNode& node : column)
        if (rotary_distance(node.rotary_rad, r, model_.continuous()) < 1e-9) pick = &node;
      if (!pick && !column.empty()) pick = &column.front();
      if (!pick) {
        not_printed(path.waypoints[i], "unreachable: no IK solution of its orientation lies within the axis ranges");
        continue;
      }
      chosen[i] = Choice{*pick, held};
      previous = model_.unwrap(pick->rotary_rad, previous);
    }
  }

  //! Turns the chosen configurations into trajectory paths, breaking where the axes cannot keep the
  //! tip inside the speed band (singularity-aware), at large orientation jumps (baseline), or where
  //! the search found the edge colliding (a forced break).
  void emit(std::size_t l, std::size_t t, const Toolpath& path, int tool, const Choices& chosen) {
    const MachineProfile& profile = model_.profile();
    const double v_target = settings_.target_speed_mm_s;
    TrajectoryPath* current = nullptr;
    for (std::size_t i = 0; i < path.waypoints.size(); ++i) {
      if (!chosen[i]) {
        current = nullptr;  // the next reachable waypoint starts a new path after a travel
        continue;
      }
      const Waypoint& w = path.waypoints[i];
      const Choice& c = *chosen[i];
      AxisConfig q;
      q.linear_mm = c.node.linear_mm;
      if (!current) {
        q.rotary_rad = model_.unwrap(c.node.rotary_rad, machine_rotary_);
        current = &start_path(l, t, tool, false, path.waypoints.size() - i);
        push(*current, w, q, c.orientation);
        ++result_.summary.waypoints_planned;
        continue;
      }
      const TrajectoryPoint prev = current->points.back();  // copied: a break appends a new path
      q.rotary_rad = model_.unwrap(c.node.rotary_rad, prev.axes.rotary_rad);
      const double length = (w.position_mm - prev.waypoint.position_mm).norm();
      const double time = segment_time_s(prev.axes, q, length, v_target, profile);
      const double speed = time > 0.0 ? length / time : v_target;
      const bool forced = i < force_break_.size() && force_break_[i];
      if (forced || needs_break(prev, c, speed)) {
        result_.summary.breaks.push_back({l, prev.waypoint.id, speed});
        const std::array<double, 2> r_resume =
            checked_resume(prev, w, q, forced ? q.rotary_rad : resume_rotary(prev, q, length, tool), i, l, tool, forced);
        AxisConfig resume;
        resume.rotary_rad = r_resume;
        resume.linear_mm = model_.chain().linear_for(prev.waypoint.position_mm, r_resume, model_.tool_offset(tool));
        current = &start_path(l, t, tool, true, path.waypoints.size() - i + 1);
        push(*current, path.waypoints[i - 1], resume, model_.chain().orientation(r_resume));
      }
      push(*current, w, q, c.orientation);
      ++result_.summary.waypoints_planned;
    }
  }

  TrajectoryPath& start_path(std::size_t l, std::size_t t, int tool, bool after_break, std::size_t points) {
    TrajectoryPath& path = result_.trajectory.paths.emplace_back(TrajectoryPath{l, t, tool, after_break, {}, {}});
    path.points.reserve(points);
    return path;
  }

  void push(TrajectoryPath& path, const Waypoint& w, const AxisConfig& q, const Vec3& n) {
    TrajectoryPoint point;
    point.waypoint = w;
    point.waypoint.orientation = n;
    point.axes = q;
    path.points.push_back(point);
    machine_rotary_ = q.rotary_rad;
  }

  //! A break for speed: the segment into `c` is too slow (singularity-aware) or turns the nozzle
  //! too far (baseline).
  bool needs_break(const TrajectoryPoint& prev, const Choice& c, double speed) const {
    if (settings_.strategy == Strategy::baseline) {
      const double turn = std::acos(std::clamp(prev.waypoint.orientation.dot(c.orientation), -1.0, 1.0));
      return turn > settings_.baseline_break_angle_rad;
    }
    return speed < model_.profile().tip_speed_min_mm_s * (1.0 + settings_.break_margin);
  }

  //! Where a break resumes: in `preferred` (a collision break: the arrival's rotary pose, so the
  //! segment is printed without turning; a speed break: resume_rotary's) when that pose and the
  //! resumed segment are free; else in the nearest free candidate of the two waypoints' columns
  //! that keeps the tip inside the band; only when none is free the collision is printed and
  //! counted.
  std::array<double, 2> checked_resume(const TrajectoryPoint& prev, const Waypoint& w, const AxisConfig& q,
                                       const std::array<double, 2>& preferred, std::size_t i, std::size_t layer,
                                       int tool, bool for_collision) {
    if (!settings_.validity) return preferred;
    const MachineProfile& profile = model_.profile();
    const double length = (w.position_mm - prev.waypoint.position_mm).norm();
    auto free_resume = [&](const std::array<double, 2>& rotary) {
      AxisConfig r;
      r.rotary_rad = rotary;
      r.linear_mm = model_.chain().linear_for(prev.waypoint.position_mm, rotary, model_.tool_offset(tool));
      if (!model_.linear_in_range(r.linear_mm)) return false;
      // The resumed segment turns from r to q: it must still hold the tip inside the band.
      const double time = segment_time_s(r, q, length, settings_.target_speed_mm_s, profile);
      if (time > 0.0 && length / time < profile.tip_speed_min_mm_s * (1.0 + settings_.break_margin)) return false;
      return settings_.validity->is_valid({&prev.waypoint, r, tool}) &&
             (!settings_.motion || settings_.motion->check_motion({&prev.waypoint, r, tool}, {&w, q, tool}));
    };
    if (free_resume(preferred)) return preferred;
    std::vector<std::array<double, 2>> options;
    for (const std::size_t k : {i, i - 1})
      if (k < columns_.size())
        for (const CandidateNode& node : columns_[k]) options.push_back(model_.unwrap(node.rotary_rad, q.rotary_rad));
    std::stable_sort(options.begin(), options.end(), [&](const auto& x, const auto& y) {
      return rotary_distance(x, q.rotary_rad, model_.continuous()) < rotary_distance(y, q.rotary_rad, model_.continuous());
    });
    const auto found = std::find_if(options.begin(), options.end(), free_resume);
    CollisionSummary& cs = result_.summary.collision;
    if (found == options.end()) {
      ++cs.colliding_edges_printed;
      cs.colliding_edges.push_back({layer, w.id});
      return preferred;
    }
    ++(for_collision ? cs.resumes_moved : cs.speed_resumes_moved);
    return *found;
  }

  //! Each new path's travel, from the previous path's end, checked against the material printed
  //! before the path; where the profile's route collides, the first free one of travel_reroutes
  //! is taken, and where none is free the profile's is printed and reported.
  void route_travels(std::size_t first) {
    auto& paths = result_.trajectory.paths;
    for (std::size_t k = first; k < paths.size(); ++k) {
      TrajectoryPath& path = paths[k];
      if (path.points.empty()) continue;
      path.arrival = last_end_ ? route_travel(*last_end_, last_tool_, path) : route_first_arrival(path);
      last_end_ = path.points.back();
      last_tool_ = path.tool;
    }
  }

  TravelRoute route_travel(const TrajectoryPoint& from, int from_tool, const TrajectoryPath& to) {
    CollisionSummary& cs = result_.summary.collision;
    ++cs.travels_checked;
    const TrajectoryPoint& start = to.points.front();
    const KinematicChain& chain = model_.chain();
    const MachineProfile& profile = model_.profile();
    // Every move is checked against what is printed before the path's first waypoint.
    const MotionValidator& motion = *settings_.motion;
    if (travel_free(motion, start.waypoint, from.axes, from_tool,
                    travel_poses(chain, profile, from.axes, from_tool, start.axes, to.tool, TravelRoute{})))
      return {};
    ++cs.travels_colliding;
    // From or into a colliding pose (reported as such) no route is free.
    if (!settings_.validity->is_valid({&start.waypoint, from.axes, from_tool}) ||
        !settings_.validity->is_valid({&start.waypoint, start.axes, to.tool})) {
      ++cs.travels_at_colliding_poses;
      return {};
    }
    if (const auto route = free_reroute(motion, start.waypoint, chain, profile, from.axes, from_tool, start.axes, to.tool)) {
      ++cs.travels_rerouted;
      return *route;
    }
    cs.travels_unavoidable.push_back({to.layer, start.waypoint.id});
    return {};
  }

  //! The first path's arrival as the writer makes it, from the zero pose it starts at with the
  //! path's tool selected. Its first move leaves wherever the start code left the machine, which
  //! the plan does not know: the moves from the pose it reaches on are checked, and re-routed as
  //! a travel's are.
  TravelRoute route_first_arrival(const TrajectoryPath& to) {
    CollisionSummary& cs = result_.summary.collision;
    cs.first_arrival_checked = true;
    const TrajectoryPoint& start = to.points.front();
    const KinematicChain& chain = model_.chain();
    const MachineProfile& profile = model_.profile();
    const auto route_free = [&](const TravelRoute& route, const MachineProfile* ranges) {
      const std::vector<TravelPose> poses = arrival_poses(chain, profile, AxisConfig{}, to.tool, start.axes, to.tool, route);
      if (ranges && !ranges->linear_in_range(poses.front().axes.linear_mm)) return false;
      return travel_free(*settings_.motion, start.waypoint, poses.front().axes, to.tool,
                         std::vector<TravelPose>(poses.begin() + 1, poses.end()), ranges);
    };
    if (route_free(TravelRoute{}, nullptr)) return {};
    cs.first_arrival_colliding = true;
    // Into a colliding start (reported as such) no route is free.
    if (!settings_.validity->is_valid({&start.waypoint, start.axes, to.tool})) return {};
    for (const TravelRoute& route : travel_reroutes(profile, AxisConfig{}, start.axes))
      if (route_free(route, &profile)) {
        cs.first_arrival_rerouted = true;
        return route;
      }
    return {};
  }

  //! The lift along the nozzle after the last path, against the whole print. It has no other
  //! route (the end code moves on from it): a colliding one is only reported.
  void check_final_lift() {
    CollisionSummary& cs = result_.summary.collision;
    cs.final_lift_checked = true;
    const TravelPose lifted = lifted_pose(model_.chain(), model_.profile(), last_end_->axes, last_tool_, TravelRoute{});
    cs.final_lift_colliding = !travel_free(*settings_.motion, last_end_->waypoint, last_end_->axes, last_tool_, {lifted});
  }

  //! Where the rotary axes restart after a break at `prev`: as close to the arrival as lets the
  //! segment to `next` run at the target speed, or at `next`'s values when even that is too slow.
  std::array<double, 2> resume_rotary(const TrajectoryPoint& prev, const AxisConfig& next, double length,
                                      int tool) const {
    const MachineProfile& profile = model_.profile();
    const double budget_s = length / settings_.target_speed_mm_s;
    std::array<double, 2> r = next.rotary_rad;
    for (std::size_t a = 0; a < 2; ++a) {
      const double allowed = profile.rotary[a].max_speed_rad_s * budget_s;
      const double delta = next.rotary_rad[a] - prev.axes.rotary_rad[a];
      r[a] = next.rotary_rad[a] - std::clamp(delta, -allowed, allowed);
    }
    const AxisConfig q = model_.config(prev.waypoint.position_mm, r, tool);
    const double time = segment_time_s(q, next, length, settings_.target_speed_mm_s, profile);
    if (time > 0.0 && length / time < profile.tip_speed_min_mm_s * (1.0 + settings_.break_margin))
      return next.rotary_rad;
    return r;
  }

  void not_printed(const Waypoint& w, const std::string& reason) {
    result_.summary.not_printed.push_back({std::string(), w.source_line, w.id, reason, w.position_mm});
  }

  const PrintJob& job_;
  MachineModel model_;
  PlannerSettings settings_;
  PlanResult result_;
  std::array<double, 2> machine_rotary_;
  std::optional<TrajectoryPoint> last_end_;  //!< the last planned path's end: the next travel's start
  int last_tool_ = 0;
  std::vector<CandidateColumn> columns_;  //!< scratch, reused across toolpaths
  std::vector<std::vector<Vec3>> directions_;  //!< per waypoint: its orientation, then its variants
  CandidateColumn variant_scratch_;       //!< the IK candidates of the variants being added
  std::vector<signed char> variant_free_;  //!< theirs: filled from several threads
  std::vector<bool> skipped_;             //!< waypoints left out for an unavoidable collision
  //! Per waypoint of the toolpath: the singular axis's value where its nozzle axis leaves it open.
  std::vector<double> singular_hint_;
  std::vector<bool> force_break_;         //!< the edge into this waypoint collides: break before it
  std::vector<bool> edge_widened_;        //!< given variants for a blocked move already
  //! Per waypoint and candidate: -1 not checked yet, 0 colliding, 1 free (or settled for). Chars,
  //! not bools: the checks may fill them from several threads.
  std::vector<std::vector<signed char>> node_free_;
  //! A move checked from waypoint k's candidate `from` to waypoint k + 1's `to`.
  struct KnownEdge {
    std::uint32_t from, to;
    bool free;
  };
  //! Per waypoint k, the moves to k + 1 checked so far; a column's candidates are only ever appended
  //! to, or replaced whole (which forgets its moves). Filled from several threads, one k each.
  std::vector<std::vector<KnownEdge>> edge_known_;
  std::unique_ptr<WorkerPool> pool_;  //!< null without parallel checkers
  ForEach for_each_;
};

}  // namespace

PlanResult plan(const PrintJob& job, const MachineProfile& profile, const PlannerSettings& settings) {
  return Planner(job, profile, settings).run();
}

}  // namespace maam
