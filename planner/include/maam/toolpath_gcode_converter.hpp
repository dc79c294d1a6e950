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
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "maam/collision/collision_fast.hpp"
#include "maam/collision/collision_model.hpp"
#include "maam/gcode/gcode_move_writer.hpp"
#include "maam/io/toolpath_gcode_reader.hpp"
#include "maam/machine/machine_profile.hpp"
#include "maam/plan/planner.hpp"

namespace maam {

struct ConverterNote {
  std::size_t line = 0;                   //!< input line, 1-based in the order the text arrived
  std::string message;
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
  std::vector<ConverterNote> notes;       //!< every place the output changed course, with why
  // Collision checking (all units together):
  bool collision = false;
  CollisionStats collision_stats;
  CollisionSummary collision_summary;     //!< unavoidable: layer is the ';LAYER:' number, waypoint_id the input line
  std::size_t beads = 0;                  //!< obstacles of the last unit's model (everything printed)
  std::size_t platform_triangles = 0;
  std::size_t head_hull_vertices = 0;
  double head_bounding_radius_mm = 0.0;
  double sweep_inflation_mm = 0.0;
  double collision_setup_s = 0.0;         //!< building the models and checkers, all units
  double plan_s = 0.0;                    //!< planning, all units
};

class ToolpathGcodeConverter {
 public:
  //! With `collision` meshes each unit is planned against the platform and every bead printed
  //! before it (earlier units and the unit's own earlier waypoints); without, unchecked.
  ToolpathGcodeConverter(MachineProfile profile, PlannerSettings settings,
                         std::optional<CollisionMeshes> collision = std::nullopt);
  ToolpathGcodeConverter(const ToolpathGcodeConverter&) = delete;  // members refer to profile_
  ToolpathGcodeConverter& operator=(const ToolpathGcodeConverter&) = delete;

  //! The chunk's own output. Never throws for bad lines: they become comments and notes.
  std::string convert(std::string_view chunk);

  //! The engine got something else than our answer (a fallback): the machine's pose is unknown,
  //! so the next travel goes up to the safe height first.
  void forget_pose();

  const ConverterReport& report() const { return report_; }
  const MachineProfile& profile() const { return profile_; }

 private:
  struct UnitLine {
    ToolpathLine line;
    bool newline = true;
  };

  void flush_unit(std::string& out);
  void note(std::string& out, std::size_t line, const std::string& message);
  void preamble(std::string& out);
  WrittenPose pose_of(const AxisConfig& q) const;
  std::optional<AxisConfig> nearest_ik(const Vec3& tip, const Vec3& n) const;
  void write_move(std::string& out, const char* g, const WrittenPose& to, std::string_view e_text, double time_s);
  void travel(std::string& out, const AxisConfig& target);
  void straight_travel(std::string& out, const AxisConfig& target);
  void extrude_only(std::string& out, std::string_view e_text, double amount_mm, double speed_mm_s);
  std::string e_word(double e_mm) const;  //!< an E value the converter computes (breaks, G92)
  Vec3 offset() const;

  static constexpr int kEDecimals = 5;

  MachineProfile profile_;
  PlannerSettings settings_;
  KinematicChain chain_;
  GcodeMoveWriter words_;                 //!< compact; holds the machine pose as written and the modal F
  ToolpathGcodeReader reader_;
  std::optional<CollisionMeshes> collision_;
  //! With collision: every extruding waypoint so far as beads, one layer per unit, and the checker
  //! on them (its counters, and those of the per-unit siblings, make the report's).
  std::optional<CollisionModel> collision_model_;
  std::optional<FastCollisionChecker> collision_checker_;
  CollisionStats sibling_stats_;
  std::size_t next_id_ = 0;               //!< waypoint ids run on over units, in line order
  std::vector<UnitLine> unit_;
  bool preamble_done_ = false;
  bool vertical_note_done_ = false;
  bool relative_note_done_ = false;
  int tool_ = 0;
  long layer_ = -1;                       //!< the last ';LAYER:' seen, for notes
  ConverterReport report_;
};

}  // namespace maam
