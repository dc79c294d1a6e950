// Wire messages <-> plugin and planner values, in one place: each conversion is a named object
// that states its wire type and its domain type; enums go through explicit switches.
#pragma once

#include <map>
#include <string>

#include "cura/plugins/slots/broadcast/v0/broadcast.pb.h"
#include "cura/plugins/v0/slot_id.pb.h"
#include "maam/plugins/slots/multiaxis/v0/multiaxis.pb.h"
#include "maam/waypoint.hpp"
#include "plugin_settings.hpp"

namespace maam::plugin {

enum class Slot { settings_broadcast, simplify_modify, postprocess_modify, infill_modify, gcode_paths_modify,
                  infill_generate, dialect_generate, unknown };

struct SlotIdConverter {
  using wire_type = cura::plugins::v0::SlotID;
  using domain_type = Slot;
  domain_type operator()(wire_type id) const;
  wire_type operator()(domain_type slot) const;
};

//! Our keys out of a broadcast: global settings first, the first extruder's fill what is missing.
struct BroadcastSettingsConverter {
  using wire_type = cura::plugins::slots::broadcast::v0::BroadcastServiceSettingsRequest;
  using domain_type = PluginSettings;
  domain_type operator()(const wire_type& request) const;
  //! The raw text values, for logging and tests.
  std::map<std::string, std::string> values(const wire_type& request) const;
};

//! The own slot's layers into the planner's print job (ids in print order).
struct MultiAxisLayerConverter {
  using wire_type = maam::plugins::slots::multiaxis::v0::Layer;
  using domain_type = Layer;
  //! Appends to `job`; waypoints with a zero-length or non-finite normal go to job.skipped.
  void operator()(const wire_type& layer, double default_width_mm, double default_thickness_mm, PrintJob& job) const;
};

}  // namespace maam::plugin
