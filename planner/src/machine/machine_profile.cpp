// Machine profile loading: every JSON value is read through a Field that knows its JSON pointer
// and unit, so each rejection names the exact field and says what to write instead.
#include "maam/machine/machine_profile.hpp"

#include <algorithm>
#include <cctype>
#include <cstring>
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <initializer_list>
#include <optional>
#include <iterator>
#include <limits>
#include <nlohmann/json.hpp>
#include <set>
#include <sstream>
#include <string_view>
#include <system_error>
#include <utility>

#include <map>

#include "maam/error.hpp"
#include "maam/io/mesh.hpp"
#include "machine/profile_schema.hpp"

namespace maam {

const char* to_string(Controller c) {
  switch (c) {
    case Controller::generic: return "generic";
    case Controller::linuxcnc: return "linuxcnc";
  }
  return "unknown";
}

const char* to_string(Dialect d) {
  switch (d) {
    case Dialect::rs274: return "rs274";
    case Dialect::inverse_time: return "inverse_time";
    case Dialect::rrf_combined: return "rrf_combined";
    case Dialect::marlin: return "marlin";
    case Dialect::tcp: return "tcp";
  }
  return "unknown";
}

namespace {

using Json = nlohmann::json;
namespace fs = std::filesystem;

constexpr int kSchemaVersion = 1;
constexpr std::array<Dialect, 5> kDialects{Dialect::rs274, Dialect::inverse_time,
                                           Dialect::rrf_combined, Dialect::marlin, Dialect::tcp};

std::string pointer_token(std::string_view key) {
  std::string out;
  for (char c : key) {
    if (c == '~') out += "~0";
    else if (c == '/') out += "~1";
    else out += c;
  }
  return out;
}

// The unit is part of the key name (max_speed_deg_s); messages repeat it so the fix is obvious.
std::string unit_of_key(std::string_view key) {
  static constexpr std::pair<std::string_view, std::string_view> kSuffixes[] = {
      {"_mm3_s", "mm^3/s"}, {"_mm_s2", "mm/s^2"}, {"_mm_s", "mm/s"},   {"_mm", "mm"},
      {"_deg_s2", "deg/s^2"}, {"_deg_s", "deg/s"}, {"_deg", "deg"}};
  for (const auto& [suffix, unit] : kSuffixes)
    if (key.size() > suffix.size() && key.ends_with(suffix)) return std::string(unit);
  return {};
}

std::string describe(const Json& v) {
  std::string text = v.dump();
  if (text.size() > 40) text = text.substr(0, 37) + "...";
  switch (v.type()) {
    case Json::value_t::null: return "null";
    case Json::value_t::boolean: return "a boolean (" + text + ")";
    case Json::value_t::string: return "a string (" + text + ")";
    case Json::value_t::array: return "an array";
    case Json::value_t::object: return "an object";
    default: return text;
  }
}

std::string format_number(double v) {
  std::ostringstream out;
  out << v;
  return out.str();
}

enum class Bound { any, non_negative, positive };

//! One JSON value (possibly absent) with its JSON pointer and unit.
class Field {
 public:
  Field(const std::string* file, const Json* value, std::string path, std::string unit)
      : file_(file), value_(value), path_(std::move(path)), unit_(std::move(unit)) {}

  bool present() const { return value_ != nullptr; }
  const std::string& path() const { return path_; }

  [[noreturn]] void fail(const std::string& message) const {
    throw InputError(*file_ + ": " + (path_.empty() ? std::string("/") : path_), message);
  }

  //! Child of an object; absent when this is absent or has no such key.
  Field operator[](std::string_view key) const {
    const Json* child = nullptr;
    if (value_ != nullptr) {
      require_type(Json::value_t::object, "an object");
      auto it = value_->find(key);
      if (it != value_->end()) child = &*it;
    }
    return Field(file_, child, path_ + "/" + pointer_token(key), unit_of_key(key));
  }

  //! Rejects keys this schema does not know (typos would otherwise be silently ignored).
  //! Keys starting with '_' or '$' are comments or schema references and pass.
  void only_keys(std::initializer_list<std::string_view> known) const {
    if (value_ == nullptr) return;
    require_type(Json::value_t::object, "an object");
    for (const auto& [key, unused] : value_->items()) {
      if (key.empty() || key[0] == '_' || key[0] == '$') continue;
      if (std::find(known.begin(), known.end(), key) != known.end()) continue;
      std::string list;
      for (auto k : known) list += (list.empty() ? "" : ", ") + std::string(k);
      (*this)[key].fail("unknown field; expected one of: " + list +
                        " (prefix a key with '_' to keep it as a comment)");
    }
  }

  std::vector<Field> elements(std::size_t min_count, std::size_t max_count,
                              const std::string& what) const {
    const Json& v = require(what);
    if (!v.is_array()) fail("expected an array of " + what + ", got " + describe(v));
    if (v.size() < min_count || v.size() > max_count) {
      std::string count = min_count == max_count ? std::to_string(min_count)
                          : max_count == SIZE_MAX ? "at least " + std::to_string(min_count)
                          : std::to_string(min_count) + " to " + std::to_string(max_count);
      fail("expected " + count + " " + what + ", got " + std::to_string(v.size()));
    }
    std::vector<Field> out;
    for (std::size_t i = 0; i < v.size(); ++i)
      out.emplace_back(file_, &v[i], path_ + "/" + std::to_string(i), unit_);
    return out;
  }

