#include "converters.hpp"

#include <cmath>

namespace maam::plugin {

using cura::plugins::v0::SlotID;

Slot SlotIdConverter::operator()(wire_type id) const {
  switch (id) {
    case SlotID::SETTINGS_BROADCAST: return Slot::settings_broadcast;
    case SlotID::SIMPLIFY_MODIFY: return Slot::simplify_modify;
    case SlotID::POSTPROCESS_MODIFY: return Slot::postprocess_modify;
    case SlotID::INFILL_MODIFY: return Slot::infill_modify;
    case SlotID::GCODE_PATHS_MODIFY: return Slot::gcode_paths_modify;
    case SlotID::INFILL_GENERATE: return Slot::infill_generate;
    case SlotID::DIALECT_GENERATE: return Slot::dialect_generate;
    default: return Slot::unknown;
  }
}

SlotID SlotIdConverter::operator()(domain_type slot) const {
  switch (slot) {
    case Slot::settings_broadcast: return SlotID::SETTINGS_BROADCAST;
    case Slot::simplify_modify: return SlotID::SIMPLIFY_MODIFY;
    case Slot::postprocess_modify: return SlotID::POSTPROCESS_MODIFY;
    case Slot::infill_modify: return SlotID::INFILL_MODIFY;
    case Slot::gcode_paths_modify: return SlotID::GCODE_PATHS_MODIFY;
    case Slot::infill_generate: return SlotID::INFILL_GENERATE;
    case Slot::dialect_generate: return SlotID::DIALECT_GENERATE;
    case Slot::unknown: break;
  }
  return SlotID::POSTPROCESS_MODIFY;
}

std::map<std::string, std::string> BroadcastSettingsConverter::values(const wire_type& request) const {
  std::map<std::string, std::string> out;
  for (const auto& [k, v] : request.global_settings().settings()) out.emplace(k, v);
  if (request.extruder_settings_size() > 0)
    for (const auto& [k, v] : request.extruder_settings(0).settings()) out.emplace(k, v);  // global wins
  return out;
}

PluginSettings BroadcastSettingsConverter::operator()(const wire_type& request) const {
  return parse_plugin_settings(values(request));
}

void MultiAxisLayerConverter::operator()(const wire_type& layer, double default_width_mm, double default_thickness_mm,
                                         PrintJob& job) const {
  Layer out;
  out.name = layer.name().empty() ? std::to_string(job.layers.size()) : layer.name();
  out.support = layer.support();
  std::size_t id = job.waypoint_count();
  for (const auto& path : layer.toolpaths()) {
    Toolpath t;
    for (const auto& w : path.waypoints()) {
      ++job.waypoints_read;
      const Vec3 p(w.x_mm(), w.y_mm(), w.z_mm());
      const Vec3 n(w.nx(), w.ny(), w.nz());
      if (!p.allFinite() || !n.allFinite() || !(n.norm() > 1e-12)) {
        job.skipped.push_back({out.name, 0, 0, "zero-length or non-finite position or normal", std::nullopt});
        continue;
      }
      Waypoint q;
      q.position_mm = p;
      q.orientation = n.normalized();
      q.thickness_mm = w.thickness_mm() > 0.0 ? w.thickness_mm() : default_thickness_mm;
      q.width_mm = w.width_mm() > 0.0 ? w.width_mm() : default_width_mm;
      q.id = id++;
      t.waypoints.push_back(q);
    }
    if (!t.waypoints.empty()) out.toolpaths.push_back(std::move(t));
  }
  job.layers.push_back(std::move(out));
}

}  // namespace maam::plugin
