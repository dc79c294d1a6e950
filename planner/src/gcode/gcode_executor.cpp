#include "maam/gcode/gcode_executor.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <cstring>
#include <memory>
#include <utility>
#include <vector>
#include <string_view>

#include "maam/error.hpp"
#include "maam/io/gcode_words.hpp"
#include "maam/machine/feed.hpp"

namespace maam {
namespace {

using Words = GcodeWords;

[[noreturn]] void fail(std::size_t line, const std::string& message) {
  throw InputError("line " + std::to_string(line), message);
}

//! The line's words; InputError with the line when they cannot be read.
void parse_words(std::string_view s, std::size_t line, Words& w) {
  const std::string problem = parse_gcode_words(s, w);
  if (!problem.empty()) fail(line, problem);
}

//! Rest-to-rest time of a coordinated move: every axis follows the same trapezoidal profile of
//! the path parameter s in [0, 1], whose cruise rate is the commanded 1/t_nominal and whose
//! acceleration is what the most constrained axis allows.
double accelerated_time_s(const AxisConfig& a, const AxisConfig& b, double nominal_s,
                          const MachineProfile& profile) {
  if (!(nominal_s > 0.0)) return 0.0;
  double accel = std::numeric_limits<double>::infinity();  // of s, per s^2
  for (int i = 0; i < 3; ++i) {
    const double d = std::abs(b.linear_mm[i] - a.linear_mm[i]);
    const double lim = profile.linear[i].max_accel_mm_s2;
    if (d > 0.0 && lim > 0.0) accel = std::min(accel, lim / d);
  }
  for (int i = 0; i < 2; ++i) {
    const double d = std::abs(b.rotary_rad[i] - a.rotary_rad[i]);
    const double lim = profile.rotary[i].max_accel_rad_s2;
    if (d > 0.0 && lim > 0.0) accel = std::min(accel, lim / d);
  }
  if (!std::isfinite(accel)) return nominal_s;
  const double rate = 1.0 / nominal_s;
  if (rate * rate / accel <= 1.0) return 1.0 / rate + rate / accel;  // reaches the cruise rate
  return 2.0 / std::sqrt(accel);                                      // triangle profile
}

class Executor {
 public:
  Executor(const MachineProfile& profile, const ExecutionOptions& options)
      : profile_(profile), options_(options), chain_(profile.chain()),
        tcp_(profile.dialect == Dialect::tcp),
        // LinuxCNC-style controllers run G0 as a rapid and continue the last motion mode on lines
        // that carry only axis words; Marlin and RepRapFirmware move G0 at F like G1.
        linuxcnc_(profile.dialect == Dialect::rs274 || profile.dialect == Dialect::inverse_time ||
                  profile.dialect == Dialect::tcp),
        marlin_(profile.dialect == Dialect::marlin),
        e_(gcode_upper(profile.extruder_letter)) {
    for (int i = 0; i < 3; ++i) axis_slot_[std::size_t(gcode_upper(profile.linear[i].letter) - 'A')] = i;
    for (int i = 0; i < 2; ++i) axis_slot_[std::size_t(gcode_upper(profile.rotary[i].letter) - 'A')] = 3 + i;
    // The machine starts at the zero pose with tool 0, as the writer assumes.
    tip_ = chain_.forward(q_, offset()).tip_mm;
  }

  //! Reads in blocks and handles whole lines: no copy of the whole text is ever made.
  ExecutionStats run(std::istream& in) {
    std::vector<char> block(std::size_t(1) << 20);
    std::size_t kept = 0;  // bytes of an unfinished line at the front of the block
    for (;;) {
      if (kept == block.size()) block.resize(2 * block.size());  // a line longer than the block
      in.read(block.data() + kept, std::streamsize(block.size() - kept));
      const std::size_t filled = kept + std::size_t(in.gcount());
      const bool done = filled == kept;
      const std::string_view text(block.data(), filled);
      std::size_t pos = 0;
      for (;;) {
        std::size_t eol = text.find('\n', pos);
        if (eol == std::string_view::npos) {
          if (!done) break;
          if (pos >= filled) break;  // also after a last line without a newline
          eol = filled;  // last line without a newline
        }
        line(text.substr(pos, eol - pos));
        pos = eol + 1;
      }
      if (done) break;
      kept = filled - pos;
      std::memmove(block.data(), block.data() + pos, kept);
    }
    return finish();
  }