  double number(Bound bound = Bound::any) const {
    const Json& v = require("a number" + bracket_unit());
    if (!v.is_number())
      fail("expected a number" + bracket_unit() + ", got " + describe(v) +
           "; write a plain JSON number without quotes (JSON has no NaN or infinity)");
    const double x = v.get<double>();
    if (!std::isfinite(x)) fail("expected a finite number" + bracket_unit());
    if (bound == Bound::positive && !(x > 0.0))
      fail("must be greater than zero" + bracket_unit() + ", got " + format_number(x));
    if (bound == Bound::non_negative && x < 0.0)
      fail("must not be negative" + bracket_unit() + ", got " + format_number(x));
    return x;
  }
  double number_or(double fallback, Bound bound = Bound::any) const {
    return present() ? number(bound) : fallback;
  }

  int integer(int min_value, int max_value) const {
    const Json& v = require("an integer");
    if (!v.is_number_integer()) fail("expected an integer, got " + describe(v));
    const auto x = v.get<long long>();
    if (x < min_value || x > max_value)
      fail("must be between " + std::to_string(min_value) + " and " + std::to_string(max_value) +
           ", got " + std::to_string(x));
    return static_cast<int>(x);
  }
  int integer_or(int fallback, int min_value, int max_value) const {
    return present() ? integer(min_value, max_value) : fallback;
  }

  bool boolean_or(bool fallback) const {
    if (!present()) return fallback;
    if (!value_->is_boolean()) fail("expected true or false, got " + describe(*value_));
    return value_->get<bool>();
  }

  std::string string(bool allow_empty = false) const {
    const Json& v = require("a string");
    if (!v.is_string()) fail("expected a string, got " + describe(v));
    std::string s = v.get<std::string>();
    if (!allow_empty && s.empty()) fail("must not be empty");
    return s;
  }
  std::string string_or(std::string fallback) const {
    return present() ? string(true) : std::move(fallback);
  }

  //! [x, y, z] of finite numbers.
  Vec3 vec3() const {
    auto items = elements(3, 3, "numbers [x, y, z]" + bracket_unit());
    return {items[0].number(), items[1].number(), items[2].number()};
  }

  //! [min, max] with min < max, both satisfying `bound`.
  std::pair<double, double> range(Bound bound = Bound::any) const {
    auto items = elements(2, 2, "numbers [min, max]" + bracket_unit());
    const double lo = items[0].number(bound), hi = items[1].number(bound);
    if (lo > hi)
      fail("reversed range [" + format_number(lo) + ", " + format_number(hi) + "]" +
           bracket_unit() + "; write [min, max], e.g. [" + format_number(hi) + ", " +
           format_number(lo) + "]");
    if (lo == hi) fail("empty range [" + format_number(lo) + ", " + format_number(hi) + "]" +
                       bracket_unit() + "; min must be below max");
    return {lo, hi};
  }

  std::vector<std::string> lines_or_empty() const {
    std::vector<std::string> out;
    if (!present()) return out;
    for (const Field& line : elements(0, SIZE_MAX, "G-code lines (strings)")) {
      std::string s = line.string(true);
      if (s.find_first_of("\r\n") != std::string::npos)
        line.fail("one G-code line per string; split it at the line break");
      out.push_back(std::move(s));
    }
    return out;
  }

 private:
  std::string bracket_unit() const { return unit_.empty() ? std::string() : " [" + unit_ + "]"; }

  const Json& require(const std::string& what) const {
    if (value_ == nullptr) fail("required field is missing; add " + what);
    return *value_;
  }
  void require_type(Json::value_t type, const char* what) const {
    if (value_->type() != type) fail(std::string("expected ") + what + ", got " + describe(*value_));
  }

  const std::string* file_;
  const Json* value_;
  std::string path_;
  std::string unit_;
};

// Re-reads text that failed to parse to find where (line, column, JSON pointer) and why; also
// rejects duplicate keys, which a DOM parse would silently resolve to the last one.
class JsonLocator : public nlohmann::json_sax<Json> {
 public:
  struct Problem {
    bool has_position = false;            //!< false for duplicate keys: the library gives no offset
    std::size_t byte = 0;                 //!< one past the offending text
    std::string pointer, reason;
  };

  std::optional<Problem> problem;

  bool null() override { return value(); }
  bool boolean(bool) override { return value(); }
  bool number_integer(number_integer_t) override { return value(); }
  bool number_unsigned(number_unsigned_t) override { return value(); }
  bool number_float(number_float_t, const string_t&) override { return value(); }
  bool string(string_t&) override { return value(); }
  bool binary(binary_t&) override { return value(); }
  bool start_object(std::size_t) override {
    frames_.push_back({true, {}, 0, {}});
    return true;
  }
  bool key(string_t& k) override {
    Frame& f = frames_.back();
    f.key = k;
    if (!f.keys.insert(k).second) {
      problem = Problem{false, 0, pointer(), "duplicate key \"" + k + "\"; keep only one"};
      return false;
    }
    return true;
  }
  bool end_object() override { return end_container(); }
  bool start_array(std::size_t) override {
    frames_.push_back({false, {}, 0, {}});
    return true;
  }
  bool end_array() override { return end_container(); }
  bool parse_error(std::size_t position, const std::string&,
                   const nlohmann::detail::exception& ex) override {
    // Keep the library's reason, without its "[json.exception...] parse error at line 1, column 2: ".
    std::string reason = ex.what();
    if (reason.starts_with("[json.exception"))
      if (auto close = reason.find("] "); close != std::string::npos) reason = reason.substr(close + 2);
    if (reason.starts_with("parse error"))
      if (auto colon = reason.find(": "); colon != std::string::npos) reason = reason.substr(colon + 2);
    reason += ex.id == 406 ? "; write a finite number within the range of a double"
                           : "; fix the JSON text there (a profile is one JSON object)";
    problem = Problem{true, position, pointer(), reason};
    return false;
  }

