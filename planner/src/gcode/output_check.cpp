#include "maam/gcode/output_check.hpp"

#include <algorithm>
#include <cctype>
#include <charconv>
#include <cmath>
#include <optional>

#include <fmt/format.h>

#include "maam/io/memory_streams.hpp"

namespace maam {
namespace {

constexpr std::size_t kListed = 20;

std::string lower(std::string_view s) {
  std::string out(s);
  for (char& c : out) c = char(std::tolower(static_cast<unsigned char>(c)));
  return out;
}

struct Word {
  char letter = 0;
  std::string_view text;
  std::optional<double> value;            //!< none: not a number
};

bool takes_text(double m) {
  for (double t : {23.0, 28.0, 30.0, 32.0, 36.0, 117.0, 118.0, 550.0, 551.0, 552.0, 587.0, 588.0, 589.0})
    if (m == t) return true;
  return false;
}

//! The words of one line, comments left out; false when a comment does not close.
bool words_of(std::string_view line, std::vector<Word>& words) {
  words.clear();
  std::size_t i = 0;
  while (i < line.size()) {
    const char c = line[i];
    if (c == ';') break;
    if (c == '(') {
      const std::size_t close = line.find(')', i);
      if (close == std::string_view::npos) return false;
      i = close + 1;
      continue;
    }
    if (std::isspace(static_cast<unsigned char>(c))) {
      ++i;
      continue;
    }
    Word w;
    w.letter = char(std::toupper(static_cast<unsigned char>(c)));
    std::size_t j = i + 1;
    if (j < line.size() && (line[j] == '+' || line[j] == '-')) ++j;
    // A number printed from NaN or infinity reads "nan" or "inf": it belongs to the word.
    if (const std::string head = lower(line.substr(j, 3)); head == "nan" || head == "inf")
      j += 3;
    else
      while (j < line.size() && (std::isdigit(static_cast<unsigned char>(line[j])) || line[j] == '.')) ++j;
    w.text = line.substr(i + 1, j - i - 1);
    double v = 0.0;
    const char* first = w.text.data();
    if (!w.text.empty() && w.text.front() == '+') ++first;
    const auto r = std::from_chars(first, w.text.data() + w.text.size(), v);
    if (!w.text.empty() && r.ec == std::errc() && r.ptr == w.text.data() + w.text.size()) w.value = v;
    words.push_back(w);
    i = j;
    // Messages and file names: the rest of the line is text (M117 Printing...).
    if (w.letter == 'M' && w.value && takes_text(*w.value)) break;
  }
  return true;
}

}  // namespace

std::string OutputCheck::summary() const {
  if (ok()) return "no problem";
  const OutputProblem& p = problems.front();
  return fmt::format("line {} ({}): {}{}", p.line, p.text, p.what,
                     problem_count > 1 ? fmt::format(" (and {} more problems)", problem_count - 1) : std::string());
}

struct OutputChecker::State {
  explicit State(const MachineProfile& p)
      : profile(p),
        machine_words(p.dialect != Dialect::tcp),
        linear_slack(0.5 * std::pow(10.0, -p.precision_linear) + 1e-9),
        rotary_slack(0.5 * std::pow(10.0, -p.precision_rotary) + 1e-9),
        extruder(char(std::toupper(static_cast<unsigned char>(p.extruder_letter)))) {}

  void problem(std::string_view line, std::string what) {
    ++check.problem_count;
    if (check.problems.size() < kListed) check.problems.push_back({line_no, std::move(what), std::string(line.substr(0, 80))});
  }