  //! One line, without its newline.
  void line(std::string_view text) {
    ++line_;
    handle(gcode_code_part(text, scratch_), line_);
  }

  ExecutionStats finish() {
    stats_.lines = line_;
    return std::move(stats_);
  }

 private:
  Vec3 offset() const {
    return profile_.tools.empty() ? Vec3::Zero() : profile_.tools[std::size_t(tool_)].offset_mm;
  }

  bool is_axis(char letter) const { return axis_slot_[std::size_t(letter - 'A')] >= 0; }

  void handle(std::string_view s, std::size_t line) {
    std::size_t i = 0;
    while (i < s.size() && gcode_space(s[i])) ++i;
    if (i == s.size()) return;
    char first = gcode_upper(s[i]);
    if (first == 'N') {  // line number: skip it
      ++i;
      while (i < s.size() && !gcode_letter(s[i])) ++i;
      if (i == s.size()) return;
      first = gcode_upper(s[i]);
    }
    // M commands may carry free text (M117 ...): only the ones understood here are parsed.
    if (first == 'M') {
      std::size_t j = i + 1;
      int m = 0;
      // Capped: a longer number (fuzzing found M1400000000000...) overflowed the int; it is no
      // code read here either way.
      while (j < s.size() && s[j] >= '0' && s[j] <= '9') m = std::min(m * 10 + (s[j++] - '0'), 100000);
      if (j == i + 1 || (j < s.size() && !gcode_space(s[j]) && !gcode_letter(s[j]))) return;
      if (m != 82 && m != 83 && m != 6 && !(m == 205 && marlin_)) return;
    } else if (first != 'G' && first != 'T' && !(gcode_letter(first) && (is_axis(first) || first == e_ || first == 'F'))) {
      return;  // other words (S, O, ...) start commands this reader does not model
    }
    Words w;
    parse_words(s.substr(i), line, w);
    if (w.has('M')) {
      const double m = w.get('M');
      if (m == 82) relative_e_ = false;
      else if (m == 83) relative_e_ = true;
      else if (m == 205) {  // Marlin's minimum feedrates [mm/s]: S printing, T travel
        if (w.has('S') && !w.is_flag('S')) min_feed_mm_s_ = std::max(0.0, w.get('S'));
        if (w.has('T') && !w.is_flag('T')) min_travel_feed_mm_s_ = std::max(0.0, w.get('T'));
        return;
      }
    }
    if (w.is_flag('T')) fail(line, "word T needs a tool number");
    if (w.has('T')) select_tool(w.get('T'), line);
    int motion = -1;
    for (int k = 0; k < w.g_count; ++k) {
      const double g = w.g[std::size_t(k)];
      if (g == 0.0 || g == 1.0) motion = int(g);
      else if (g == 90.0) {}
      else if (g == 91.0) fail(line, "G91 relative positioning is not supported; write absolute coordinates (G90)");
      else if (g == 93.0) inverse_time_ = true;
      else if (g == 94.0) inverse_time_ = false;
      else if (g == 20.0) fail(line, "G20 inch units are not supported; write millimetres (G21)");
      else if (g == 92.0) set_position(w, line);
      else if (g == 2.0 || g == 3.0) fail(line, "G2/G3 arcs are not supported; write G1 segments");
    }
    bool has_motion_words = w.has(e_);
    for (int k = 0; k < 26; ++k) has_motion_words = has_motion_words || (w.present[std::size_t(k)] && axis_slot_[std::size_t(k)] >= 0);
    if (motion < 0 && w.g_count == 0 && linuxcnc_ && has_motion_words) motion = last_motion_;
    if (motion < 0) {
      if (w.has('F') && !w.is_flag('F') && !inverse_time_) feed_ = w.get('F');
      return;
    }
    last_motion_ = motion;
    move(motion, w, line);
  }

