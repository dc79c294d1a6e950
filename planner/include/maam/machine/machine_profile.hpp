// A machine profile: kinematics, limits, tools, extrusion and G-code output settings, read from JSON.
#pragma once

#include <array>
#include <filesystem>
#include <string>
#include <vector>

#include "maam/machine/kinematics.hpp"

namespace maam {

//! How the firmware reads the F word (ALGORITHM.md, "Speed and extrusion").
enum class Dialect {
  rs274,         //!< F on the X/Y/Z length, degrees/min on rotary-only moves, G94
  inverse_time,  //!< G93: F = 1/t per minute on every move
  rrf_combined,  //!< F on the combined length of linear and rotary axes (rotaries declared linear)
  marlin,        //!< like rs274, feeds floored at the firmware's minimum feedrate, no G93
  tcp,           //!< part-frame tip positions + rotary angles; F on the tip path
};

const char* to_string(Dialect d);

//! What reads the G-code, beyond how it reads F: what the writer may put in a line.
enum class Controller {
  generic,       //!< E words, M82/M83, G92 E, comments of any length
  linuxcnc,      //!< the extruder is an axis of its own (no E, M82/M83 or G92 E); lines of at most 252 characters
};

const char* to_string(Controller c);

struct Tool {
  std::string name;
  Vec3 offset_mm = Vec3::Zero();          //!< tip position in the carriage frame at the zero pose
  //! How far this tool's nozzle stands raised along the nozzle axis while another tool prints
  //! (a lifting or swivelling nozzle); 0 for nozzles fixed in the carriage [mm].
  double idle_lift_mm = 0.0;
};

struct TravelSettings {
  double retract_mm = 1.0;                //!< filament pulled back before a travel [mm]
  double retract_speed_mm_s = 40.0;
  double lift_mm = 2.0;                   //!< tip moves this far along its axis before travelling
  double travel_speed_mm_s = 80.0;
  double safe_z_mm = 0.0;                 //!< machine Z reached before large reorientations (0: none)
  double reorient_threshold_rad = deg_to_rad(5.0);  //!< rotary change that calls for the safe Z
};

struct MachineProfile {
  std::string name;
  std::filesystem::path source;           //!< the JSON file it came from
  std::string description;                //!< free text for people choosing a profile
  std::string configuration;              //!< informational, e.g. "III B/C (tilting and rotating table)"

  std::array<LinearAxis, 3> linear{};     //!< X, Y, Z
  std::array<RotaryAxis, 2> rotary{};     //!< in chain order (see KinematicChain)
  Vec3 part_origin_mm = Vec3::Zero();     //!< part frame origin in the machine frame at zero pose

  std::vector<Tool> tools;                //!< tools[0] prints the model
  int support_tool = 1;                   //!< index into tools for support layers

  double singular_angle_rad = deg_to_rad(6.0);
  double tip_speed_min_mm_s = 1.0;        //!< extrusion-bound tip speed band [mm/s]
  double tip_speed_max_mm_s = 25.0;
  double target_speed_mm_s = 20.0;        //!< planned tip speed, inside the band
  //! How far the planner may turn a nozzle axis about the singular direction so the singular
  //! axis turns no faster than holds the target speed; 0: never.
  double singular_axis_tolerance_rad = 0.0;

  double filament_diameter_mm = 1.75;
  double extrusion_multiplier = 1.0;      //!< k of the paper's volume formula
  double default_width_mm = 0.7;          //!< bead width when the input gives none
  double thickness_min_mm = 0.1;          //!< derived layer thickness is clamped to this range
  double thickness_max_mm = 1.5;
  //! What the extruder can deliver [mm^3/s]; 0 and 0 when the profile does not say. Informational:
  //! `maam-profile show` derives the tip-speed range it allows for the default bead.
  double volume_rate_min_mm3_s = 0.0;
  double volume_rate_max_mm3_s = 0.0;

  //! A further solid the head must miss, given in the machine frame at the zero pose.
  struct Part {
    std::string name;
    std::filesystem::path mesh;           //!< absolute
    bool on_table = true;                 //!< moves with the part (a clamp); false: fixed in the frame
  };

  double platform_top_z_mm = 0.0;         //!< platform top, machine frame at the zero pose
  std::filesystem::path head_mesh;        //!< absolute, resolved against the profile's folder
  std::filesystem::path platform_mesh;
  std::vector<Part> machine_parts;
  double tip_clearance_mm = 1.0;          //!< nozzle length allowed to touch material

  Dialect dialect = Dialect::rs274;
  Controller controller = Controller::generic;
  //! The word the extrusion is written with: E, or the controller's extruder axis (LinuxCNC), whose
  //! position is then written absolute.
  char extruder_letter = 'E';
  int precision_linear = 4;               //!< decimals of X/Y/Z in the G-code
  int precision_rotary = 4;               //!< decimals of rotary axes [deg]
  int precision_extrusion = 5;
  //! Marlin only: its minimum feedrates (M205 S for printing moves, T for travels) [mm/s]. Marlin
  //! raises slower feeds to these, so the writer plans with them and writes them in the start.
  double min_feedrate_mm_s = 0.0;
  double min_travel_feedrate_mm_s = 0.0;
  TravelSettings travel;
  std::vector<std::string> start_gcode;
  std::vector<std::string> end_gcode;

  KinematicChain chain() const { return KinematicChain(rotary, part_origin_mm); }
  //! Machine X, Y, Z inside the linear axes' ranges (1 nm of slack for rounding).
  bool linear_in_range(const Vec3& xyz) const {
    for (int i = 0; i < 3; ++i)
      if (xyz[i] < linear[std::size_t(i)].min_mm - 1e-9 || xyz[i] > linear[std::size_t(i)].max_mm + 1e-9) return false;
    return true;
  }
  //! The extrusion is an axis of the controller: absolute positions, no M82/M83 or G92 E.
  bool extruder_is_axis() const { return controller == Controller::linuxcnc; }
  //! The longest line the controller reads; 0 when it has no limit.
  std::size_t line_limit() const { return controller == Controller::linuxcnc ? 252 : 0; }
  //! Platform top in the part frame (the model's z of the platform surface).
  double platform_top_part_z_mm() const { return platform_top_z_mm - part_origin_mm.z(); }
};

//! Reads and checks a profile; InputError names the JSON field and what to fix.
MachineProfile load_machine_profile(const std::filesystem::path& file);

//! A path to a profile file, or a bare name looked up as machine_profiles/<name>.json in the
//! working directory, its parents (a checkout) and the installed data folder.
std::filesystem::path resolve_machine_profile(const std::string& name_or_path);

}  // namespace maam