 private:
  struct Frame {
    bool object;
    std::string key;
    std::size_t index;
    std::set<std::string> keys;
  };

  bool value() {
    if (!frames_.empty() && !frames_.back().object) ++frames_.back().index;
    return true;
  }
  bool end_container() {
    frames_.pop_back();
    return value();
  }
  std::string pointer() const {
    std::string out;
    for (const Frame& f : frames_) {
      out += '/';
      out += f.object ? pointer_token(f.key) : std::to_string(f.index);
    }
    return out.empty() ? "/" : out;
  }

  std::vector<Frame> frames_;
};

Json parse_json_file(const fs::path& file) {
  std::ifstream in(file, std::ios::binary);
  if (!in)
    throw InputError(file.string(), "cannot open the machine profile; check the path and permissions");
  const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());

  JsonLocator locator;
  if (Json::sax_parse(text, &locator, Json::input_format_t::json, /*strict=*/true) &&
      !locator.problem)
    return Json::parse(text);

  const JsonLocator::Problem p = locator.problem.value_or(JsonLocator::Problem{false, 0, "/", "not valid JSON"});
  if (!p.has_position) throw InputError(file.string() + ": " + p.pointer, p.reason);
  // The library's position is one past the offending character.
  const std::size_t at = std::min(p.byte > 0 ? p.byte - 1 : 0, text.size());
  std::size_t line = 1, column = 1;
  for (std::size_t i = 0; i < at; ++i) {
    if (text[i] == '\n') {
      ++line;
      column = 1;
    } else {
      ++column;
    }
  }
  throw InputError(file.string() + ":" + std::to_string(line) + ":" + std::to_string(column),
                   "not valid JSON at byte " + std::to_string(at) + " (inside " + p.pointer +
                       "): " + p.reason);
}

AxisSide read_side(const Field& f) {
  const std::string s = f.string();
  if (s == "table") return AxisSide::table;
  if (s == "head") return AxisSide::head;
  f.fail("unknown side \"" + s + "\"; write \"table\" (the axis moves the part) or \"head\" (it moves the tool)");
}

Dialect read_dialect(const Field& f) {
  const std::string s = f.string();
  std::string names;
  for (Dialect d : kDialects) {
    if (s == to_string(d)) return d;
    names += (names.empty() ? "" : ", ") + std::string(to_string(d));
  }
  f.fail("unknown dialect \"" + s + "\"; expected one of: " + names);
}

char read_letter(const Field& f, std::string_view allowed) {
  const std::string s = f.string();
  if (s.size() != 1 || allowed.find(s[0]) == std::string_view::npos) {
    std::string list;
    for (char c : allowed) list += (list.empty() ? "" : ", ") + std::string(1, c);
    f.fail("unknown axis letter \"" + s + "\"; expected one of: " + list);
  }
  return s[0];
}

Vec3 read_direction(const Field& f) {
  const Vec3 d = f.vec3();
  const double length = d.norm();
  if (!(length > 1e-9)) f.fail("zero direction; give the axis direction, e.g. [0, 0, 1]");
  return d / length;  // vendors may write unnormalised directions such as [1, 1, 0]
}

fs::path read_mesh(const Field& f, const fs::path& folder) {
  const fs::path given = f.string();
  const fs::path resolved = (given.is_absolute() ? given : folder / given).lexically_normal();
  std::error_code ec;
  if (!fs::is_regular_file(resolved, ec))
    f.fail("mesh file not found: " + resolved.string() + " (relative paths start at the profile's folder " +
           folder.string() + ")");
  TriangleMesh mesh;
  try {
    mesh = load_obj(resolved);
  } catch (const InputError& e) {
    f.fail(std::string("mesh cannot be read: ") + e.what());
  }
  if (mesh.triangles.empty()) f.fail("mesh " + resolved.string() + " has no triangles; export the part as a closed surface");
  // Collision checks take the mesh as a solid: every edge must join exactly two triangles.
  std::map<std::pair<std::uint32_t, std::uint32_t>, int> edge_use;
  for (const auto& t : mesh.triangles)
    for (int k = 0; k < 3; ++k) {
      const std::uint32_t a = t[std::size_t(k)], b = t[std::size_t((k + 1) % 3)];
      ++edge_use[{std::min(a, b), std::max(a, b)}];
    }
  std::size_t open_edges = 0;
  for (const auto& [edge, uses] : edge_use) open_edges += uses != 2 ? 1 : 0;
  if (open_edges > 0)
    f.fail("mesh " + resolved.string() + " is not closed: " + std::to_string(open_edges) +
           " edges do not join exactly two triangles; close the holes (or merge duplicate vertices) and export again");
  return resolved;
}

LinearAxis read_linear_axis(const Field& f, char expected_letter) {
  f.only_keys({"letter", "range_mm", "max_speed_mm_s", "max_accel_mm_s2"});
  LinearAxis axis;
  axis.letter = read_letter(f["letter"], "XYZ");
  if (axis.letter != expected_letter)
    f["letter"].fail(std::string("expected \"") + expected_letter +
                     "\" here; list the linear axes in the order X, Y, Z");
  std::tie(axis.min_mm, axis.max_mm) = f["range_mm"].range();
  axis.max_speed_mm_s = f["max_speed_mm_s"].number(Bound::positive);
  axis.max_accel_mm_s2 = f["max_accel_mm_s2"].number(Bound::positive);
  return axis;
}

RotaryAxis read_rotary_axis(const Field& f) {
  f.only_keys({"letter", "side", "direction", "pivot_mm", "range_deg", "continuous", "max_speed_deg_s",
               "max_accel_deg_s2"});
  RotaryAxis axis;
  axis.letter = read_letter(f["letter"], "ABCUVW");
  axis.side = read_side(f["side"]);
  axis.direction = read_direction(f["direction"]);
  axis.pivot_mm = f["pivot_mm"].vec3();
  axis.continuous = f["continuous"].boolean_or(false);
  if (axis.continuous) {
    if (f["range_deg"].present())
      f["range_deg"].fail("a continuous axis has no range; remove range_deg or set continuous to false");
    axis.min_rad = -kPi;  // unused when continuous; keeps the struct's documented defaults
    axis.max_rad = kPi;
  } else {
    if (!f["range_deg"].present())
      f["range_deg"].fail("required field is missing; add [min, max] [deg], or \"continuous\": true for "
                          "an axis that turns without limit");
    const auto [lo, hi] = f["range_deg"].range();
    axis.min_rad = deg_to_rad(lo);
    axis.max_rad = deg_to_rad(hi);
  }
  axis.max_speed_rad_s = deg_to_rad(f["max_speed_deg_s"].number(Bound::positive));
  axis.max_accel_rad_s2 = deg_to_rad(f["max_accel_deg_s2"].number(Bound::positive));
  return axis;
}

void read_kinematics(const Field& k, MachineProfile& m) {
  k.only_keys({"configuration", "part_origin_mm", "linear_axes", "rotary_axes"});
  m.configuration = k["configuration"].string();
  m.part_origin_mm = k["part_origin_mm"].vec3();

  const auto linear = k["linear_axes"].elements(3, 3, "linear axes (X, Y, Z)");
  for (std::size_t i = 0; i < 3; ++i) m.linear[i] = read_linear_axis(linear[i], "XYZ"[i]);

  const auto rotary = k["rotary_axes"].elements(2, 2, "rotary axes");
  for (std::size_t i = 0; i < 2; ++i) m.rotary[i] = read_rotary_axis(rotary[i]);

  if (m.rotary[0].letter == m.rotary[1].letter)
    rotary[1]["letter"].fail(std::string("duplicate axis letter \"") + m.rotary[1].letter +
                             "\" (also " + rotary[0]["letter"].path() + "); each axis needs its own letter");
  if (m.rotary[0].side == AxisSide::head && m.rotary[1].side == AxisSide::table)
    rotary[0]["side"].fail("a head axis is listed before a table axis; list table axes first (base out to "
                           "the part), then head axes (carriage out to the tool)");
  if (m.rotary[0].direction.cross(m.rotary[1].direction).norm() < 1e-6)
    rotary[1]["direction"].fail("parallel to " + rotary[0]["direction"].path() +
                                "; two parallel rotary axes cannot tilt the nozzle");
}

void read_tools(const Field& root, MachineProfile& m) {
  const auto tools = root["tools"].elements(1, SIZE_MAX, "tools");
  std::set<std::string> names;
  for (const Field& t : tools) {
    t.only_keys({"name", "offset_mm", "idle_lift_mm"});
    Tool tool;
    tool.name = t["name"].string();
    if (!names.insert(tool.name).second)
      t["name"].fail("duplicate tool name \"" + tool.name + "\"; give each tool its own name");
    tool.offset_mm = t["offset_mm"].vec3();
    tool.idle_lift_mm = t["idle_lift_mm"].number_or(0.0, Bound::non_negative);
    m.tools.push_back(std::move(tool));
  }
  const int last = static_cast<int>(m.tools.size()) - 1;
  const Field support = root["support_tool"];
  if (!support.present()) {
    m.support_tool = std::min(1, last);  // a one-tool machine prints support with the model tool
  } else {
    m.support_tool = support.integer(std::numeric_limits<int>::min(), std::numeric_limits<int>::max());
    if (m.support_tool < 0 || m.support_tool > last)
      support.fail("tool index " + std::to_string(m.support_tool) + " is out of range; /tools has " +
                   std::to_string(m.tools.size()) + " entries (indices 0.." + std::to_string(last) + ")");
  }
}

void read_planner(const Field& p, MachineProfile& m) {
  p.only_keys({"singular_angle_deg", "tip_speed_band_mm_s", "target_speed_mm_s", "tip_clearance_mm",
               "singular_axis_tolerance_deg"});
  const double singular_deg = p["singular_angle_deg"].number_or(rad_to_deg(m.singular_angle_rad), Bound::positive);
  if (singular_deg >= 90.0)
    p["singular_angle_deg"].fail("must be below 90 [deg], got " + format_number(singular_deg));
  m.singular_angle_rad = deg_to_rad(singular_deg);
  if (p["tip_speed_band_mm_s"].present())
    std::tie(m.tip_speed_min_mm_s, m.tip_speed_max_mm_s) = p["tip_speed_band_mm_s"].range(Bound::positive);
  m.target_speed_mm_s = p["target_speed_mm_s"].number_or(m.target_speed_mm_s, Bound::positive);
  if (m.target_speed_mm_s < m.tip_speed_min_mm_s || m.target_speed_mm_s > m.tip_speed_max_mm_s)
    p["target_speed_mm_s"].fail(format_number(m.target_speed_mm_s) + " mm/s is outside the tip speed band [" +
                                format_number(m.tip_speed_min_mm_s) + ", " + format_number(m.tip_speed_max_mm_s) +
                                "] mm/s (" + p["tip_speed_band_mm_s"].path() + "); choose a speed inside it");
  m.tip_clearance_mm = p["tip_clearance_mm"].number_or(m.tip_clearance_mm, Bound::non_negative);
  const Field tolerance = p["singular_axis_tolerance_deg"];
  const double tolerance_deg = tolerance.number_or(0.0, Bound::non_negative);
  if (tolerance_deg > 45.0)
    tolerance.fail("must be at most 45 [deg], got " + format_number(tolerance_deg) +
                   "; a few degrees (e.g. the singular angle) keep the nozzle near the orientation asked for");
  m.singular_axis_tolerance_rad = deg_to_rad(tolerance_deg);
}

void read_extrusion(const Field& e, MachineProfile& m) {
  e.only_keys({"filament_diameter_mm", "multiplier", "default_width_mm", "thickness_range_mm",
               "volume_rate_range_mm3_s"});
  m.filament_diameter_mm = e["filament_diameter_mm"].number_or(m.filament_diameter_mm, Bound::positive);
  m.extrusion_multiplier = e["multiplier"].number_or(m.extrusion_multiplier, Bound::positive);
  m.default_width_mm = e["default_width_mm"].number_or(m.default_width_mm, Bound::positive);
  if (e["thickness_range_mm"].present())
    std::tie(m.thickness_min_mm, m.thickness_max_mm) = e["thickness_range_mm"].range(Bound::positive);
  if (e["volume_rate_range_mm3_s"].present())
    std::tie(m.volume_rate_min_mm3_s, m.volume_rate_max_mm3_s) = e["volume_rate_range_mm3_s"].range(Bound::non_negative);
}

void read_controller(const Field& g, MachineProfile& m) {
  const Field controller = g["controller"];
  const std::string name = controller.present() ? controller.string() : "generic";
  if (name == "linuxcnc") m.controller = Controller::linuxcnc;
  else if (name != "generic") controller.fail("unknown controller \"" + name + "\"; expected generic or linuxcnc");
  const Field axis = g["extruder_axis"];
  if (m.controller != Controller::linuxcnc) {
    if (axis.present())
      axis.fail("only a LinuxCNC controller drives the extruder as an axis; remove this field or set "
                "/gcode/controller to \"linuxcnc\"");
    return;
  }
  if (!axis.present())
    g.fail("a LinuxCNC controller drives the extruder as an axis of its own: name it in \"extruder_axis\" (the "
           "letter its INI gives the extruder, e.g. \"B\" where no B axis turns)");
  m.extruder_letter = read_letter(axis, "UVWABC");
}

//! The longest line LinuxCNC 2.9's interpreter reads: 253 characters are "Command too long".
constexpr std::size_t kLinuxcncLineLimit = 252;

//! LinuxCNC refuses what a generic firmware takes: E words, M82/M83, G92 E, long lines; and before
//! an M68 (switchkins switches the kinematics with one) it wants M66 ... L0, which waits for motion
//! to stop.
void check_linuxcnc_lines(const Field& f, const std::vector<std::string>& lines, char extruder) {
  bool synced = false;
  const std::vector<Field> fields = lines.empty() ? std::vector<Field>{} : f.elements(0, SIZE_MAX, "lines");
  for (std::size_t i = 0; i < lines.size(); ++i) {
    std::string code = lines[i].substr(0, lines[i].find(';'));
    for (char& c : code) c = char(std::toupper(static_cast<unsigned char>(c)));
    const auto has_word = [&](const char* word) {
      for (std::size_t p = code.find(word); p != std::string::npos; p = code.find(word, p + 1)) {
        const std::size_t end = p + std::strlen(word);
        if (end == code.size() || !std::isdigit(static_cast<unsigned char>(code[end]))) return true;
      }
      return false;
    };
    const Field& line = fields[i];
    if (lines[i].size() > kLinuxcncLineLimit) line.fail("longer than the 252 characters LinuxCNC reads in a line; split it");
    if (has_word("M82") || has_word("M83"))
      line.fail("LinuxCNC has no M82/M83: the extruder is axis " + std::string(1, extruder) + "; remove the line");
    // M66/M67/M68 name their I/O channel with E; anywhere else an E word is the extruder's.
    bool e_word = false;
    for (std::size_t p = code.find('E'); p != std::string::npos; p = code.find('E', p + 1))
      e_word = e_word || (p + 1 < code.size() && std::strchr("0123456789.+-", code[p + 1]));
    if (e_word && !has_word("M66") && !has_word("M67") && !has_word("M68"))
      line.fail("LinuxCNC has no E word: the extruder is axis " + std::string(1, extruder) +
                " (G92 " + std::string(1, extruder) + "0 to zero it); rewrite the line");
    if (has_word("M66") && code.find('L') != std::string::npos) synced = true;
    if (has_word("M68") && !synced)
      line.fail("an M68, which may switch the kinematics, must follow \"M66 E0 L0\" (it waits for motion to stop, "
                "as LinuxCNC's own configurations do); add that line before it");
  }
}

void read_gcode(const Field& g, MachineProfile& m) {
  g.only_keys({"dialect", "controller", "extruder_axis", "precision", "start", "end", "min_feedrate_mm_s",
               "min_travel_feedrate_mm_s"});
  m.dialect = read_dialect(g["dialect"]);
  read_controller(g, m);
  for (const char* key : {"min_feedrate_mm_s", "min_travel_feedrate_mm_s"}) {
    const Field floor = g[key];
    if (!floor.present()) continue;
    if (m.dialect != Dialect::marlin)
      floor.fail("only Marlin has a minimum feedrate; remove this field or set /gcode/dialect to \"marlin\"");
    (key == std::string_view("min_feedrate_mm_s") ? m.min_feedrate_mm_s : m.min_travel_feedrate_mm_s) =
        floor.number(Bound::non_negative);
  }
  const Field precision = g["precision"];
  precision.only_keys({"linear", "rotary", "extrusion"});
  m.precision_linear = precision["linear"].integer_or(m.precision_linear, 0, 9);
  m.precision_rotary = precision["rotary"].integer_or(m.precision_rotary, 0, 9);
  m.precision_extrusion = precision["extrusion"].integer_or(m.precision_extrusion, 0, 9);
  m.start_gcode = g["start"].lines_or_empty();
  m.end_gcode = g["end"].lines_or_empty();
  if (m.controller == Controller::linuxcnc) {
    check_linuxcnc_lines(g["start"], m.start_gcode, m.extruder_letter);
    check_linuxcnc_lines(g["end"], m.end_gcode, m.extruder_letter);
  }
}

void read_travel(const Field& t, MachineProfile& m) {
  t.only_keys({"retract_mm", "retract_speed_mm_s", "lift_mm", "travel_speed_mm_s", "safe_z_mm",
               "reorient_threshold_deg"});
  TravelSettings& s = m.travel;
  s.retract_mm = t["retract_mm"].number_or(s.retract_mm, Bound::non_negative);
  s.retract_speed_mm_s = t["retract_speed_mm_s"].number_or(s.retract_speed_mm_s, Bound::positive);
  s.lift_mm = t["lift_mm"].number_or(s.lift_mm, Bound::non_negative);
  s.travel_speed_mm_s = t["travel_speed_mm_s"].number_or(s.travel_speed_mm_s, Bound::positive);
  s.safe_z_mm = t["safe_z_mm"].number_or(s.safe_z_mm);
  const LinearAxis& z = m.linear[2];
  if (s.safe_z_mm != 0.0 && (s.safe_z_mm < z.min_mm || s.safe_z_mm > z.max_mm))
    t["safe_z_mm"].fail(format_number(s.safe_z_mm) + " mm is outside the Z range [" + format_number(z.min_mm) +
                        ", " + format_number(z.max_mm) + "] mm; choose a reachable height, or 0 for none");
  s.reorient_threshold_rad =
      deg_to_rad(t["reorient_threshold_deg"].number_or(rad_to_deg(s.reorient_threshold_rad), Bound::non_negative));
}

struct Problem {
  std::string pointer;                    //!< JSON pointer of the field
  std::string message;                    //!< what is wrong and what to fix
};

//! The JSON value at `pointer`, or null when absent.
const Json* value_at(const Json& root, const std::string& pointer) {
  try {
    const Json::json_pointer p(pointer);
    return root.contains(p) ? &root.at(p) : nullptr;
  } catch (const Json::exception&) {
    return nullptr;
  }
}

//! valijson's context ("<root>", "[kinematics]", "[0]", ...) as a JSON pointer.
std::string context_pointer(const std::vector<std::string>& context) {
  std::string out;
  for (const std::string& part : context) {
    if (part.size() < 2 || part.front() != '[' || part.back() != ']') continue;  // "<root>"
    out += "/" + pointer_token(std::string_view(part).substr(1, part.size() - 2));
  }
  return out;
}

std::string quoted_name(const std::string& description) {
  const auto open = description.rfind('\'', description.size() - 3);
  const auto close = description.rfind('\'');
  if (open == std::string::npos || close <= open) return {};
  return description.substr(open + 1, close - open - 1);
}

//! Every place the profile breaks the schema, one problem per field, in document order of the
//! validator. Summary errors ("failed to validate item #2") are left out: their leaves say more.
std::vector<Problem> schema_problems(const Json& doc) {
  std::vector<Problem> out;
  std::set<std::string> seen;
  for (const SchemaViolation& error : schema_violations(doc)) {
    const std::string& d = error.description;
    if (d.starts_with("Failed to validate") || d.starts_with("Cannot validate item")) continue;
    std::string pointer = context_pointer(error.context);
    std::string message;
    if (d.starts_with("Missing required property")) {
      const std::string key = quoted_name(d);
      pointer += "/" + pointer_token(key);
      message = "required field is missing; add it (see machine_profiles/schema/machine_profile.schema.json)";
    } else if (d.starts_with("Object contains a property")) {
      pointer += "/" + pointer_token(quoted_name(d));
      message = "unknown field; check the spelling (prefix a key with '_' to keep it as a comment)";
    } else {
      const Json* v = value_at(doc, pointer);
      const std::string got = v ? ", got " + describe(*v) : std::string();
      const std::string key = pointer.substr(pointer.rfind('/') + 1);
      const std::string unit = unit_of_key(key);
      if (d.starts_with("Value type not permitted"))
        message = unit.empty() ? "wrong type" + got + "; write the type the schema gives for this field"
                               : "expected a number [" + unit + "]" + got + "; write a plain JSON number without quotes";
      else if (d.starts_with("Failed to match against any enum"))
        message = "not one of the allowed values" + got;
      else
        message = d + got;
    }
    if (pointer.empty()) pointer = "/";
    if (seen.insert(pointer).second) out.push_back({pointer, message});
  }
  return out;
}

MachineProfile read_profile(const Json& json, const fs::path& absolute_file, std::vector<Problem>& problems);

}  // namespace

