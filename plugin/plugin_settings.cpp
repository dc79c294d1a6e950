#include "plugin_settings.hpp"

namespace maam::plugin {
namespace {

//! The value of `key`: an exact match, else the first key ending in "__<key>" (map order, so the
//! choice is deterministic when a stale and a current package both sent one).
const std::string* find(const std::map<std::string, std::string>& values, const std::string& key) {
  if (auto it = values.find(key); it != values.end()) return &it->second;
  const std::string suffix = "__" + key;
  for (const auto& [k, v] : values)
    if (k.size() > suffix.size() && k.compare(k.size() - suffix.size(), suffix.size(), suffix) == 0) return &v;
  return nullptr;
}

}  // namespace

PluginSettings parse_plugin_settings(const std::map<std::string, std::string>& values) {
  PluginSettings s;
  if (const std::string* v = find(values, "maam_enable")) {
    if (auto b = setting_bool(*v)) s.enable = *b;
    else s.problems.push_back("maam_enable = " + quoted_setting(*v) + " is not True/False: 5-axis planning stays off");
  }
  if (const std::string* v = find(values, "maam_machine"); v && !v->empty()) s.machine = *v;
  if (const std::string* v = find(values, "maam_profile_file")) s.profile_file = *v;
  if (const std::string* v = find(values, "maam_singular_angle"); v && !v->empty()) {
    const auto x = setting_number(*v);
    if (x && *x == 0.0) {}  // the setting's default: the profile's angle
    else if (x && *x > 0.0 && *x < 45.0) s.singular_angle_deg = *x;
    else s.problems.push_back("maam_singular_angle = " + quoted_setting(*v) + " is not a number in (0, 45) deg: the profile's angle is used");
  }
  if (const std::string* v = find(values, "maam_collision")) {
    if (auto b = setting_bool(*v)) s.collision = *b;
    else s.problems.push_back("maam_collision = " + quoted_setting(*v) + " is not True/False: collision checking stays on");
  }
  if (const std::string* v = find(values, "maam_report_folder")) s.report_folder = *v;
  s.host = read_host_settings(values);
  s.problems.insert(s.problems.end(), s.host.problems.begin(), s.host.problems.end());
  return s;
}

std::string renamed_key(const std::string& key, const std::string& package_version) {
  std::string v = package_version;
  for (char& c : v)
    if (c == '.') c = '_';
  return "_plugin__maam__" + v + "__" + key;
}

}  // namespace maam::plugin
