// Rewrites the part-frame tool-vector dialect into machine-axis G-code for one profile, one chunk
// at a time, with the state of the earlier chunks. The output does not depend on how the text is
// cut as long as the cuts fall before ';LAYER:' lines or between lines outside extruding runs:
// the planning unit is the stretch from one ';LAYER:' marker to the next (or to a chunk's end),
// and everything a unit's output depends on is the unit itself plus modal state carried in line
// order. docs/plugin.md explains why the engines' chunk orders all satisfy this.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <functional>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "maam/collision/collision_fast.hpp"
#include "maam/collision/collision_model.hpp"
#include "maam/gcode/gcode_move_writer.hpp"
#include "maam/io/toolpath_gcode_reader.hpp"
#include "maam/machine/host_settings.hpp"
#include "maam/machine/machine_profile.hpp"
#include "maam/plan/planner.hpp"

namespace maam {

struct ConverterNote {
  std::size_t line = 0;                   //!< input line, 1-based in the order the text arrived
  std::string message;
};

//! Where a printed segment ends (part frame, as written) and the input line of its move.
struct PrintedEnd {
  std::size_t line = 0;
  Vec3 tip_mm = Vec3::Zero();
};

struct ConverterReport {
  std::size_t lines = 0;
  std::size_t units = 0;                  //!< planning units (layers, or chunk remainders)
  std::size_t toolpaths = 0;
  std::size_t waypoints = 0;              //!< waypoints of the extruding runs
  std::size_t printed_segments = 0;
  std::size_t skipped_segments = 0;       //!< extruding moves not printed (unreachable waypoint)
  std::size_t breaks = 0;
  std::vector<BreakRecord> break_list;    //!< layer: the ';LAYER:' number (0 before the first); id: input line
  std::size_t travels = 0;
  std::size_t singular_waypoints = 0;
  std::size_t rate_shaped_waypoints = 0;  //!< nozzles turned to keep the singular axis's rate
  std::vector<SingularRunRecord> singular_runs;  //!< layer: the ';LAYER:' number; ids: input lines of the ends
  //! Extruding moves not printed: the input line, why, and the move's target (part frame).
  std::vector<SkippedWaypoint> not_printed;
  //! Every printed segment's end, in output order, when asked for (keep_printed_ends).
  std::vector<PrintedEnd> printed_ends;
  std::vector<ConverterNote> notes;       //!< every place the output changed course, with why
  // Collision checking (all units together):
  bool collision = false;
  CollisionStats collision_stats;
  //! unavoidable and needing_variants: layer is the ';LAYER:' number, waypoint_id the input line.
  CollisionSummary collision_summary;
  std::size_t beads = 0;                  //!< obstacles of the last unit's model (everything printed)
  std::size_t platform_triangles = 0;
  std::size_t head_hull_vertices = 0;
  double head_bounding_radius_mm = 0.0;
  double sweep_inflation_mm = 0.0;
  double collision_setup_s = 0.0;         //!< building the models and checkers, all units
  double plan_s = 0.0;                    //!< planning, all units
  //! The motion written so far at its planned feeds (moves, retractions, primes; no dwells or
  //! heating), and the host's own estimate from its ';TIME:' header line when one passed.
  double planned_time_s = 0.0;
  std::optional<double> host_estimate_s;
  std::optional<long> host_layer_count;   //!< from the host's ';LAYER_COUNT:' line
  std::size_t budget_exceeded = 0;        //!< chunks abandoned because the planning budget ran out
};

class ToolpathGcodeConverter {
 public:
  //! With `collision` meshes each unit is planned against the platform and every bead printed
  //! before it (earlier units and the unit's own earlier waypoints); without, unchecked.
  //! `host`: what the slicer said of its text (its bed frame, filament and bead sizes), applied
  //! to the profile and the reader, and named in the preamble.
  ToolpathGcodeConverter(MachineProfile profile, PlannerSettings settings,
                         std::optional<CollisionMeshes> collision = std::nullopt, const HostSettings& host = {});
  ToolpathGcodeConverter(const ToolpathGcodeConverter&) = delete;  // members refer to profile_
  ToolpathGcodeConverter& operator=(const ToolpathGcodeConverter&) = delete;

