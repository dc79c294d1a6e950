#include "maam/machine/host_settings.hpp"

#include <algorithm>
#include <charconv>
#include <cmath>

#include <fmt/format.h>

namespace maam {
namespace {

std::optional<double> positive(const std::map<std::string, std::string>& values, const char* key,
                               std::vector<std::string>& problems, const char* used) {
  const auto it = values.find(key);
  if (it == values.end()) return std::nullopt;
  const std::string& v = it->second;
  if (const auto x = setting_number(v); x && *x > 0.0) return x;
  problems.push_back(fmt::format("{} = {} is not a positive number: {}", key, quoted_setting(v), used));
  return std::nullopt;
}

}  // namespace

std::string quoted_setting(std::string_view text) {
  constexpr std::size_t kShown = 40;
  std::string out = "'";
  for (std::size_t i = 0; i < text.size() && i < kShown; ++i) {
    const unsigned char c = static_cast<unsigned char>(text[i]);
    if (c >= 0x20 && c < 0x7f) out += char(c);
    else out += fmt::format("\\x{:02X}", c);
  }
  out += text.size() > kShown ? "'..." : "'";
  return out;
}

std::optional<bool> setting_bool(const std::string& v) {
  if (v == "True" || v == "true" || v == "1") return true;
  if (v == "False" || v == "false" || v == "0") return false;
  return std::nullopt;
}

std::optional<double> setting_number(const std::string& v) {
  double x = 0.0;
  const auto r = std::from_chars(v.data(), v.data() + v.size(), x);
  if (r.ec != std::errc() || r.ptr != v.data() + v.size() || !std::isfinite(x)) return std::nullopt;
  return x;
}

HostSettings read_host_settings(const std::map<std::string, std::string>& values) {
  HostSettings h;
  if (const auto it = values.find("machine_center_is_zero"); it != values.end()) {
    const std::string& v = it->second;
    h.centre_is_zero = setting_bool(v);
    if (!h.centre_is_zero)
      h.problems.push_back("machine_center_is_zero = " + quoted_setting(v) + " is not True/False: the bed's corner is taken as its origin");
  }
  h.bed_width_mm = positive(values, "machine_width", h.problems, "the bed's centre is taken at X 0");
  h.bed_depth_mm = positive(values, "machine_depth", h.problems, "the bed's centre is taken at Y 0");
  h.filament_diameter_mm = positive(values, "material_diameter", h.problems, "the profile's filament diameter is used");
  h.line_width_mm = positive(values, "line_width", h.problems, "the profile's bead width is used");
  h.layer_height_mm = positive(values, "layer_height", h.problems, "the profile's thickness range is used");
  return h;
}

Vec3 host_offset_mm(const HostSettings& host, const MachineProfile& profile) {
  if (!host.bed_framed()) return Vec3::Zero();
  Vec3 offset(0.0, 0.0, profile.platform_top_part_z_mm());
  if (!host.centre_is_zero.value_or(false)) {
    offset.x() = -0.5 * host.bed_width_mm.value_or(0.0);
    offset.y() = -0.5 * host.bed_depth_mm.value_or(0.0);
  }
  return offset;
}

void apply_host_settings(const HostSettings& host, MachineProfile& profile) {
  if (host.filament_diameter_mm) profile.filament_diameter_mm = *host.filament_diameter_mm;
  if (host.line_width_mm) profile.default_width_mm = *host.line_width_mm;
  if (host.layer_height_mm) {
    profile.thickness_min_mm = std::min(profile.thickness_min_mm, *host.layer_height_mm);
    profile.thickness_max_mm = std::max(profile.thickness_max_mm, *host.layer_height_mm);
  }
}

std::string describe_host_settings(const HostSettings& host, const MachineProfile& profile) {
  std::string s;
  auto add = [&s](const std::string& part) { s += (s.empty() ? "" : "; ") + part; };
  if (host.bed_framed()) {
    const Vec3 o = host_offset_mm(host, profile);
    add(fmt::format("the host's bed coordinates X{:.3f} Y{:.3f} Z0 are the part origin's X Y on the platform top "
                    "(part = host + ({:.3f}, {:.3f}, {:.3f}) mm)",
                    -o.x(), -o.y(), o.x(), o.y(), o.z()));
  }
  if (host.filament_diameter_mm) add(fmt::format("filament {:.3f} mm", *host.filament_diameter_mm));
  if (host.line_width_mm) add(fmt::format("bead width {:.3f} mm", *host.line_width_mm));
  if (host.layer_height_mm) add(fmt::format("layer height {:.3f} mm", *host.layer_height_mm));
  return s;
}

}  // namespace maam
