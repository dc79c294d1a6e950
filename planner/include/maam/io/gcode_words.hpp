// The words of one G-code line ("G1 X1.5 Y-2 E0.03"): the one parser the dialect reader and the
// firmware re-reader share, so both read the same numbers the same way.
#pragma once

#include <array>
#include <cstddef>
#include <string>
#include <string_view>

namespace maam {

inline char gcode_upper(char c) { return (c >= 'a' && c <= 'z') ? char(c - 'a' + 'A') : c; }
inline bool gcode_letter(char c) { return (c >= 'A' && c <= 'Z') || (c >= 'a' && c <= 'z'); }
inline bool gcode_space(char c) { return c == ' ' || c == '\t' || c == '\r'; }

//! One line's words: which letters are present (absent is not zero), their values and how they
//! were written. G may appear several times on a line ("G17 G21 G90"), so its values are kept apart.
struct GcodeWords {
  std::array<bool, 26> present{};
  std::array<double, 26> value{};
  std::array<bool, 26> flag{};            //!< present without a number (Marlin's "G28 X Y")
  std::array<std::string_view, 26> text{};  //!< the number as written, sign included
  std::array<double, 8> g{};
  int g_count = 0;
  char repeated = 0;                      //!< the first letter other than G and M given twice

  bool has(char letter) const { return present[std::size_t(letter - 'A')]; }
  double get(char letter) const { return value[std::size_t(letter - 'A')]; }
  bool is_flag(char letter) const { return flag[std::size_t(letter - 'A')]; }
};

//! A line's code as a firmware reads it: without comments (';' to the end, '(...)' anywhere, nested
//! ones included, an unclosed one to the end) and without a '*' checksum. The result is a view of
//! `line`, or of `scratch` where a parenthesised comment had to be cut out.
std::string_view gcode_code_part(std::string_view line, std::string& scratch);

//! Parses the `letter number` pairs of a line's code part (comments already removed); numbers in
//! fixed notation with a '.' whatever the locale ("X10E0.5" is two words, not 10e0). A letter
//! standing alone before another word or the end is a flag. A repeated letter keeps its last
//! value. Returns an empty string on success, else what is wrong (without the line).
std::string parse_gcode_words(std::string_view code, GcodeWords& words);

}  // namespace maam