MachineProfile load_machine_profile(const fs::path& file) {
  std::error_code ec;
  const fs::path absolute_file = fs::absolute(file, ec).lexically_normal();
  const Json json = parse_json_file(absolute_file);
  const std::string file_name = absolute_file.string();

  // The schema finds every structural problem at once; the field reader, section by section,
  // gives the precise message (unit, what to write) and checks what a schema cannot (ordered
  // ranges, meshes, the chain). The error lists them all, each naming its field; where both name
  // the same field the reader's message is kept.
  const std::vector<Problem> schema = schema_problems(json);
  std::vector<Problem> all;
  MachineProfile m = read_profile(json, absolute_file, all);
  if (all.empty() && schema.empty()) return m;
  std::set<std::string> named;
  for (const Problem& p : all) named.insert(p.pointer);
  for (const Problem& p : schema)
    if (!named.count(p.pointer)) all.push_back(p);
  std::string message = all.front().message;
  for (std::size_t i = 1; i < all.size(); ++i) message += "\n" + file_name + ": " + all[i].pointer + ": " + all[i].message;
  if (all.size() > 1) message += "\n(" + std::to_string(all.size()) + " problems in " + file_name + ")";
  throw InputError(file_name + ": " + all.front().pointer, message);
}

namespace {

//! Runs each section's reader on its own, so one broken section does not hide the problems of
//! the next: its InputError becomes a problem naming the field. Returns whether it read cleanly.
class SectionAttempt {
 public:
  SectionAttempt(const std::string& file_name, std::vector<Problem>& problems)
      : file_name_(file_name), problems_(problems) {}