  //! The chunk's own output. Never throws for bad lines: they become comments and notes. Past
  //! `deadline` it throws BudgetExceeded. After any throw the chunk's lines count as run (the
  //! caller sends them unchanged) and the machine's pose is unknown.
  std::string convert(std::string_view chunk, Deadline deadline = kNoDeadline);

  //! The engine got something else than our answer (a fallback): the machine's pose is unknown,
  //! so the next travel goes up to the safe height first.
  void forget_pose();

  const ConverterReport& report() const { return report_; }
  //! Called after each planning unit with the bytes of the current chunk converted so far; for
  //! progress displays only.
  void set_progress(std::function<void(std::size_t bytes_done)> progress) { progress_ = std::move(progress); }
  //! Fill ConverterReport::printed_ends from now on (for the HTML report's figures).
  void keep_printed_ends(bool keep) { keep_printed_ends_ = keep; }
  const MachineProfile& profile() const { return profile_; }  //!< with the host settings applied
  const PlannerSettings& settings() const { return settings_; }
  //! Cura's last line (';End of Gcode') has been converted: the print is complete.
  bool host_end_seen() const { return host_end_seen_; }
  //! The last ';LAYER:' number seen, -1 before the first.
  long layer() const { return layer_; }

 private:
  struct UnitLine {
    ToolpathLine line;
    bool newline = true;
  };
  static constexpr std::size_t kNone = std::size_t(-1);
  //! The unit's extruding runs as a job of one toolpath per run. Waypoint ids run on from the
  //! earlier units (the collision checkers take an id as its place in the print order).
  struct UnitWaypoints {
    PrintJob job;
    std::size_t base = 0;                 //!< id of the unit's first waypoint; local index = id - base
    std::vector<std::size_t> line;        //!< local index -> input line
    std::vector<std::size_t> target;      //!< per unit line: the waypoint its move reaches, or kNone
    std::vector<std::size_t> start;       //!< per unit line opening a run: the run's start waypoint
    std::size_t local(std::size_t id) const;  //!< kNone for ids of other units
    //! The start waypoint of the run a travel at unit line i leads to: the next moving line's, when
    //! it opens a run.
    std::size_t start_of_run_after(const std::vector<UnitLine>& unit, std::size_t i) const;
  };
  //! What the planner made of the unit, per local waypoint.
  struct UnitPlan {
    //! Every occurrence in the trajectory: the arrival, then the resume after a break.
    std::vector<std::vector<AxisConfig>> configs;
    std::vector<std::string> unreachable;  //!< the planner's reason, for waypoints not printed
  };

