// Reads the part-frame tool-vector G-code dialect line by line (docs/input-dialect.md): G0/G1
// moves whose modal words I J K give the nozzle axis, ';LAYER:n' markers, M82/M83, T tool
// changes. The reader keeps the modal state, so a stream can be fed in any number of pieces.
#pragma once

#include <cstddef>
#include <filesystem>
#include <string>
#include <string_view>

#include "maam/geometry.hpp"
#include "maam/io/gcode_words.hpp"
#include "maam/waypoint.hpp"

namespace maam {

enum class ToolpathLineKind {
  other,         //!< anything the dialect does not interpret: passes through unchanged
  move,          //!< G0/G1 in absolute positioning
  layer,         //!< ';LAYER:n'
  malformed,     //!< a dialect line that cannot be used; `message` says why
  relative_move, //!< G0/G1 while G91 is active: not convertible, passes through
};

struct ToolpathLine {
  ToolpathLineKind kind = ToolpathLineKind::other;
  std::string_view text;                  //!< the raw line without its newline
  std::size_t line = 0;                   //!< 1-based over everything the reader was fed
  // Moves:
  bool rapid = false;                     //!< G0
  Vec3 from_mm = Vec3::Zero();            //!< tip before the move, part frame
  Vec3 to_mm = Vec3::Zero();              //!< tip after the move
  Vec3 from_orientation = Vec3::UnitZ();  //!< nozzle axis before the move
  Vec3 orientation = Vec3::UnitZ();       //!< unit nozzle axis after the move (modal)
  bool has_orientation_word = false;      //!< I, J or K written on this line
  bool sets_host_e = false;               //!< M82, M83 or G92 E: about the host's extrusion mode or count
  bool moves = false;                     //!< the tip position changes
  bool has_e = false;
  double e_amount_mm = 0.0;               //!< material of this move (relative, whatever M82/M83)
  double e_absolute_mm = 0.0;             //!< extruder position after the move
  std::string_view e_text;                //!< the E word's number as written
  bool has_f = false;
  double feed_mm_min = 0.0;               //!< modal host feed after the line
  int tool = 0;                           //!< active tool (T words)
  bool relative_e = false;                //!< M83 active
  int layer = -1;                         //!< for layer markers
  std::string message;                    //!< for malformed lines: what is wrong
  bool extruding() const { return kind == ToolpathLineKind::move && moves && has_e && e_amount_mm > 0.0; }
};

//! Modal state of the dialect. Copyable: a converter keeps it between chunks.
class ToolpathGcodeReader {
 public:
  //! `host_offset_mm`: where the text's coordinates sit in the part frame (part = text + offset).
  explicit ToolpathGcodeReader(const Vec3& host_offset_mm = Vec3::Zero()) : offset_(host_offset_mm) {}

  //! Classifies one line (without '\n') and advances the modal state.
  ToolpathLine read(std::string_view text);

  const Vec3& position() const { return position_; }
  const Vec3& orientation() const { return orientation_; }
  bool relative_e() const { return relative_e_; }
  double e_position() const { return e_position_; }
  int tool() const { return tool_; }
  std::size_t lines() const { return line_; }
  bool saw_orientation() const { return saw_orientation_; }

 private:
  //! Marks the line malformed with what is wrong.
  static ToolpathLine& malformed(ToolpathLine& l, std::string message);
  //! The modal state the line ends in, copied onto it.
  ToolpathLine finish(ToolpathLine& l) const;
  //! T, M82/M83, G90/G91, G92, and the G2/G3 the dialect refuses.
  void read_modal(char letter, int number, const GcodeWords& w, ToolpathLine& out);
  //! G0/G1: the new tip position and nozzle axis, E and F.
  void read_motion(int number, const GcodeWords& w, ToolpathLine& out);

  Vec3 offset_;
  Vec3 position_ = Vec3::Zero();
  Vec3 orientation_ = Vec3::UnitZ();
  bool relative_e_ = false;               // firmwares start in M82
  bool relative_xyz_ = false;             // G91
  double e_position_ = 0.0;
  double feed_mm_min_ = 0.0;
  int tool_ = 0;
  std::size_t line_ = 0;
  bool saw_orientation_ = false;
};

struct ToolpathGcodeJobOptions {
  double thickness_mm = 0.2;              //!< the dialect carries no thickness; E is the host's
  double width_mm = 0.7;
  int support_tool = 1;                   //!< T of support material
};

//! The whole text as a print job: one Layer per extruding run (toolpath), named after the
//! ';LAYER:' it is in. Waypoint::source_line is the line of the move that reaches it (the run's
//! first waypoint: the line the tip was at). Malformed lines throw InputError with the line.
PrintJob read_toolpath_gcode(std::string_view text, const ToolpathGcodeJobOptions& options = {});

//! Writes a print job in the dialect: per layer ';LAYER:n', a G0 to each toolpath's start, G1
//! segments with E (M83) from the bead volume and I J K where the orientation changes. Lets the
//! reference waypoint folders be fed to the plugin by hand.
std::string write_toolpath_gcode(const PrintJob& job, double filament_diameter_mm, double feed_mm_min);

//! True when `path` names a G-code file (.gcode, .g, .gco, .nc) rather than a waypoint folder.
bool is_toolpath_gcode_file(const std::filesystem::path& path);

}  // namespace maam