  template <class Read>
  bool operator()(const Read& read) const {
    try {
      read();
      return true;
    } catch (const InputError& e) {
      const std::string& where = e.where();
      const std::string prefix = file_name_ + ": ";
      problems_.push_back({where.starts_with(prefix) ? where.substr(prefix.size()) : where,
                           std::string(e.what()).substr(where.size() + 2)});
      return false;
    }
  }

 private:
  const std::string& file_name_;
  std::vector<Problem>& problems_;
};

//! The platform, the head and the further machine parts; true when the platform's height read.
bool read_machine_meshes(const Field& root, const fs::path& folder, MachineProfile& m, const SectionAttempt& attempt) {
  const Field platform = root["platform"];
  const bool platform_ok = attempt([&] {
    platform.only_keys({"top_z_mm", "mesh"});
    m.platform_top_z_mm = platform["top_z_mm"].number();
  });
  attempt([&] { m.platform_mesh = read_mesh(platform["mesh"], folder); });
  const Field head = root["head"];
  attempt([&] {
    head.only_keys({"mesh"});
    m.head_mesh = read_mesh(head["mesh"], folder);
  });
  const Field parts = root["machine_parts"];
  if (parts.present())
    attempt([&] {
      for (const Field& part : parts.elements(0, SIZE_MAX, "machine parts")) {
        part.only_keys({"name", "mesh", "rides_with"});
        MachineProfile::Part out;
        out.name = part["name"].string();
        const std::string rides = part["rides_with"].string();
        if (rides != "table" && rides != "frame")
          part["rides_with"].fail("unknown value \"" + rides +
                                  "\"; write \"table\" (the part moves with the platform, like a clamp) or "
                                  "\"frame\" (it stays fixed in the machine frame)");
        out.on_table = rides == "table";
        out.mesh = read_mesh(part["mesh"], folder);
        m.machine_parts.push_back(std::move(out));
      }
    });
  return platform_ok;
}

//! RepRapFirmware counts an axis in the feed distance only when it is declared linear (M584 S0),
//! the default for U, V, W; A, B, C default to rotational and would change what F means.
void check_rrf_letters(const Field& root, const MachineProfile& m, const SectionAttempt& attempt) {
  if (m.dialect != Dialect::rrf_combined) return;
  for (std::size_t i = 0; i < 2; ++i)
    attempt([&] {
      if (std::string_view("UVW").find(m.rotary[i].letter) == std::string_view::npos)
        root["kinematics"]["rotary_axes"].elements(2, 2, "rotary axes")[i]["letter"].fail(
            std::string("rrf_combined needs the rotaries on U, V or W (RepRapFirmware declares those linear, so F "
                        "covers them); \"") + m.rotary[i].letter + "\" is rotational there: use U, V or W, or dialect rs274");
    });
}

MachineProfile read_profile(const Json& json, const fs::path& absolute_file, std::vector<Problem>& problems) {
  const std::string file_name = absolute_file.string();
  const Field root(&file_name, &json, "", "");
  // A check across sections runs only when the sections it reads were fine.
  const SectionAttempt attempt(file_name, problems);

  MachineProfile m;
  m.source = absolute_file;
  attempt([&] {
    root.only_keys({"schema_version", "name", "description", "kinematics", "tools", "support_tool", "planner",
                    "extrusion", "platform", "head", "machine_parts", "gcode", "travel"});
  });
  attempt([&] {
    const int version = root["schema_version"].integer(0, std::numeric_limits<int>::max());
    if (version != kSchemaVersion)
      root["schema_version"].fail("schema version " + std::to_string(version) + " is not supported; this build reads " +
                                  std::to_string(kSchemaVersion));
  });
  attempt([&] { m.name = root["name"].string(); });
  attempt([&] { m.description = root["description"].string_or(""); });

  const bool kinematics_ok = attempt([&] { read_kinematics(root["kinematics"], m); });
  attempt([&] { read_tools(root, m); });
  attempt([&] { read_planner(root["planner"], m); });
  attempt([&] { read_extrusion(root["extrusion"], m); });
  const bool platform_ok = read_machine_meshes(root, absolute_file.parent_path(), m, attempt);
  const bool gcode_ok = attempt([&] { read_gcode(root["gcode"], m); });
  if (kinematics_ok) attempt([&] { read_travel(root["travel"], m); });

  if (kinematics_ok && gcode_ok) check_rrf_letters(root, m, attempt);
  if (kinematics_ok && gcode_ok && m.extruder_is_axis())
    attempt([&] {
      for (const RotaryAxis& r : m.rotary)
        if (r.letter == m.extruder_letter)
          root["gcode"]["extruder_axis"].fail(std::string("axis ") + r.letter +
                                              " is a rotary axis of this machine; give the extruder a letter of its own");
    });
  // The part stands on the platform: its origin cannot lie below the platform surface.
  if (kinematics_ok && platform_ok && m.platform_top_part_z_mm() > 1e-9)
    attempt([&] {
      root["platform"]["top_z_mm"].fail("the platform top (" + format_number(m.platform_top_z_mm) +
                                        " mm) is above the part origin (/kinematics/part_origin_mm z = " +
                                        format_number(m.part_origin_mm.z()) +
                                        " mm); put the part origin on or just above the platform surface");
    });
  return m;
}

}  // namespace