  //! Plans the collected unit and writes it: waypoints, plan, text.
  void flush_unit(std::string& out, Deadline deadline);
  //! A chunk that threw from `pos` on: the rest read without planning, the unit dropped, the pose
  //! forgotten (the host runs the chunk unchanged).
  void abandon(std::string_view chunk, std::size_t pos);
  UnitWaypoints collect_waypoints() const;
  double bead_thickness(const ToolpathLine& l) const;
  UnitPlan plan_unit(const UnitWaypoints& waypoints, Deadline deadline);
  //! Grows the collision model by the unit's runs and hands its checkers to `settings`.
  void attach_collision(const PrintJob& job, PlannerSettings& settings, std::vector<FastCollisionChecker>& siblings);
  //! The unit's breaks, singular waypoints and collision counters into the report.
  void record_plan(const UnitWaypoints& waypoints, const PlanResult& plan_result,
                   const std::vector<FastCollisionChecker>& siblings);
  void write_unit(std::string& out, const UnitWaypoints& waypoints, const UnitPlan& unit_plan);
  //! The host's line unchanged, or a note when the output check refuses it; true when written.
  bool raw(std::string& out, const UnitLine& u);
  //! Lines that are not moves: host commands, layer markers, malformed lines, G91 moves.
  void pass_through(std::string& out, const UnitLine& u);
  //! The host's ';TIME:' estimate noted; after Cura's ';End of Gcode' the planned print time.
  void host_comment(std::string& out, std::string_view text);
  //! A move line that does not move the tip: a retraction, a prime, a feed change.
  void non_moving_line(std::string& out, const UnitLine& u);
  void travel_line(std::string& out, const ToolpathLine& l, std::size_t next, const UnitPlan& unit_plan);
  //! The segment from local waypoint a to b (`b_id` its id), with its break when the plan has one.
  void extruding_line(std::string& out, const ToolpathLine& l, std::size_t a, std::size_t b, std::size_t b_id,
                      const UnitPlan& unit_plan);
  void note(std::string& out, std::size_t line, const std::string& message);
  //! The first time: our comment, G90, the host's extrusion mode restated, the feed mode.
  void preamble(std::string& out, bool relative_e);
  WrittenPose pose_of(const AxisConfig& q) const;
  std::optional<AxisConfig> nearest_ik(const Vec3& tip, const Vec3& n) const;
  void write_move(std::string& out, const char* g, const WrittenPose& to, std::string_view e_text, double time_s);
  void travel(std::string& out, const AxisConfig& target);
  //! The poses of a travel from a known pose as the host's line asks for it (the last: `target`).
  std::vector<AxisConfig> host_travel(const WrittenPose& cur, const WrittenPose& to, const AxisConfig& target) const;
  //! Those, or with collision checking the first free re-route when they collide (reported).
  std::vector<AxisConfig> checked_travel(const WrittenPose& cur, const WrittenPose& to, const AxisConfig& target);
  void straight_travel(std::string& out, const AxisConfig& target);
  void extrude_only(std::string& out, std::string_view e_text, double amount_mm, double speed_mm_s);
  std::string e_word(double e_mm) const;  //!< an E value the converter computes (breaks, G92)
  //! The extrusion word's value for the output: the host's text, or for an extruder axis its
  //! absolute position after `amount_mm` more.
  std::string e_out(std::string_view e_text, double amount_mm);
  Vec3 offset() const;

  static constexpr int kEDecimals = 5;

  MachineProfile profile_;
  PlannerSettings settings_;
  KinematicChain chain_;
  GcodeMoveWriter words_;                 //!< compact; holds the machine pose as written and the modal F
  ToolpathGcodeReader reader_;
  std::string host_description_;          //!< describe_host_settings(), for the preamble
  std::optional<CollisionMeshes> collision_;
  //! With collision: every extruding waypoint so far as beads, one layer per unit, and the checker
  //! on them (its counters, and those of the per-unit siblings, make the report's).
  std::optional<CollisionModel> collision_model_;
  std::optional<FastCollisionChecker> collision_checker_;
  CollisionStats sibling_stats_;
  std::size_t next_id_ = 0;               //!< waypoint ids run on over units, in line order
  std::size_t printed_id_ = 0;            //!< the last waypoint printed: a travel's material ends there
  std::size_t printed_line_ = 0;          //!< its input line
  int printed_tool_ = 0;                  //!< the tool it was printed with
  std::vector<UnitLine> unit_;
  bool preamble_done_ = false;
  bool vertical_note_done_ = false;
  bool relative_note_done_ = false;
  bool extrusion_mode_note_done_ = false;
  bool keep_printed_ends_ = false;
  bool host_end_seen_ = false;
  int tool_ = 0;
  long layer_ = -1;                       //!< the last ';LAYER:' seen, for notes
  ConverterReport report_;
  std::function<void(std::size_t)> progress_;
};

}  // namespace maam
