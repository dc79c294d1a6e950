// The one place machine poses become G-code words, for the trajectory writer (maam-plan's files)
// and the dialect converter (the plugin). Each value is written as an integer count of the
// profile's last digit, and everything computed after uses that count's value: the same double the
// firmware reads. Full form: fixed digits, every word on every move. Compact form: no trailing
// zeros, words and F that did not change left out, because the plugin's answers must fit the
// engine's receive limit.
#pragma once

#include <array>
#include <cstdint>
#include <optional>
#include <string>
#include <string_view>

#include "maam/machine/kinematics.hpp"
#include "maam/machine/machine_profile.hpp"

namespace maam {

constexpr int kFeedDecimals = 3;          //!< F is written to 0.001 in every dialect

//! A machine pose as written.
struct WrittenPose {
  std::array<std::int64_t, 5> words{};    //!< X, Y, Z (machine or, for tcp, tip) and the rotaries, in units
  AxisConfig axes;                        //!< machine axes the firmware ends up at
  Vec3 tip_mm = Vec3::Zero();             //!< part-frame tip there (tcp: the written tip)
  Vec3 axis = Vec3::UnitZ();              //!< part-frame nozzle axis there
  bool same_words(const WrittenPose& o) const { return words == o.words; }
};

class GcodeMoveWriter {
 public:
  //! Starts at the zero pose with tool 0, as the re-reader assumes.
  GcodeMoveWriter(const MachineProfile& profile, bool compact);

  //! `q` as written; for tcp the linear words are `tip` (with q's rotaries).
  WrittenPose pose(const AxisConfig& q, const Vec3& tip, const Vec3& tool_offset) const;
  //! `q` as written, the tip from FK.
  WrittenPose pose(const AxisConfig& q, const Vec3& tool_offset) const;

  const WrittenPose& current() const { return cur_; }
  //! Another tool is active: same axes, another tip.
  void change_tool(const Vec3& tool_offset);
  //! The machine's pose is unknown: the next move writes every axis word.
  void forget_pose() { pose_known_ = false; }
  bool pose_known() const { return pose_known_; }
  //! Something else set the modal F: the next feed is written.
  void forget_feed() { last_f_.reset(); }

  //! `g`, the axis words (compact: those that changed), ` E<e>` unless `e` is empty (the profile's
  //! extruder letter for E), and ` F<feed>`
  //! when a feed is given (compact: when it changed, or on every move under G93). No newline.
  void move(std::string& out, std::string_view g, const WrittenPose& to, std::string_view e,
            std::optional<double> feed);
  //! `G1 E<e> F<feed>`: only the extruder moves. No newline.
  void extrude(std::string& out, std::string_view e, double feed);
  //! `G0 <letter><value>`: one linear axis alone, where the others are not known. The pose stays
  //! unknown (the next move writes every word); `assumed` is where the next move's time starts.
  void lift_only(std::string& out, int linear_axis, double value_mm, const WrittenPose& assumed);

  //! The extrusion word's value for `units` more material (10^-decimals each): the amount itself,
  //! or for an extruder axis (LinuxCNC) the axis's new absolute position, counted in units so no
  //! rounding accumulates.
  std::string extrusion(std::int64_t units, int decimals);

  //! Appends k / 10^decimals (full: fixed digits; compact: no trailing zeros). Zero has no sign.
  void append_number(std::string& out, std::int64_t k, int decimals) const;
  //! `value` as a count of 10^-decimals; InputError when it is not finite or too large to be exact.
  static std::int64_t units(double value, int decimals, const char* what);
  //! A feed too small to write would read as F0, which firmwares refuse: one unit at least.
  static std::int64_t feed_units(double feed);
  //! The feed the firmware reads for `feed`.
  static double written_feed(double feed);
  //! k / 10^decimals: the value a count stands for, as a reader's from_chars gives it.
  static double value_of(std::int64_t k, int decimals);

 private:
  void append_feed(std::string& out, double feed);

  const MachineProfile& profile_;
  KinematicChain chain_;
  bool compact_;
  bool tcp_;
  WrittenPose cur_;
  bool pose_known_ = true;
  std::optional<std::int64_t> last_f_;
  std::int64_t extruder_units_ = 0;       //!< an extruder axis's position, in units written so far
};

}  // namespace maam
