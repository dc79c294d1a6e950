// The last look at written G-code before it is handed over: a number a firmware cannot read (NaN,
// inf), a feed that is not positive, an axis word outside the machine's travel, a tool the machine
// does not have. A planner bug must stop the output here, not on the machine.
#pragma once

#include <cstddef>
#include <memory>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

#include "maam/machine/machine_profile.hpp"

namespace maam {

struct OutputProblem {
  std::size_t line = 0;                   //!< 1-based
  std::string what;
  std::string text;                       //!< the line, cut at 80 characters
};

struct OutputCheck {
  std::size_t lines = 0;
  std::size_t moves = 0;                  //!< G0/G1 lines whose axis words were range-checked
  std::size_t problem_count = 0;
  std::vector<OutputProblem> problems;    //!< the first few, in line order
  bool ok() const { return problem_count == 0; }
  //! "line N (text): what" for the first problem, and how many there are.
  std::string summary() const;
};

//! Axis ranges hold for the machine axes a profile writes (not the tip words of a TCP dialect)
//! under G90, within half a unit of the written precision; G91 moves, G92 lines and the axis
//! letters of M codes and G10 (parameters) are not positions. Comments (after ';', in
//! parentheses) are not read.
OutputCheck check_output_gcode(std::string_view gcode, const MachineProfile& profile);

//! The same check fed one line at a time (without its newline), as a writer produces them.
class OutputChecker {
 public:
  explicit OutputChecker(const MachineProfile& profile);
  ~OutputChecker();
  OutputChecker(const OutputChecker&) = delete;
  OutputChecker& operator=(const OutputChecker&) = delete;
  void line(std::string_view text);
  OutputCheck finish();                   //!< once, after the last line

 private:
  struct State;
  std::unique_ptr<State> state_;
};

//! Thrown when written G-code fails the check: a planner bug, not the user's input.
class OutputRejected : public std::runtime_error {
 public:
  explicit OutputRejected(const OutputCheck& check)
      : std::runtime_error("the written G-code fails its last check (" + check.summary() +
                           "), so none is written; this is a planner bug, please report it with the input") {}
};

//! The check, throwing OutputRejected when it fails.
OutputCheck require_valid_output(std::string_view gcode, const MachineProfile& profile);

}  // namespace maam
