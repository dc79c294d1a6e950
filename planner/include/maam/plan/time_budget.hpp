// A wall-clock budget for planning: a host that gives up on slow answers (the engine's 5-minute
// call deadline) gets a plain answer in time instead. Past its deadline a plan is abandoned.
#pragma once

#include <chrono>
#include <stdexcept>
#include <string>

namespace maam {

using Deadline = std::chrono::steady_clock::time_point;

//! No deadline.
constexpr Deadline kNoDeadline = Deadline::max();

//! A deadline `seconds` from now; none for NaN or more than 1e9 s.
Deadline deadline_in(double seconds);

//! Thrown by the planner between toolpaths once the deadline has passed: nothing of the plan is
//! used, so nothing half-planned reaches the machine.
class BudgetExceeded : public std::runtime_error {
 public:
  explicit BudgetExceeded(const std::string& what) : std::runtime_error(what) {}
};

//! Throws BudgetExceeded naming `what` when `deadline` has passed.
void check_deadline(Deadline deadline, const char* what);

}  // namespace maam
