#include "maam/io/toolpath_gcode_reader.hpp"

#include <charconv>
#include <cmath>

#include <fmt/format.h>

#include "maam/error.hpp"
#include "maam/io/gcode_words.hpp"

namespace maam {
namespace {

using Words = GcodeWords;

//! The code part of a line: up to ';', parenthesised comments removed only when there are none
//! (the dialect writes none; a line with them is passed through).
std::string_view code_part(std::string_view s) {
  const std::size_t semi = s.find(';');
  return semi == std::string_view::npos ? s : s.substr(0, semi);
}

//! The line's words as the dialect takes them: every word with a number, none twice (except G
//! and M). Returns an empty string on success, else what is wrong.
std::string parse_words(std::string_view s, Words& w) {
  std::string problem = parse_gcode_words(s, w);
  if (!problem.empty()) return problem;
  for (std::size_t k = 0; k < 26; ++k)
    if (w.flag[k]) return fmt::format("word {} needs a number", char('A' + k));
  if (w.repeated) return fmt::format("word {} appears twice", w.repeated);
  return {};
}

//! The command word of a line ("G1", "M83", "T1") or empty.
std::pair<char, int> command_of(std::string_view code) {
  std::size_t i = 0;
  while (i < code.size() && gcode_space(code[i])) ++i;
  if (i == code.size() || !gcode_letter(code[i])) return {0, -1};
  const char c = gcode_upper(code[i++]);
  int n = 0;
  const auto r = std::from_chars(code.data() + i, code.data() + code.size(), n);
  if (r.ec != std::errc()) return {c, -1};
  // "G1.5" or "M117Hello" are not the commands this dialect interprets.
  if (r.ptr != code.data() + code.size() && !gcode_space(*r.ptr) && !gcode_letter(*r.ptr)) return {c, -1};
  return {c, n};
}

//! Whether a firmware runs the line as a G0/G1 move: a G0/G1 among its words (not in machine
//! coordinates, G53), or axis words without a G or M word, a move in the modal G0/G1. Words up to
//! a parse error count: the firmware may have read them.
bool runs_as_move(std::string_view code) {
  Words w;
  (void)parse_gcode_words(code, w);
  bool g01 = false, g53 = false;
  for (int k = 0; k < w.g_count; ++k) {
    g01 = g01 || w.g[std::size_t(k)] == 0.0 || w.g[std::size_t(k)] == 1.0;
    g53 = g53 || w.g[std::size_t(k)] == 53.0;
  }
  if (g01) return !g53;
  if (w.g_count > 0 || w.has('M') || w.has('T')) return false;
  for (const char axis : {'X', 'Y', 'Z', 'A', 'B', 'C', 'U', 'V', 'W', 'E'})
    if (w.has(axis)) return true;
  return false;
}

//! For a line the reader does not read as a move but a firmware would run as one.
constexpr const char* kUnreadMove =
    "a move the dialect does not read (axis words without G0/G1, a line number, several G words, or a comment in "
    "parentheses): passed on, its part-frame numbers would move the machine axes";

std::string fixed(double v, int decimals) {
  std::string s = fmt::format("{:.{}f}", v, decimals);
  if (s.find('.') != std::string::npos) {
    while (s.back() == '0') s.pop_back();
    if (s.back() == '.') s.pop_back();
  }
  if (s == "-0") s = "0";
  return s;
}

}  // namespace

ToolpathLine ToolpathGcodeReader::read(std::string_view text) {
  ToolpathLine out;
  out.text = text;
  out.line = ++line_;
  std::string_view body = text;
  while (!body.empty() && gcode_space(body.front())) body.remove_prefix(1);
  if (body.starts_with(";LAYER:")) {
    int n = 0;
    const std::string_view num = body.substr(7);
    const auto r = std::from_chars(num.data(), num.data() + num.size(), n);
    if (r.ec == std::errc()) {
      out.kind = ToolpathLineKind::layer;
      out.layer = n;
    }
    return finish(out);
  }
  const std::string_view code = code_part(body);
  // Lines this reader does not interpret pass through unchanged, except those a firmware would run
  // as a move (fuzzing found a line of axis words alone, the modal G1, passed on in part-frame
  // numbers; the output check refused it as a planner bug).
  if (code.find('(') != std::string_view::npos) {
    std::string scratch;
    return finish(runs_as_move(gcode_code_part(code, scratch)) ? malformed(out, kUnreadMove) : out);
  }
  const auto [letter, number] = command_of(code);
  const bool motion = letter == 'G' && (number == 0 || number == 1);
  const bool modal = (letter == 'G' && (number == 90 || number == 91 || number == 92 || number == 2 || number == 3)) ||
                     (letter == 'M' && (number == 82 || number == 83)) || letter == 'T';
  if (!motion && runs_as_move(code)) return finish(malformed(out, kUnreadMove));
  if (!motion && !modal) return finish(out);

  Words w;
  const std::string problem = parse_words(code, w);
  if (!problem.empty()) {
    out.sets_host_e = letter == 'M';  // M82/M83, the only M lines read here
    if (!motion && letter != 'G') return finish(out);  // T and M lines may carry free words; leave them be
    return finish(malformed(out, problem));
  }
  if (modal) read_modal(letter, number, w, out);
  else read_motion(number, w, out);
  return finish(out);
}

ToolpathLine& ToolpathGcodeReader::malformed(ToolpathLine& l, std::string message) {
  l.kind = ToolpathLineKind::malformed;
  l.message = std::move(message);
  return l;
}

ToolpathLine ToolpathGcodeReader::finish(ToolpathLine& l) const {
  l.tool = tool_;
  l.relative_e = relative_e_;
  l.feed_mm_min = feed_mm_min_;
  l.e_absolute_mm = e_position_;
  if (l.kind != ToolpathLineKind::move) {
    l.from_mm = l.to_mm = position_;
    l.orientation = l.from_orientation = orientation_;
  }
  return l;
}

void ToolpathGcodeReader::read_modal(char letter, int number, const GcodeWords& w, ToolpathLine& out) {
  if (letter == 'T') {
    if (w.get('T') < 0 || w.get('T') != std::floor(w.get('T')) || w.get('T') > 99) {
      malformed(out, "tool number must be a small non-negative integer");
      return;
    }
    tool_ = int(w.get('T'));
  } else if (letter == 'M') {
    relative_e_ = number == 83;
    out.sets_host_e = true;
  } else if (number == 90 || number == 91) {
    relative_xyz_ = number == 91;
  } else if (number == 2 || number == 3) {
    malformed(out, "G2/G3 arcs cannot carry a nozzle orientation; write G1 segments");
  } else if (w.has('X') || w.has('Y') || w.has('Z')) {  // G92
    malformed(out, "G92 on X/Y/Z would shift the part frame; only G92 E is supported");
  } else if (w.has('E')) {
    e_position_ = w.get('E');
    out.sets_host_e = true;
  }
}

void ToolpathGcodeReader::read_motion(int number, const GcodeWords& w, ToolpathLine& out) {
  if (w.has('F')) {
    if (!(w.get('F') > 0.0)) {
      malformed(out, "feed F must be positive");
      return;
    }
    feed_mm_min_ = w.get('F');
  }
  if (relative_xyz_) {
    out.kind = ToolpathLineKind::relative_move;
    return;
  }
  out.kind = ToolpathLineKind::move;
  out.rapid = number == 0;
  out.from_mm = position_;
  out.from_orientation = orientation_;
  Vec3 to = position_;
  if (w.has('X')) to.x() = w.get('X') + offset_.x();
  if (w.has('Y')) to.y() = w.get('Y') + offset_.y();
  if (w.has('Z')) to.z() = w.get('Z') + offset_.z();
  Vec3 n = orientation_;
  if (w.has('I') || w.has('J') || w.has('K')) {
    // Absent components of a written vector are zero: the words give the whole vector.
    const Vec3 v(w.has('I') ? w.get('I') : 0.0, w.has('J') ? w.get('J') : 0.0, w.has('K') ? w.get('K') : 0.0);
    if (!(v.norm() > 1e-9)) {
      malformed(out, "I J K give a zero-length nozzle vector");
      return;
    }
    n = v.normalized();
    out.has_orientation_word = true;
    saw_orientation_ = true;
  }
  out.to_mm = to;
  out.moves = (to - position_).norm() > 1e-9;
  if (w.has('E')) {
    out.has_e = true;
    out.e_text = w.text['E' - 'A'];
    out.e_amount_mm = relative_e_ ? w.get('E') : w.get('E') - e_position_;
    e_position_ = relative_e_ ? e_position_ + w.get('E') : w.get('E');
  }
  out.has_f = w.has('F');
  out.orientation = n;
  position_ = to;
  orientation_ = n;
}

PrintJob read_toolpath_gcode(std::string_view text, const ToolpathGcodeJobOptions& options) {
  PrintJob job;
  ToolpathGcodeReader reader;
  std::string layer_name = "start";
  Toolpath* current = nullptr;
  std::size_t id = 0;
  std::size_t pos = 0;
  while (pos < text.size()) {
    std::size_t eol = text.find('\n', pos);
    if (eol == std::string_view::npos) eol = text.size();
    const ToolpathLine l = reader.read(text.substr(pos, eol - pos));
    pos = eol + 1;
    if (l.kind == ToolpathLineKind::malformed) throw InputError(fmt::format("line {}", l.line), l.message);
    if (l.kind == ToolpathLineKind::layer) {
      layer_name = std::to_string(l.layer);
      current = nullptr;
      continue;
    }
    if (l.kind != ToolpathLineKind::move && l.kind != ToolpathLineKind::relative_move) continue;
    if (l.kind == ToolpathLineKind::move && !l.moves) continue;  // E-only and feed-only moves
    if (!l.extruding()) {
      current = nullptr;
      continue;
    }
    if (!current) {
      Layer layer;
      layer.name = layer_name;
      layer.support = l.tool == options.support_tool && l.tool != 0;
      job.layers.push_back(std::move(layer));
      current = &job.layers.back().toolpaths.emplace_back();
      Waypoint start;
      start.position_mm = l.from_mm;
      start.orientation = l.from_orientation;
      start.source_line = std::uint32_t(l.line);
      current->waypoints.push_back(start);
    }
    Waypoint w;
    w.position_mm = l.to_mm;
    w.orientation = l.orientation;
    w.source_line = std::uint32_t(l.line);
    current->waypoints.push_back(w);
  }
  for (Layer& layer : job.layers)
    for (Toolpath& path : layer.toolpaths)
      for (Waypoint& w : path.waypoints) {
        w.id = id++;
        w.thickness_mm = options.thickness_mm;
        w.width_mm = options.width_mm;
      }
  job.waypoints_read = id;
  return job;
}

std::string write_toolpath_gcode(const PrintJob& job, double filament_diameter_mm, double feed_mm_min) {
  std::string out;
  // Framed like a slicer's file: header comments, start code, layers, end code.
  out += ";FLAVOR:Marlin\n;TIME:0\n;Layer height: 0.2\n;Generated with maam tool-vector G-code (part frame, I J K = nozzle axis)\n";
  out += "M140 S60\nM104 S210\nG28\nG92 E0\nM83\n";
  out += fmt::format(";LAYER_COUNT:{}\n", job.layers.size());
  Vec3 n_written = Vec3::UnitZ();
  int tool = 0;
  bool feed_written = false;
  const double area = kPi * filament_diameter_mm * filament_diameter_mm / 4.0;
  auto orientation_words = [&](const Vec3& n) {
    std::string s;
    if ((n - n_written).norm() > 1e-7) {
      s = fmt::format(" I{} J{} K{}", fixed(n.x(), 6), fixed(n.y(), 6), fixed(n.z(), 6));
      n_written = n;
    }
    return s;
  };
  for (std::size_t l = 0; l < job.layers.size(); ++l) {
    const Layer& layer = job.layers[l];
    out += fmt::format(";LAYER:{}\n", l);
    const int layer_tool = layer.support ? 1 : 0;
    if (layer_tool != tool) {
      out += fmt::format("T{}\n", layer_tool);
      tool = layer_tool;
    }
    for (const Toolpath& path : layer.toolpaths) {
      if (path.waypoints.empty()) continue;
      const Waypoint& s = path.waypoints.front();
      out += fmt::format("G0 X{} Y{} Z{}{}\n", fixed(s.position_mm.x(), 4), fixed(s.position_mm.y(), 4),
                         fixed(s.position_mm.z(), 4), orientation_words(s.orientation));
      for (std::size_t i = 1; i < path.waypoints.size(); ++i) {
        const Waypoint& a = path.waypoints[i - 1];
        const Waypoint& b = path.waypoints[i];
        const double volume = 0.25 * (a.thickness_mm + b.thickness_mm) * (a.width_mm + b.width_mm) *
                              (b.position_mm - a.position_mm).norm();
        out += fmt::format("G1 X{} Y{} Z{}{} E{}", fixed(b.position_mm.x(), 4), fixed(b.position_mm.y(), 4),
                           fixed(b.position_mm.z(), 4), orientation_words(b.orientation), fixed(volume / area, 5));
        if (!feed_written) {
          out += fmt::format(" F{}", fixed(feed_mm_min, 1));
          feed_written = true;
        }
        out += '\n';
      }
    }
    out += fmt::format(";TIME_ELAPSED:{}\n", l + 1);
  }
  out += ";End of Gcode\nM104 S0\nM140 S0\nM84\n";
  return out;
}

bool is_toolpath_gcode_file(const std::filesystem::path& path) {
  const std::string ext = path.extension().string();
  return ext == ".gcode" || ext == ".g" || ext == ".gco" || ext == ".nc";
}

}  // namespace maam
