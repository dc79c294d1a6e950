// What a slicer says of its own G-code that a machine profile cannot know: where its coordinates
// sit on the machine, and the filament and bead sizes its extrusion amounts were computed for.
// Read from Cura's setting names, as its engine broadcasts them to the plugin and as
// `maam-plan --host-settings` takes them, so that both plan the same text the same way.
#pragma once

#include <map>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "maam/geometry.hpp"
#include "maam/machine/machine_profile.hpp"

namespace maam {

struct HostSettings {
  // The bed: Cura's coordinates have their origin at the bed's front left corner, or at its
  // centre with machine_center_is_zero. Any of the three present makes the text bed-framed.
  std::optional<bool> centre_is_zero;            //!< machine_center_is_zero
  std::optional<double> bed_width_mm;            //!< machine_width
  std::optional<double> bed_depth_mm;            //!< machine_depth
  std::optional<double> filament_diameter_mm;    //!< material_diameter
  std::optional<double> line_width_mm;           //!< line_width
  std::optional<double> layer_height_mm;         //!< layer_height
  std::vector<std::string> problems;             //!< values that could not be used, with what was done

  bool bed_framed() const { return centre_is_zero || bed_width_mm || bed_depth_mm; }
  bool empty() const { return !bed_framed() && !filament_diameter_mm && !line_width_mm && !layer_height_mm; }
};

//! A slicer's text for a checkbox: "True"/"False" (also "true"/"false", "1"/"0").
std::optional<bool> setting_bool(const std::string& text);

//! A slicer's text for a number: the whole text, finite.
std::optional<double> setting_number(const std::string& text);

//! A setting's text as a message quotes it: in single quotes, bytes outside printable ASCII as
//! \xNN, cut after 40 characters. Values arrive as bytes, and the messages go into G-code comments
//! the engine must be able to read back as text.
std::string quoted_setting(std::string_view text);

//! The host's values out of its settings (text as the slicer sends it: "True", "0.4"). Unknown
//! keys are ignored; a value that is not usable is left out and named in `problems`.
HostSettings read_host_settings(const std::map<std::string, std::string>& values);

//! Where the host's coordinates sit in the part frame: part = host + offset. Bed-framed: the bed's
//! centre lies over the part origin and the bed's surface is the platform top; else zero.
Vec3 host_offset_mm(const HostSettings& host, const MachineProfile& profile);

//! The profile with the host's filament diameter and bead width; its bead thickness range takes
//! the host's layer height in. Those values shape the collision model's beads.
void apply_host_settings(const HostSettings& host, MachineProfile& profile);

//! One comment's text on what the host settings changed, empty when nothing.
std::string describe_host_settings(const HostSettings& host, const MachineProfile& profile);

}  // namespace maam