  void select_tool(double t, std::size_t line) {
    const std::size_t count = std::max<std::size_t>(1, profile_.tools.size());
    if (t < 0 || t != std::floor(t) || t >= double(count))
      fail(line, "tool T" + std::to_string(t) + " is not one of the profile's " + std::to_string(count) + " tools");
    tool_ = int(t);
    tip_ = chain_.forward(q_, offset()).tip_mm;  // same axes, another tip
  }

  void set_position(const Words& w, std::size_t line) {
    for (int k = 0; k < 26; ++k)
      if (w.present[std::size_t(k)] && axis_slot_[std::size_t(k)] >= 0)
        fail(line, "G92 on motion axes is not supported: axis values must stay machine coordinates");
    if (w.has(e_)) e_position_mm_ = w.get(e_);
  }

  void move(int motion, const Words& w, std::size_t line) {
    for (int k = 0; k < 26; ++k) {
      const char letter = char('A' + k);
      if (w.flag[std::size_t(k)] && (axis_slot_[std::size_t(k)] >= 0 || letter == e_ || letter == 'F'))
        fail(line, std::string("word ") + letter + " of a move needs a number");
    }
    AxisConfig to = q_;
    Vec3 tip_to = tip_;
    Vec3& linear_words = tcp_ ? tip_to : to.linear_mm;
    for (int i = 0; i < 3; ++i) {
      const char letter = gcode_upper(profile_.linear[i].letter);
      if (w.has(letter)) linear_words[i] = w.get(letter);
    }
    for (int i = 0; i < 2; ++i) {
      const char letter = gcode_upper(profile_.rotary[i].letter);
      if (w.has(letter)) to.rotary_rad[std::size_t(i)] = deg_to_rad(w.get(letter));
    }
    if (tcp_) to.linear_mm = chain_.linear_for(tip_to, to.rotary_rad, offset());
    else tip_to = chain_.forward(to, offset()).tip_mm;

    double de = 0.0;
    if (w.has(e_)) {
      de = relative_e_ ? w.get(e_) : w.get(e_) - e_position_mm_;
      e_position_mm_ = relative_e_ ? e_position_mm_ + de : w.get(e_);
    }
    double feed = feed_;
    if (w.has('F')) feed = w.get('F');
    else if (inverse_time_ && motion == 1) fail(line, "G1 in inverse-time mode (G93) needs an F word");
    if (!inverse_time_) feed_ = feed;

    const bool moved = to.linear_mm != q_.linear_mm || to.rotary_rad != q_.rotary_rad;
    double t = 0.0;
    if (!moved) {
      if (de != 0.0) {
        if (!(feed > 0.0)) fail(line, "extruder move with no feed rate");
        t = inverse_time_ ? 60.0 / feed : std::abs(de) / (feed / 60.0);
      }
    } else if (motion == 0 && linuxcnc_) {
      t = axis_limited_time_s(q_, to, profile_);
    } else {
      const double tip_length_mm = (tip_to - tip_).norm();
      const double floor = marlin_ ? (de != 0.0 ? min_feed_mm_s_ : min_travel_feed_mm_s_) : 0.0;
      t = firmware_time_s(q_, to, tip_length_mm, feed, profile_, floor);
      if (!std::isfinite(t)) fail(line, "move with zero feed rate");
    }
    const double t_accel = moved ? accelerated_time_s(q_, to, t, profile_) : t;
    ++stats_.moves;
    stats_.print_time_s += t;
    stats_.print_time_accel_s += t_accel;
    if (moved && de > 0.0 && t > 0.0) {
      const double length_mm = (tip_to - tip_).norm();
      const double v = length_mm / t;
      ++stats_.extruding_segments;
      stats_.extruding_time_s += t;
      stats_.filament_mm += de;
      const bool below = v < profile_.tip_speed_min_mm_s * (1.0 - kBandTolerance);
      const bool above = v > profile_.tip_speed_max_mm_s * (1.0 + kBandTolerance);
      stats_.below_band += below;
      stats_.above_band += above;
      if (length_mm / t_accel < profile_.tip_speed_min_mm_s * (1.0 - kBandTolerance)) ++stats_.below_band_accel;
      if (options_.keep_segments) {
        ExecutedSegment seg;
        seg.from_mm = tip_;
        seg.to_mm = tip_to;
        seg.axis_to = chain_.orientation(to.rotary_rad);
        seg.axes_to = to;
        seg.time_s = t;
        seg.tip_speed_mm_s = v;
        seg.below_band = below;
        seg.above_band = above;
        seg.filament_mm = de;
        seg.tool = tool_;
        seg.line = line;
        stats_.segments.push_back(seg);
      }
    }
    if (moved && (options_.keep_move_ends || options_.on_move_end)) {
      const MoveEnd end{tip_to, chain_.orientation(to.rotary_rad), tool_, to};
      if (options_.on_move_end) options_.on_move_end(end);
      if (options_.keep_move_ends) stats_.move_ends.push_back(end);
    }
    if ((moved || de != 0.0) && options_.keep_moves) {
      ExecutedMove m;
      m.line = line;
      m.from = q_;
      m.to = to;
      m.words_from_mm = tcp_ ? tip_ : q_.linear_mm;
      m.words_to_mm = tcp_ ? tip_to : to.linear_mm;
      m.extruder_mm = de;
      m.tip_length_mm = (tip_to - tip_).norm();
      m.time_s = t;
      m.time_accel_s = t_accel;
      m.rapid = motion == 0;
      m.extruding = moved && de > 0.0;
      stats_.executed_moves.push_back(m);
    }
    q_ = to;
    tip_ = tip_to;
  }

