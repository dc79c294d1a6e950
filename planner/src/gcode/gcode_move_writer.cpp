#include "maam/gcode/gcode_move_writer.hpp"

#include <algorithm>
#include <cmath>
#include <string>

#include "maam/error.hpp"

namespace maam {
namespace {

double pow10(int decimals) {
  double p = 1.0;
  for (int i = 0; i < decimals; ++i) p *= 10.0;
  return p;
}

}  // namespace

GcodeMoveWriter::GcodeMoveWriter(const MachineProfile& profile, bool compact)
    : profile_(profile), chain_(profile.chain()), compact_(compact), tcp_(profile.dialect == Dialect::tcp) {
  const Vec3 offset = profile.tools.empty() ? Vec3::Zero() : profile.tools.front().offset_mm;
  cur_ = pose(AxisConfig{}, offset);
  cur_.tip_mm = chain_.forward(AxisConfig{}, offset).tip_mm;  // the zero pose itself, not its rounded tcp words
}

std::int64_t GcodeMoveWriter::units(double value, int decimals, const char* what) {
  const double scaled = value * pow10(decimals);
  // 2^53: integers beyond it are no longer exact doubles.
  if (!std::isfinite(scaled) || std::abs(scaled) > 9.0e15)
    throw InputError("G-code writer", std::string("cannot write ") + what + " value " + std::to_string(value) +
                                          ": not finite or too large");
  return std::llround(scaled);
}

std::int64_t GcodeMoveWriter::feed_units(double feed) {
  return std::max<std::int64_t>(1, units(feed, kFeedDecimals, "feed"));
}

double GcodeMoveWriter::written_feed(double feed) { return value_of(feed_units(feed), kFeedDecimals); }

double GcodeMoveWriter::value_of(std::int64_t k, int decimals) { return double(k) / pow10(decimals); }

WrittenPose GcodeMoveWriter::pose(const AxisConfig& q, const Vec3& tip, const Vec3& tool_offset) const {
  WrittenPose w;
  for (std::size_t i = 0; i < 2; ++i) {
    w.words[3 + i] = units(rad_to_deg(q.rotary_rad[i]), profile_.precision_rotary, "rotary");
    w.axes.rotary_rad[i] = deg_to_rad(value_of(w.words[3 + i], profile_.precision_rotary));
  }
  const Vec3& lin = tcp_ ? tip : q.linear_mm;
  Vec3 values;
  for (int i = 0; i < 3; ++i) {
    w.words[std::size_t(i)] = units(lin[i], profile_.precision_linear, "linear");
    values[i] = value_of(w.words[std::size_t(i)], profile_.precision_linear);
  }
  if (tcp_) {
    w.tip_mm = values;
    w.axes.linear_mm = chain_.linear_for(values, w.axes.rotary_rad, tool_offset);
    w.axis = chain_.orientation(w.axes.rotary_rad);
  } else {
    w.axes.linear_mm = values;
    const ToolPose fk = chain_.forward(w.axes, tool_offset);
    w.tip_mm = fk.tip_mm;
    w.axis = fk.axis;
  }
  return w;
}

WrittenPose GcodeMoveWriter::pose(const AxisConfig& q, const Vec3& tool_offset) const {
  return pose(q, tcp_ ? chain_.forward(q, tool_offset).tip_mm : Vec3::Zero(), tool_offset);
}

void GcodeMoveWriter::change_tool(const Vec3& tool_offset) {
  const ToolPose fk = chain_.forward(cur_.axes, tool_offset);
  cur_.tip_mm = fk.tip_mm;
  cur_.axis = fk.axis;
}

void GcodeMoveWriter::append_number(std::string& out, std::int64_t k, int decimals) const {
  if (k < 0) out.push_back('-');
  std::uint64_t u = k < 0 ? std::uint64_t(0) - std::uint64_t(k) : std::uint64_t(k);
  std::array<char, 32> digits{};  // least significant first
  int n = 0;
  do {
    digits[std::size_t(n++)] = char('0' + u % 10);
    u /= 10;
  } while (u != 0 || n <= decimals);
  int last = 0;  // lowest digit written: compact drops trailing zeros of the fraction
  if (compact_)
    while (last < decimals && digits[std::size_t(last)] == '0') ++last;
  for (int i = n - 1; i >= last; --i) {
    out.push_back(digits[std::size_t(i)]);
    if (i == decimals && decimals > last) out.push_back('.');
  }
}

void GcodeMoveWriter::append_feed(std::string& out, double feed) {
  const std::int64_t f = feed_units(feed);
  const bool every_move = !compact_ || profile_.dialect == Dialect::inverse_time;
  if (!every_move && last_f_ && *last_f_ == f) return;
  out += " F";
  append_number(out, f, kFeedDecimals);
  last_f_ = f;
}

void GcodeMoveWriter::move(std::string& out, std::string_view g, const WrittenPose& to, std::string_view e,
                           std::optional<double> feed) {
  out += g;
  for (std::size_t i = 0; i < 5; ++i) {
    if (compact_ && pose_known_ && to.words[i] == cur_.words[i]) continue;
    out += ' ';
    out += i < 3 ? profile_.linear[i].letter : profile_.rotary[i - 3].letter;
    append_number(out, to.words[i], i < 3 ? profile_.precision_linear : profile_.precision_rotary);
  }
  if (!e.empty()) {
    out += ' ';
    out += profile_.extruder_letter;
    out += e;
  }
  if (feed) append_feed(out, *feed);
  cur_ = to;
  pose_known_ = true;
}

std::string GcodeMoveWriter::extrusion(std::int64_t units, int decimals) {
  extruder_units_ += units;
  std::string s;
  append_number(s, profile_.extruder_is_axis() ? extruder_units_ : units, decimals);
  return s;
}

void GcodeMoveWriter::extrude(std::string& out, std::string_view e, double feed) {
  out += "G1 ";
  out += profile_.extruder_letter;
  out += e;
  append_feed(out, feed);
  // Under G93 the F of an extruder-only move is its own inverse time, not a modal feed.
  if (profile_.dialect == Dialect::inverse_time) last_f_.reset();
}

void GcodeMoveWriter::lift_only(std::string& out, int linear_axis, double value_mm, const WrittenPose& assumed) {
  out += "G0 ";
  out += profile_.linear[std::size_t(linear_axis)].letter;
  append_number(out, units(value_mm, profile_.precision_linear, "linear"), profile_.precision_linear);
  cur_ = assumed;
  pose_known_ = false;
}

}  // namespace maam
