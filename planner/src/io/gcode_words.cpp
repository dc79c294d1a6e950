#include "maam/io/gcode_words.hpp"

#include <charconv>
#include <cmath>
#include <cstdint>

namespace maam {
namespace {

//! The common case, a plain decimal of at most 15 digits, without from_chars: the digits form an
//! exact integer and one division by an exact power of ten rounds once, so the result is the same
//! nearest double from_chars gives. Returns the end of the number, or nullptr to defer.
const char* parse_decimal(const char* p, const char* end, double& value) {
  static constexpr double kPow10[] = {1e0, 1e1, 1e2, 1e3, 1e4, 1e5, 1e6, 1e7, 1e8, 1e9, 1e10, 1e11, 1e12, 1e13, 1e14, 1e15};
  const bool negative = p < end && *p == '-';
  const char* q = negative ? p + 1 : p;
  std::uint64_t mantissa = 0;
  int digits = 0;
  int decimals = 0;
  bool dot = false;
  for (; q < end; ++q) {
    const char c = *q;
    if (c >= '0' && c <= '9') {
      if (++digits > 15) return nullptr;
      mantissa = mantissa * 10 + std::uint64_t(c - '0');
      decimals += dot ? 1 : 0;
    } else if (c == '.' && !dot) {
      dot = true;
    } else {
      break;
    }
  }
  if (digits == 0) return nullptr;
  const double magnitude = double(mantissa) / kPow10[decimals];
  value = negative ? -magnitude : magnitude;
  return q;
}

}  // namespace

std::string parse_gcode_words(std::string_view s, GcodeWords& w) {
  const char* p = s.data();
  const char* end = p + s.size();
  while (p < end) {
    if (gcode_space(*p)) {
      ++p;
      continue;
    }
    if (!gcode_letter(*p)) return std::string("unexpected character '") + *p + "' where a word letter was expected";
    const char letter = gcode_upper(*p++);
    const std::size_t k = std::size_t(letter - 'A');
    const char* after_letter = p;
    while (p < end && gcode_space(*p)) ++p;
    if (letter != 'G' && (p == end || (p > after_letter && gcode_letter(*p)))) {
      if (w.present[k] && letter != 'M' && !w.repeated) w.repeated = letter;
      w.present[k] = true;
      w.flag[k] = true;
      continue;
    }
    const char* start = p;
    if (p < end && *p == '+') ++p;
    double v = 0.0;
    const char* stop = parse_decimal(p, end, v);
    if (stop == nullptr) {
      const auto r = std::from_chars(p, end, v, std::chars_format::fixed);
      stop = r.ec == std::errc() ? r.ptr : nullptr;
    }
    if (stop == nullptr || (stop != end && !gcode_space(*stop) && !gcode_letter(*stop))) {
      const char* bad = start;
      while (bad < end && !gcode_space(*bad)) ++bad;
      return std::string("word ") + letter + " needs a number, got '" + std::string(start, bad) + "'";
    }
    if (!std::isfinite(v)) return std::string("word ") + letter + " is not finite";
    p = stop;
    if (letter == 'G') {
      if (w.g_count == int(w.g.size())) return "too many G words on one line";
      w.g[std::size_t(w.g_count++)] = v;
      continue;
    }
    if (w.present[k] && letter != 'M' && !w.repeated) w.repeated = letter;
    w.present[k] = true;
    w.flag[k] = false;
    w.value[k] = v;
    w.text[k] = std::string_view(start, std::size_t(stop - start));
  }
  return {};
}

std::string_view gcode_code_part(std::string_view s, std::string& scratch) {
  // One pass: string_view::find_first_of would search the set once per character.
  bool paren = false;
  for (std::size_t i = 0; i < s.size(); ++i) {
    const char c = s[i];
    if (c == ';' || c == '*') {
      s = s.substr(0, i);
      break;
    }
    paren = paren || c == '(';
  }
  if (!paren) return s;
  scratch.clear();
  int depth = 0;
  for (char c : s) {
    if (c == '(') ++depth;
    else if (c == ')' && depth > 0) --depth;
    else if (depth == 0) scratch.push_back(c);
  }
  return scratch;
}

}  // namespace maam