  void read(std::string_view line) {
    ++line_no;
    if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
    if (!words_of(line, words)) {
      problem(line, "a comment in parentheses does not close");
      return;
    }
    bool g92 = false, moves = false, parameters = false;
    // G28 X Y homes these axes and M84 X Y E disables their motors: their letters are flags,
    // without a number. Elsewhere (G1 X) a letter without one is an error.
    const bool flags = std::any_of(words.begin(), words.end(), [](const Word& w) {
      return (w.letter == 'G' && w.value == 28.0) || (w.letter == 'M' && w.value);
    });
    for (const Word& w : words) {
      if (flags && w.text.empty()) continue;
      if (!w.value || !std::isfinite(*w.value)) {
        problem(line, fmt::format("{}{} is not a finite number", w.letter, w.text));
        continue;
      }
      const double v = *w.value;
      if (w.letter == 'G') {
        if (v == 90.0) absolute = true;
        else if (v == 91.0) absolute = false;
        else if (v == 92.0 || v == 92.1) g92 = true;
        else if (v == 10.0) parameters = true;
        else if (v == 0.0 || v == 1.0) motion = moves = true;
        else if (v == 2.0 || v == 3.0 || v == 28.0 || v == 53.0) motion = false;  // not ours to range-check
      } else if (w.letter == 'M') {
        parameters = true;
      } else if (w.letter == 'F' && !(v > 0.0)) {
        problem(line, fmt::format("feed F{} is not positive", w.text));
      } else if (w.letter == 'T' && &w == &words.front() && (v < 0.0 || v != std::floor(v) || v >= double(profile.tools.size()))) {
        problem(line, fmt::format("tool T{}: the machine has tools 0 to {}", w.text, profile.tools.size() - 1));
      }
    }
    // The axis letters of M codes and G10 are parameters, not positions (M92 Z400 steps/mm, M201
    // X3000 accelerations, G10 tool offsets): a host's start code has them.
    if (g92 || parameters || !absolute) return;
    bool has_axis = false;
    for (const Word& w : words) {
      if (!w.value || !std::isfinite(*w.value) || w.letter == extruder) continue;
      for (const LinearAxis& a : profile.linear)
        if (w.letter == a.letter && machine_words) {
          has_axis = true;
          if (*w.value < a.min_mm - linear_slack || *w.value > a.max_mm + linear_slack)
            problem(line, fmt::format("{}{} is outside the axis's travel [{:.6g}, {:.6g}] mm", w.letter, w.text, a.min_mm, a.max_mm));
        }
      for (const RotaryAxis& a : profile.rotary)
        if (w.letter == a.letter) {
          has_axis = true;
          const double lo = rad_to_deg(a.min_rad), hi = rad_to_deg(a.max_rad);
          if (!a.continuous && (*w.value < lo - rotary_slack || *w.value > hi + rotary_slack))
            problem(line, fmt::format("{}{} is outside the axis's range [{:.6g}, {:.6g}] deg", w.letter, w.text, lo, hi));
        }
    }
    if (has_axis && (moves || motion)) ++check.moves;
  }

  const MachineProfile& profile;
  const bool machine_words;
  const double linear_slack, rotary_slack;
  const char extruder;
  bool absolute = true;
  bool motion = false;                    // the modal G0/G1: a line of axis words alone moves too
  std::vector<Word> words;
  std::size_t line_no = 0;
  OutputCheck check;
};

OutputChecker::OutputChecker(const MachineProfile& profile) : state_(std::make_unique<State>(profile)) {}
OutputChecker::~OutputChecker() = default;
void OutputChecker::line(std::string_view text) { state_->read(text); }

OutputCheck OutputChecker::finish() {
  state_->check.lines = state_->line_no;
  return std::move(state_->check);
}

OutputCheck check_output_gcode(std::string_view gcode, const MachineProfile& profile) {
  OutputChecker checker(profile);
  for_each_line(gcode, [&](std::string_view line) { checker.line(line); });
  return checker.finish();
}

OutputCheck require_valid_output(std::string_view gcode, const MachineProfile& profile) {
  OutputCheck check = check_output_gcode(gcode, profile);
  if (!check.ok()) throw OutputRejected(check);
  return check;
}

}  // namespace maam
