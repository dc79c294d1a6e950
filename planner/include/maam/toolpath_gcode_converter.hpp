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

#include "maam/machine_profile.hpp"
#include "maam/pipeline.hpp"
#include "maam/planner.hpp"
#include "maam/toolpath_gcode_reader.hpp"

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
};

class ToolpathGcodeConverter {
 public:
  ToolpathGcodeConverter(MachineProfile profile, PlannerSettings settings);

  //! The chunk's own output. Never throws for bad lines: they become comments and notes.
  std::string convert(std::string_view chunk);

  //! The engine got something else than our answer (a fallback): the machine's pose is unknown,
  //! so the next travel goes up to the safe height first.
  void forget_pose();

  const ConverterReport& report() const { return report_; }
  const MachineProfile& profile() const { return profile_; }

 private:
  struct Pose {
    std::array<std::int64_t, 5> words{};  //!< as written: linear (tip for tcp) and rotary, in units
    AxisConfig axes;                      //!< what the firmware ends up at
    Vec3 tip_mm = Vec3::Zero();           //!< part frame
    Vec3 axis = Vec3::UnitZ();
  };
  struct UnitLine {
    ToolpathLine line;
    bool newline = true;
  };

  void flush_unit(std::string& out);
  void note(std::string& out, std::size_t line, const std::string& message);
  void preamble(std::string& out);
  Pose pose_of(const AxisConfig& q) const;
  std::optional<AxisConfig> nearest_ik(const Vec3& tip, const Vec3& n) const;
  void write_move(std::string& out, const char* g, const Pose& to, std::string_view e_text, double time_s,
                  bool force_f);
  void travel(std::string& out, const AxisConfig& target);
  void straight_travel(std::string& out, const AxisConfig& target);
  void extrude_only(std::string& out, double e_word, double amount_mm);
  Vec3 offset() const;

  MachineProfile profile_;
  PlannerSettings settings_;
  KinematicChain chain_;
  ToolpathGcodeReader reader_;
  std::vector<UnitLine> unit_;
  Pose cur_;
  bool pose_known_ = true;                // the machine starts at the zero pose, as the writer assumes
  bool preamble_done_ = false;
  bool vertical_note_done_ = false;
  bool relative_note_done_ = false;
  std::optional<std::int64_t> last_f_;
  int tool_ = 0;
  long layer_ = -1;                       //!< the last ';LAYER:' seen, for notes
  ConverterReport report_;
};

//! maam-plan --input FILE.gcode: the whole file as one chunk, plus a report. Exposed so the
//! command line and the tests run exactly what the plugin runs.
struct ToolpathGcodeRun {
  std::string gcode;
  std::string report_json;
  ConverterReport report;
};
ToolpathGcodeRun convert_toolpath_gcode_file(const std::string& text, const MachineProfile& profile,
                                             const PlannerSettings& settings, const std::string& source_name);

//! run_pipeline's branch for a G-code file input (maam-plan --input FILE.gcode).
PipelineResult run_toolpath_gcode_pipeline(const PipelineOptions& options);

}  // namespace maam
