#include "semver_range.hpp"

#include <array>
#include <charconv>
#include <sstream>
#include <tuple>
#include <vector>

namespace maam::host {
namespace {

struct Version {
  std::array<long, 3> number{};
  int pre_kind = 3;                       // alpha 0, beta 1, rc 2, none 3 (a release sorts last)
  long pre_number = 0;
  auto key() const { return std::make_tuple(number[0], number[1], number[2], pre_kind, pre_number); }
};

std::optional<Version> parse(std::string_view s) {
  Version v;
  const char* p = s.data();
  const char* end = p + s.size();
  for (int i = 0; i < 3; ++i) {
    const auto r = std::from_chars(p, end, v.number[std::size_t(i)]);
    if (r.ec != std::errc()) return std::nullopt;
    p = r.ptr;
    if (i < 2) {
      if (p == end || *p != '.') return std::nullopt;
      ++p;
    }
  }
  if (p == end) return v;
  if (*p != '-') return std::nullopt;
  const std::string_view pre(p + 1, std::size_t(end - p - 1));
  std::string_view rest;
  if (pre.starts_with("alpha")) v.pre_kind = 0, rest = pre.substr(5);
  else if (pre.starts_with("beta")) v.pre_kind = 1, rest = pre.substr(4);
  else if (pre.starts_with("rc")) v.pre_kind = 2, rest = pre.substr(2);
  else return std::nullopt;
  if (!rest.empty()) {
    if (rest.front() == '.') rest.remove_prefix(1);
    const auto r = std::from_chars(rest.data(), rest.data() + rest.size(), v.pre_number);
    if (r.ec != std::errc() || r.ptr != rest.data() + rest.size()) return std::nullopt;
  }
  return v;
}

std::optional<bool> comparator(const std::string& c, const Version& v) {
  std::string op;
  std::size_t i = 0;
  while (i < c.size() && (c[i] == '<' || c[i] == '>' || c[i] == '=')) op += c[i++];
  const auto bound = parse(std::string_view(c).substr(i));
  if (!bound) return std::nullopt;
  const auto a = v.key();
  const auto b = bound->key();
  if (op == ">=") return a >= b;
  if (op == "<=") return a <= b;
  if (op == ">") return a > b;
  if (op == "<") return a < b;
  if (op.empty() || op == "=") return a == b;
  return std::nullopt;
}

}  // namespace

const char* to_string(RangeVerdict v) {
  switch (v) {
    case RangeVerdict::matches: return "matches";
    case RangeVerdict::does_not_match: return "does not match";
    case RangeVerdict::engine_hangs: return "makes the engine's semver library loop forever";
    case RangeVerdict::unparsable: return "cannot be parsed";
  }
  return "?";
}

RangeVerdict check_range(const std::string& version, const std::string& range) {
  if (range.find_first_of("^~*") != std::string::npos) return RangeVerdict::engine_hangs;
  const auto v = parse(version);
  if (!v) return RangeVerdict::unparsable;
  std::istringstream words(range);
  std::string w;
  bool any = false, all = true, seen = false;
  while (words >> w) {
    if (w == "||") {
      any = any || (seen && all);
      all = true;
      seen = false;
      continue;
    }
    const auto r = comparator(w, *v);
    if (!r) return RangeVerdict::unparsable;
    all = all && *r;
    seen = true;
  }
  any = any || (seen && all);
  return any ? RangeVerdict::matches : RangeVerdict::does_not_match;
}

}  // namespace maam::host
