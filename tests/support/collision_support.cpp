#include "collision_support.hpp"

#include <sstream>

#include "maam/collision/collision_exact.hpp"
#include "maam/collision/collision_model.hpp"
#include "maam/fixtures/collision_fixtures.hpp"
#include "maam/gcode/gcode_executor.hpp"
#include "maam/io/gcode_words.hpp"
#include "maam/io/layer_thickness.hpp"
#include "maam/io/waypoint_reader.hpp"

namespace maam::test {
void PrintTo(const CollisionFixtureCase& f, std::ostream* os) { *os << f.name; }

std::vector<CollisionFixtureCase> collision_fixture_cases() {
  return {{"leaning_plate", [] { return make_leaning_plate(); }},
          {"wall_and_leaning_path", [] { return make_wall_and_leaning_path(); }},
          {"overhang", [] { return make_overhang(); }}};
}

PrintJob read_job(const PipelineOptions& options, const MachineProfile& profile) {
  WaypointReaderOptions reader;
  reader.up_axis = options.up_axis;
  reader.default_width_mm = profile.default_width_mm;
  PrintJob job = read_waypoint_folder(options.input, reader);
  ThicknessOptions thickness;
  std::filesystem::path folder = std::filesystem::absolute(options.input).lexically_normal();
  if (folder.filename().empty()) folder = folder.parent_path();
  if (std::filesystem::is_directory(folder.parent_path() / "layer")) thickness.layer_folder = folder.parent_path() / "layer";
  thickness.platform_z_mm = profile.platform_top_part_z_mm();
  thickness.min_mm = profile.thickness_min_mm;
  thickness.max_mm = profile.thickness_max_mm;
  assign_layer_thickness(job, thickness, options.up_axis == UpAxis::y);
  return job;
}

CollisionRecheck recheck_collisions(const PipelineOptions& options, const std::string& gcode, std::size_t stride) {
  const MachineProfile profile = load_machine_profile(resolve_machine_profile(options.machine));
  return recheck_collisions(read_job(options, profile), profile, gcode, stride);
}

CollisionRecheck recheck_collisions(const PrintJob& job, const MachineProfile& profile, const std::string& gcode,
                                    std::size_t stride) {
  const CollisionMeshes meshes = load_collision_meshes(profile);
  const CollisionModel model(profile, meshes, job);
  const ExactCollisionChecker exact(model);

  std::vector<const Waypoint*> order;
  for (const Layer& layer : job.layers)
    for (const Toolpath& path : layer.toolpaths)
      for (const Waypoint& w : path.waypoints) order.push_back(&w);

  std::istringstream in(gcode);
  ExecutionOptions exec;
  exec.keep_segments = true;
  const ExecutionStats stats = execute_gcode(in, profile, exec);
  std::vector<std::string_view> lines;
  for (std::size_t start = 0; start < gcode.size();) {
    const std::size_t end = std::min(gcode.find('\n', start), gcode.size());
    lines.push_back(std::string_view(gcode).substr(start, end - start));
    start = end + 1;
  }

  // Modal axis words: a move keeps the values it does not name. A T word changes the tool.
  std::vector<AxisConfig> axes(lines.size() + 1);
  std::vector<int> tool(lines.size() + 1, 0);
  std::vector<bool> moves(lines.size() + 1, false);
  AxisConfig current;
  int current_tool = 0;
  const char letters[5] = {profile.linear[0].letter, profile.linear[1].letter, profile.linear[2].letter,
                           profile.rotary[0].letter, profile.rotary[1].letter};
  for (std::size_t i = 0; i < lines.size(); ++i) {
    GcodeWords words;
    if (parse_gcode_words(lines[i].substr(0, lines[i].find(';')), words).empty()) {
      if (words.has('T') && !words.is_flag('T')) current_tool = int(words.get('T'));
      for (int k = 0; k < 5; ++k)
        if (words.has(letters[k]) && !words.is_flag(letters[k])) {
          moves[i + 1] = true;
          const double v = words.get(letters[k]);
          if (k < 3) current.linear_mm[k] = v;
          else current.rotary_rad[std::size_t(k - 3)] = deg_to_rad(v);
        }
    }
    axes[i + 1] = current;  // 1-based line numbers
    tool[i + 1] = current_tool;
  }

  CollisionRecheck out;
  std::size_t next = 0;
  std::vector<std::size_t> ids(stats.segments.size(), order.size());  // per extruding move: its waypoint
  for (std::size_t k = 0; k < stats.segments.size(); ++k) {
    const ExecutedSegment& s = stats.segments[k];
    std::size_t j = next;
    while (j < order.size() && (order[j]->position_mm - s.to_mm).norm() > 2e-3) ++j;
    if (j == order.size()) {
      ++out.unmatched;
      continue;
    }
    next = j;  // a resumed path repeats its first waypoint: do not move past it
    const std::size_t id = order[j]->id;
    ids[k] = id;
    if (k % stride != 0) continue;
    const AxisConfig& q = axes[s.line];
    ++out.poses;
    if (!exact.pose_free(q, s.tool, id)) {
      if (out.colliding_poses++ == 0 && out.colliding_edges == 0) out.first_colliding_line = s.line;
    }
    // The sweep from wherever the machine stood before the line: the previous extruding move's
    // end, or after a travel the pose the path resumes in.
    ++out.edges;
    const bool edge_free = model.sweep_free(axes[s.line - 1], q, s.tool, nullptr, [&](const AxisConfig& x, std::size_t level) {
      return exact.inflated_pose_free(x, s.tool, id, level);
    });
    if (!edge_free && out.colliding_edges++ == 0 && out.colliding_poses == 0) out.first_colliding_line = s.line;
  }

  // Travels: what is printed before the next extruding move's start (its waypoint's predecessor
  // in print order), or everything after the last one. The first arrival counts from its second
  // move on: its first leaves wherever the start code left the machine.
  if (stats.segments.empty()) return out;
  const std::size_t last_id = order.empty() ? 0 : order.back()->id;
  std::size_t k = 0, travel = 0, first_move = 1;
  while (first_move < lines.size() && !moves[first_move]) ++first_move;
  for (std::size_t line = first_move + 1; line <= lines.size(); ++line) {
    while (k < stats.segments.size() && stats.segments[k].line < line) ++k;
    if (!moves[line] || (k < stats.segments.size() && stats.segments[k].line == line)) continue;
    if (travel++ % stride != 0) continue;
    std::size_t limit = last_id;
    if (k < stats.segments.size() && ids[k] < order.size()) limit = ids[k] > 0 ? ids[k] - 1 : 0;
    ++out.travel_moves;
    const bool free = model.sweep_free(axes[line - 1], axes[line], tool[line], nullptr, [&](const AxisConfig& x, std::size_t level) {
      return exact.inflated_pose_free(x, tool[line], limit, level);
    });
    if (!free && out.colliding_travel_moves++ == 0) out.first_colliding_travel_line = line;
  }
  return out;
}

}  // namespace maam::test