fs::path resolve_machine_profile(const std::string& name_or_path) {
  if (name_or_path.empty())
    throw InputError("", "empty machine profile name; give a profile name or a path to a .json file");
  std::error_code ec;
  const fs::path given(name_or_path);
  if (fs::is_regular_file(given, ec)) return fs::absolute(given, ec).lexically_normal();
  if (name_or_path.find('/') != std::string::npos || given.extension() == ".json")
    throw InputError(name_or_path, "machine profile file not found; check the path");

  // Candidate folders: machine_profiles/ in the working directory and each parent (a checkout),
  // then the installed data folder.
  std::vector<fs::path> folders;
  for (fs::path dir = fs::current_path(ec); !dir.empty(); dir = dir.parent_path()) {
    folders.push_back(dir / "machine_profiles");
    if (dir == dir.root_path()) break;
  }
  folders.emplace_back(fs::path(MAAM_DATA_DIR) / "machine_profiles");

  std::set<std::string> available;
  for (const fs::path& folder : folders) {
    const fs::path candidate = folder / (name_or_path + ".json");
    if (fs::is_regular_file(candidate, ec)) return candidate.lexically_normal();
    if (!fs::is_directory(folder, ec)) continue;
    for (const auto& entry : fs::directory_iterator(folder, ec))
      if (entry.path().extension() == ".json") available.insert(entry.path().stem().string());
  }

  std::string message = "no machine profile named \"" + name_or_path + "\"; looked for <name>.json in:";
  for (const fs::path& folder : folders) message += "\n  " + folder.string();
  message += "\navailable profiles: ";
  if (available.empty()) {
    message += "none found";
  } else {
    std::string list;
    for (const std::string& n : available) list += (list.empty() ? "" : ", ") + n;
    message += list;
  }
  message += "\npass one of these names or a path to a profile .json file";
  throw InputError(name_or_path, message);
}

}  // namespace maam
