#include "maam/machine/profile_tools.hpp"

#include <algorithm>
#include <cmath>
#include <fmt/format.h>
#include <limits>
#include <vector>

#include "maam/error.hpp"
#include "maam/io/mesh.hpp"

namespace maam {
namespace {

std::string vec(const Vec3& v) { return fmt::format("[{:g}, {:g}, {:g}]", v.x(), v.y(), v.z()); }

const char* side_name(AxisSide s) { return s == AxisSide::table ? "table" : "head"; }

//! Every resolved value of the profile with its unit.
void describe_values(const MachineProfile& m, std::string& out) {
  auto line = [&out](const std::string& s) { out += s + "\n"; };
  line(fmt::format("name: {}", m.name));
  line(fmt::format("file: {}", m.source.string()));
  if (!m.description.empty()) line(fmt::format("description: {}", m.description));
  line(fmt::format("configuration: {}", m.configuration));
  line(fmt::format("part origin at the zero pose: {} mm (machine frame)", vec(m.part_origin_mm)));
  line("linear axes:");
  for (const LinearAxis& a : m.linear)
    line(fmt::format("  {}: range [{:g}, {:g}] mm, max speed {:g} mm/s, max accel {:g} mm/s^2", a.letter, a.min_mm,
                     a.max_mm, a.max_speed_mm_s, a.max_accel_mm_s2));
  line("rotary axes (chain order):");
  for (const RotaryAxis& a : m.rotary) {
    const std::string range = a.continuous ? std::string("continuous")
                                           : fmt::format("range [{:g}, {:g}] deg", rad_to_deg(a.min_rad), rad_to_deg(a.max_rad));
    line(fmt::format("  {}: {} side, direction {}, pivot {} mm, {}, max speed {:g} deg/s, max accel {:g} deg/s^2",
                     a.letter, side_name(a.side), vec(a.direction), vec(a.pivot_mm), range,
                     rad_to_deg(a.max_speed_rad_s), rad_to_deg(a.max_accel_rad_s2)));
  }
  line("tools:");
  for (std::size_t i = 0; i < m.tools.size(); ++i)
    line(fmt::format("  {} {}: offset {} mm{}", i, m.tools[i].name, vec(m.tools[i].offset_mm),
                     int(i) == m.support_tool ? " (support)" : ""));
  line(fmt::format("planner: singular angle {:g} deg, tip-speed band [{:g}, {:g}] mm/s, target {:g} mm/s, tip clearance {:g} mm",
                   rad_to_deg(m.singular_angle_rad), m.tip_speed_min_mm_s, m.tip_speed_max_mm_s, m.target_speed_mm_s,
                   m.tip_clearance_mm));
  if (m.singular_axis_tolerance_rad > 0.0)
    line(fmt::format("planner: nozzle axes turned up to {:g} deg about the singular direction to keep its axis's rate",
                     rad_to_deg(m.singular_axis_tolerance_rad)));
  line(fmt::format("extrusion: filament {:g} mm, multiplier {:g}, default width {:g} mm, thickness [{:g}, {:g}] mm",
                   m.filament_diameter_mm, m.extrusion_multiplier, m.default_width_mm, m.thickness_min_mm,
                   m.thickness_max_mm));
  line(fmt::format("platform: top z {:g} mm (part frame z {:g} mm), mesh {}", m.platform_top_z_mm,
                   m.platform_top_part_z_mm(), m.platform_mesh.string()));
  line(fmt::format("head: mesh {}", m.head_mesh.string()));
  for (const MachineProfile::Part& part : m.machine_parts)
    line(fmt::format("machine part {}: {}, mesh {}", part.name,
                     part.on_table ? "rides with the table" : "fixed in the frame", part.mesh.string()));
  line(fmt::format("gcode: dialect {}, decimals X/Y/Z {}, rotary {}, E {}, {} start and {} end lines",
                   to_string(m.dialect), m.precision_linear, m.precision_rotary, m.precision_extrusion,
                   m.start_gcode.size(), m.end_gcode.size()));
  if (m.extruder_is_axis())
    line(fmt::format("  controller {}: the extruder is axis {} (absolute), lines of at most {} characters",
                     to_string(m.controller), m.extruder_letter, m.line_limit()));
  if (m.dialect == Dialect::marlin)
    line(fmt::format("  Marlin minimum feedrates: {:g} mm/s printing (M205 S), {:g} mm/s travel (M205 T)",
                     m.min_feedrate_mm_s, m.min_travel_feedrate_mm_s));
  line(fmt::format("travel: retract {:g} mm at {:g} mm/s, lift {:g} mm, speed {:g} mm/s, safe z {:g} mm, reorient above {:g} deg",
                   m.travel.retract_mm, m.travel.retract_speed_mm_s, m.travel.lift_mm, m.travel.travel_speed_mm_s,
                   m.travel.safe_z_mm, rad_to_deg(m.travel.reorient_threshold_rad)));
}

//! What follows from the values: tip-speed range, volume rates, workspace, the singular cone.
void describe_derived(const MachineProfile& m, std::string& out) {
  auto line = [&out](const std::string& s) { out += s + "\n"; };
  line("derived:");
  // The tip can never outrun the slowest linear axis on a straight move of it alone.
  double slowest_mm_s = std::numeric_limits<double>::infinity();
  for (const LinearAxis& a : m.linear) slowest_mm_s = std::min(slowest_mm_s, a.max_speed_mm_s);
  line(fmt::format("  tip-speed range: [{:g}, {:g}] mm/s (the band, capped by the slowest linear axis, {:g} mm/s)",
                   m.tip_speed_min_mm_s, std::min(m.tip_speed_max_mm_s, slowest_mm_s), slowest_mm_s));
  const double bead_min_mm2 = m.default_width_mm * m.thickness_min_mm;
  const double bead_max_mm2 = m.default_width_mm * m.thickness_max_mm;
  line(fmt::format("  volume rate over the band at the default width: [{:g}, {:g}] mm^3/s (thinnest bead) to "
                   "[{:g}, {:g}] mm^3/s (thickest)",
                   m.tip_speed_min_mm_s * bead_min_mm2, m.tip_speed_max_mm_s * bead_min_mm2,
                   m.tip_speed_min_mm_s * bead_max_mm2, m.tip_speed_max_mm_s * bead_max_mm2));
  if (m.volume_rate_max_mm3_s > 0.0) {
    // Every bead of the default width and any thickness in range must be fed: the intersection.
    const double v_lo = m.volume_rate_min_mm3_s / bead_min_mm2, v_hi = m.volume_rate_max_mm3_s / bead_max_mm2;
    line(fmt::format("  extruder volume rate [{:g}, {:g}] mm^3/s allows tip speeds [{:g}, {:g}] mm/s for every bead "
                     "of the default width{}",
                     m.volume_rate_min_mm3_s, m.volume_rate_max_mm3_s, v_lo, v_hi,
                     v_lo > m.tip_speed_min_mm_s || v_hi < m.tip_speed_max_mm_s
                         ? "; the profile's band reaches outside it: narrow planner.tip_speed_band_mm_s"
                         : "; the profile's band lies inside it"));
  }
  const KinematicChain chain = m.chain();
  const Vec3 offset = m.tools.empty() ? Vec3::Zero() : m.tools[0].offset_mm;
  // At the zero pose the part frame is the machine frame shifted by the part origin.
  const Vec3 lo(m.linear[0].min_mm, m.linear[1].min_mm, m.linear[2].min_mm);
  const Vec3 hi(m.linear[0].max_mm, m.linear[1].max_mm, m.linear[2].max_mm);
  const Vec3 tip0 = chain.forward(AxisConfig{}, offset).tip_mm;  // linear axes at 0
  line(fmt::format("  workspace at the zero pose (tool 0, nozzle along part +Z): x [{:g}, {:g}], y [{:g}, {:g}], z [{:g}, {:g}] mm "
                   "in the part frame",
                   lo.x() + tip0.x(), hi.x() + tip0.x(), lo.y() + tip0.y(), hi.y() + tip0.y(), lo.z() + tip0.z(),
                   hi.z() + tip0.z()));
  const double alpha = m.singular_angle_rad;
  line(fmt::format("  singular cone: half angle {:g} deg about {} (part frame, both poles); axis {} is undetermined "
                   "there; {:.3f}% of nozzle directions lie inside",
                   rad_to_deg(alpha), vec(chain.singular_direction()), m.rotary[std::size_t(chain.singular_axis())].letter,
                   100.0 * (1.0 - std::cos(alpha))));
  const RotaryAxis& c_axis = m.rotary[std::size_t(chain.singular_axis())];
  // A half-turn of the singular axis at its top speed: the slowest reorientation a singular
  // region can force between two waypoints.
  line(fmt::format("  half a turn of {} takes {:.3f} s at its top speed", c_axis.letter, kPi / c_axis.max_speed_rad_s));
}

}  // namespace

std::string describe_profile(const MachineProfile& m) {
  std::string out;
  describe_values(m, out);
  describe_derived(m, out);
  return out;
}

AxisConfig parse_pose(const MachineProfile& m, const std::string& text) {
  AxisConfig q;
  std::string letters;
  for (const LinearAxis& a : m.linear) letters += a.letter;
  for (const RotaryAxis& a : m.rotary) letters += a.letter;
  std::size_t pos = 0;
  while (pos < text.size()) {
    std::size_t end = text.find(',', pos);
    if (end == std::string::npos) end = text.size();
    const std::string word = text.substr(pos, end - pos);
    pos = end + 1;
    if (word.empty()) continue;
    const std::size_t eq = word.find('=');
    if (eq != 1)
      throw InputError("--pose", "\"" + word + "\": write LETTER=VALUE, e.g. " + std::string(1, letters[3]) +
                                     "=30 (mm for " + letters.substr(0, 3) + ", deg for " + letters.substr(3) + ")");
    const char letter = char(std::toupper(static_cast<unsigned char>(word[0])));
    const std::string number = word.substr(2);
    char* stop = nullptr;
    const double v = std::strtod(number.c_str(), &stop);
    if (number.empty() || stop != number.c_str() + number.size() || !std::isfinite(v))
      throw InputError("--pose", "\"" + word + "\": the value must be a finite number");
    const std::size_t slot = letters.find(letter);
    if (slot == std::string::npos)
      throw InputError("--pose", "\"" + word + "\": this machine has no axis " + std::string(1, letter) +
                                     "; its axes are " + letters);
    if (slot < 3) q.linear_mm[int(slot)] = v;
    else q.rotary_rad[slot - 3] = deg_to_rad(v);
  }
  return q;
}

namespace {

struct View {
  const char* title;
  int right, up;         //!< machine coordinates drawn to the right and up
  Vec3 toward_viewer;    //!< for back-face culling and depth order
};

struct Shape {
  std::vector<Vec3> corners;  //!< machine frame
  const char* fill;
  double depth = 0.0;
};

struct AxisLine {
  Vec3 a, b;
  char letter;
};

//! A mesh placed in the machine frame, as seen from the view: faces towards the viewer only.
struct PlacedMesh {
  const TriangleMesh* mesh;
  Eigen::Isometry3d to_machine;
  const char* fill;
};

//! What a pose puts where, in the machine frame.
struct Scene {
  std::vector<PlacedMesh> meshes;
  std::vector<AxisLine> axis_lines;
  Vec3 tip = Vec3::Zero();
  Eigen::Isometry3d part = Eigen::Isometry3d::Identity();  //!< part frame to machine frame
  const std::vector<std::vector<Vec3>>* part_polylines = nullptr;  //!< part frame
};

//! Rotary axis lines where the chain puts them: a table axis moves with the table axes before it,
//! a head axis with the carriage and the head axes before it.
std::vector<AxisLine> rotary_axis_lines(const MachineProfile& m, const AxisConfig& q) {
  std::vector<AxisLine> axis_lines;
  Eigen::Isometry3d carrier_table = Eigen::Isometry3d::Identity();
  Eigen::Isometry3d carrier_head = Eigen::Isometry3d::Identity();
  carrier_head.translate(q.linear_mm);
  for (int i = 0; i < 2; ++i) {
    const RotaryAxis& axis = m.rotary[std::size_t(i)];
    const Eigen::Isometry3d& carrier = axis.side == AxisSide::table ? carrier_table : carrier_head;
    const Vec3 pivot = carrier * axis.pivot_mm;
    const Vec3 dir = carrier.linear() * axis.direction;
    axis_lines.push_back({pivot - 90.0 * dir, pivot + 90.0 * dir, axis.letter});
    Eigen::Isometry3d turn = Eigen::Isometry3d::Identity();
    turn.translate(axis.pivot_mm);
    turn.rotate(Eigen::AngleAxisd(q.rotary_rad[std::size_t(i)], axis.direction));
    turn.translate(-axis.pivot_mm);
    (axis.side == AxisSide::table ? carrier_table : carrier_head) = carrier * turn;
  }
  return axis_lines;
}

//! The faces that look towards the viewer, back to front.
std::vector<Shape> visible_faces(const Scene& scene, const View& view) {
  std::vector<Shape> shapes;
  for (const PlacedMesh& placed : scene.meshes)
    for (const auto& tri : placed.mesh->triangles) {
      Shape s;
      for (int k = 0; k < 3; ++k) s.corners.push_back(placed.to_machine * placed.mesh->vertices[tri[std::size_t(k)]].cast<double>());
      const Vec3 normal = (s.corners[1] - s.corners[0]).cross(s.corners[2] - s.corners[0]);
      if (normal.dot(view.toward_viewer) <= 0.0) continue;  // faces away
      s.fill = placed.fill;
      s.depth = (s.corners[0] + s.corners[1] + s.corners[2]).dot(view.toward_viewer) / 3.0;
      shapes.push_back(std::move(s));
    }
  std::stable_sort(shapes.begin(), shapes.end(), [](const Shape& a, const Shape& b) { return a.depth < b.depth; });
  return shapes;
}

constexpr double kPanel = 420.0, kMargin = 30.0;

//! Text as SVG character data.
std::string xml_text(const std::string& text) {
  std::string out;
  for (const char c : text) {
    if (c == '<') out += "&lt;";
    else if (c == '>') out += "&gt;";
    else if (c == '&') out += "&amp;";
    else out += c;
  }
  return out;
}

//! Panel `v` of the picture: the faces, the rotary axes, the part frame's axes and the tip.
void draw_view(std::string& svg, const Scene& scene, const View& view, int v) {
  const std::vector<Shape> shapes = visible_faces(scene, view);
  double min_r = std::numeric_limits<double>::infinity(), max_r = -min_r, min_u = min_r, max_u = -min_r;
  auto grow = [&](const Vec3& p) {
    min_r = std::min(min_r, p[view.right]);
    max_r = std::max(max_r, p[view.right]);
    min_u = std::min(min_u, p[view.up]);
    max_u = std::max(max_u, p[view.up]);
  };
  for (const Shape& s : shapes) for (const Vec3& c : s.corners) grow(c);
  for (const AxisLine& a : scene.axis_lines) { grow(a.a); grow(a.b); }
  grow(scene.tip);
  if (scene.part_polylines)
    for (const auto& line : *scene.part_polylines)
      for (const Vec3& p : line) grow(scene.part * p);
  const double scale = (kPanel - 2 * kMargin) / std::max({max_r - min_r, max_u - min_u, 1.0});
  const double x0 = v * kPanel + kMargin, y0 = kPanel - kMargin;
  auto px = [&](const Vec3& p) {
    return std::pair<double, double>{x0 + (p[view.right] - min_r) * scale, y0 - (p[view.up] - min_u) * scale};
  };
  svg += fmt::format("<text x=\"{:.0f}\" y=\"18\">{}</text>\n", x0, view.title);
  svg += "<g stroke=\"#304050\" stroke-width=\"0.2\" stroke-opacity=\"0.5\" stroke-linejoin=\"round\">\n";
  for (const Shape& s : shapes) {
    svg += "<polygon points=\"";
    for (const Vec3& c : s.corners) {
      const auto [x, y] = px(c);
      svg += fmt::format("{:.2f},{:.2f} ", x, y);
    }
    svg += fmt::format("\" fill=\"{}\"/>\n", s.fill);
  }
  svg += "</g>\n";
  if (scene.part_polylines) {
    // The print rides with the part: drawn over the faces, so it shows wherever the head is.
    std::string d;
    for (const auto& line : *scene.part_polylines)
      for (std::size_t k = 0; k < line.size(); ++k) {
        const auto [x, y] = px(scene.part * line[k]);
        d += fmt::format("{}{:.1f} {:.1f}", k == 0 ? "M" : "L", x, y);
      }
    if (!d.empty())
      svg += fmt::format("<path class=\"part\" d=\"{}\" fill=\"none\" stroke=\"#1f5fbf\" stroke-width=\"0.6\" "
                         "stroke-opacity=\"0.8\"/>\n",
                         d);
  }
  for (const AxisLine& a : scene.axis_lines) {
    const auto [xa, ya] = px(a.a);
    const auto [xb, yb] = px(a.b);
    svg += fmt::format("<line x1=\"{:.2f}\" y1=\"{:.2f}\" x2=\"{:.2f}\" y2=\"{:.2f}\" stroke=\"#c0392b\" "
                       "stroke-width=\"1.5\" stroke-dasharray=\"6 3\"/>\n<text x=\"{:.2f}\" y=\"{:.2f}\" fill=\"#c0392b\">{}</text>\n",
                       xa, ya, xb, yb, xb + 4, yb, a.letter);
  }
  // Part frame axes at its origin: where the toolpath's (0, 0, 0) is on the platform.
  const Vec3 origin = scene.part * Vec3::Zero();
  const char* colours[] = {"#d35400", "#27ae60", "#2980b9"};
  for (int k = 0; k < 3; ++k) {
    const auto [xa, ya] = px(origin);
    const auto [xb, yb] = px(scene.part * (20.0 * Vec3::Unit(k)));
    svg += fmt::format("<line x1=\"{:.2f}\" y1=\"{:.2f}\" x2=\"{:.2f}\" y2=\"{:.2f}\" stroke=\"{}\" stroke-width=\"2\"/>\n",
                       xa, ya, xb, yb, colours[k]);
  }
  const auto [xt, yt] = px(scene.tip);
  svg += fmt::format("<circle cx=\"{:.2f}\" cy=\"{:.2f}\" r=\"3\" fill=\"#c0392b\"/>\n", xt, yt);
}

}  // namespace

std::string render_profile_svg(const MachineProfile& m, const AxisConfig& q, const MachinePictureOptions& options) {
  const KinematicChain chain = m.chain();
  // The platform mesh is given at the zero pose: the table axes carry it.
  const Eigen::Isometry3d table = chain.part_to_machine(q.rotary_rad) * Eigen::Translation3d(-m.part_origin_mm);
  const Eigen::Isometry3d head = chain.head_to_machine(q);
  const TriangleMesh platform_mesh = load_obj(m.platform_mesh);
  const TriangleMesh head_mesh = load_obj(m.head_mesh);
  std::vector<std::pair<TriangleMesh, bool>> parts;
  for (const MachineProfile::Part& part : m.machine_parts) parts.emplace_back(load_obj(part.mesh), part.on_table);
  Scene scene;
  scene.meshes.push_back({&platform_mesh, table, "#9fb7d0"});
  scene.meshes.push_back({&head_mesh, head, "#f0b04a"});
  for (const auto& [mesh, on_table] : parts)
    scene.meshes.push_back({&mesh, on_table ? table : Eigen::Isometry3d::Identity(), "#b0b0b0"});
  scene.axis_lines = rotary_axis_lines(m, q);
  scene.tip = head * (m.tools.empty() ? Vec3::Zero() : m.tools[0].offset_mm);
  scene.part = chain.part_to_machine(q.rotary_rad);
  if (!options.part_polylines_mm.empty()) scene.part_polylines = &options.part_polylines_mm;

  std::string svg = fmt::format(
      "<svg{} xmlns=\"http://www.w3.org/2000/svg\" width=\"{:.0f}\" height=\"{:.0f}\" viewBox=\"0 0 {:.0f} {:.0f}\" "
      "font-family=\"sans-serif\" font-size=\"12\">\n<rect width=\"100%\" height=\"100%\" fill=\"white\"/>\n",
      options.id.empty() ? std::string() : " id=\"" + options.id + "\"", 2 * kPanel, kPanel + 40, 2 * kPanel, kPanel + 40);
  std::string caption = options.caption;
  if (caption.empty()) {
    std::string pose_text;
    for (int i = 0; i < 3; ++i) pose_text += fmt::format("{}={:g} ", m.linear[i].letter, q.linear_mm[i]);
    for (int i = 0; i < 2; ++i) pose_text += fmt::format("{}={:g} ", m.rotary[i].letter, rad_to_deg(q.rotary_rad[i]));
    caption = fmt::format("{} - {} - pose {}(mm, deg)", m.name, m.configuration, pose_text);
  }
  svg += fmt::format("<text x=\"10\" y=\"{:.0f}\">{}</text>\n", kPanel + 30, xml_text(caption));
  const View views[] = {{"front (looking along +Y)", 0, 2, -Vec3::UnitY()}, {"side (looking along -X)", 1, 2, Vec3::UnitX()}};
  for (int v = 0; v < 2; ++v) draw_view(svg, scene, views[v], v);
  svg += "</svg>\n";
  return svg;
}

}  // namespace maam
