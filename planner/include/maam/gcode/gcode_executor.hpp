// Re-reads written G-code as a firmware of the profile's dialect would execute it, and measures
// what the print actually does: tip speed per extruding segment against the band, times, material.
// It works from the text alone (the planner's FK and the dialect's feed semantics), so a writer
// bug shows up here.
#pragma once

#include <cstddef>
#include <functional>
#include <istream>
#include <memory>
#include <string>
#include <string_view>
#include <vector>

#include "maam/machine/kinematics.hpp"
#include "maam/machine/machine_profile.hpp"

namespace maam {

struct ExecutedSegment {
  Vec3 from_mm = Vec3::Zero();            //!< tip in the part frame at the start
  Vec3 to_mm = Vec3::Zero();              //!< tip in the part frame at the end
  Vec3 axis_to = Vec3::UnitZ();           //!< nozzle axis in the part frame at the end
  AxisConfig axes_to;                     //!< machine axes at the end, as written
  double time_s = 0.0;                    //!< firmware time without acceleration
  double tip_speed_mm_s = 0.0;            //!< |to - from| / time_s
  bool below_band = false;                //!< counted in ExecutionStats::below_band
  bool above_band = false;                //!< counted in ExecutionStats::above_band
  double filament_mm = 0.0;
  int tool = 0;
  std::size_t line = 0;                   //!< 1-based line of the move
};

//! Where a move left the tool: the pose FK gives for the axis words as read.
struct MoveEnd {
  Vec3 tip_mm = Vec3::Zero();             //!< part frame
  Vec3 axis = Vec3::UnitZ();              //!< nozzle axis, part frame
  int tool = 0;
  AxisConfig axes;                        //!< the machine axes there
};

//! One line that moved an axis (the extruder's included where it is an axis of the controller),
//! as the controller receives it: for per-line timing against a controller's own run.
struct ExecutedMove {
  std::size_t line = 0;                   //!< 1-based line of the move
  AxisConfig from;                        //!< machine axes before and after
  AxisConfig to;
  //! The linear words as the controller reads them: machine axes, or the tip in TCP mode.
  Vec3 words_from_mm = Vec3::Zero();
  Vec3 words_to_mm = Vec3::Zero();
  double extruder_mm = 0.0;               //!< material of the line (the extruder axis's travel)
  double tip_length_mm = 0.0;             //!< |tip after - tip before| (the path's chord)
  double time_s = 0.0;                    //!< at the programmed feed, no acceleration
  double time_accel_s = 0.0;              //!< from rest to rest under the axis accelerations
  bool rapid = false;                     //!< G0
  bool extruding = false;
};

struct ExecutionOptions {
  bool keep_segments = false;             //!< fill ExecutionStats::segments
  bool keep_move_ends = false;            //!< fill ExecutionStats::move_ends
  bool keep_moves = false;                //!< fill ExecutionStats::executed_moves
  //! Called with every move end as it is read (a check that follows the text needs none kept).
  std::function<void(const MoveEnd&)> on_move_end;
};

struct ExecutionStats {
  std::size_t lines = 0;
  std::size_t moves = 0;
  std::size_t extruding_segments = 0;
  std::size_t below_band = 0;             //!< extruding segments slower than tip_speed_min
  std::size_t above_band = 0;             //!< extruding segments faster than tip_speed_max
  double print_time_s = 0.0;              //!< all moves, no acceleration
  double extruding_time_s = 0.0;
  double print_time_accel_s = 0.0;        //!< every move from rest to rest under axis accelerations
  std::size_t below_band_accel = 0;       //!< the same band check under that pessimistic timing
  double filament_mm = 0.0;
  std::vector<ExecutedSegment> segments;  //!< extruding segments, when asked for
  std::vector<MoveEnd> move_ends;         //!< every move that moved an axis, when asked for
  std::vector<ExecutedMove> executed_moves;  //!< the same moves, per line, when asked for

  double out_of_band_share() const {
    return extruding_segments ? double(below_band + above_band) / double(extruding_segments) : 0.0;
  }
};

//! Throws InputError (with the line) on G-code it cannot interpret.
ExecutionStats execute_gcode(std::istream& in, const MachineProfile& profile,
                             const ExecutionOptions& options = {});

//! The same execution fed one line at a time, as a writer produces them: the written text is
//! measured as it goes out and never held. line() throws as execute_gcode does.
class LineExecutor {
 public:
  LineExecutor(const MachineProfile& profile, ExecutionOptions options = {});
  ~LineExecutor();
  LineExecutor(const LineExecutor&) = delete;
  LineExecutor& operator=(const LineExecutor&) = delete;
  void line(std::string_view text);       //!< without its newline
  ExecutionStats finish();                //!< once, after the last line

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace maam
