// The plugin's settings as the slicer broadcasts them, matched by their "__<key>" suffix so that
// a package version mismatch (the prefix carries the version) cannot switch the plugin off.
#pragma once

#include <map>
#include <optional>
#include <string>
#include <vector>

#include "maam/machine/host_settings.hpp"

namespace maam::plugin {

struct PluginSettings {
  bool enable = false;                    //!< maam_enable: the checkbox
  std::string machine = "reference_platform_bc";  //!< maam_machine
  std::string profile_file;               //!< maam_profile_file: a vendor's own profile (wins when set)
  std::optional<double> singular_angle_deg;  //!< maam_singular_angle; 0 (the default) or absent: the profile's
  bool collision = true;                  //!< maam_collision: on unless switched off, as for maam-plan
  //! maam_report_folder: when set, each slice's plan report page goes there (`<time>-<engine>-maam.html`).
  std::string report_folder;
  HostSettings host;                      //!< the slicer's own: bed frame, filament, bead sizes
  std::vector<std::string> problems;      //!< values that could not be used, with what was done
};

//! Reads the plugin's keys out of one broadcast's settings (slicer-renamed or plain).
PluginSettings parse_plugin_settings(const std::map<std::string, std::string>& values);

//! The slicer's name for one of our keys: `_plugin__maam__<version with '_'>__<key>`.
std::string renamed_key(const std::string& key, const std::string& package_version);

}  // namespace maam::plugin