  static constexpr double kBandTolerance = 1e-9;

  const MachineProfile& profile_;
  const ExecutionOptions& options_;
  KinematicChain chain_;
  bool tcp_;
  bool linuxcnc_;
  bool marlin_;
  char e_;                             // the extrusion's word: E, or the controller's extruder axis
  double min_feed_mm_s_ = 0.0;         // Marlin's defaults until M205 says otherwise
  double min_travel_feed_mm_s_ = 0.0;
  std::array<int, 26> axis_slot_ = [] {
    std::array<int, 26> a{};
    a.fill(-1);
    return a;
  }();
  ExecutionStats stats_;
  AxisConfig q_;
  Vec3 tip_ = Vec3::Zero();
  int tool_ = 0;
  bool relative_e_ = false;   // firmwares start in absolute extrusion (M82)
  bool inverse_time_ = false; // and in units-per-minute feed (G94)
  double e_position_mm_ = 0.0;
  double feed_ = 0.0;
  int last_motion_ = -1;
  std::size_t line_ = 0;
  std::string scratch_;
};

}  // namespace

ExecutionStats execute_gcode(std::istream& in, const MachineProfile& profile, const ExecutionOptions& options) {
  Executor executor(profile, options);
  return executor.run(in);
}

struct LineExecutor::Impl {
  Impl(const MachineProfile& profile, ExecutionOptions o) : options(std::move(o)), executor(profile, options) {}
  ExecutionOptions options;  // before the executor, which keeps a reference to it
  Executor executor;
};

LineExecutor::LineExecutor(const MachineProfile& profile, ExecutionOptions options)
    : impl_(std::make_unique<Impl>(profile, std::move(options))) {}
LineExecutor::~LineExecutor() = default;
void LineExecutor::line(std::string_view text) { impl_->executor.line(text); }
ExecutionStats LineExecutor::finish() { return impl_->executor.finish(); }

}  // namespace maam
