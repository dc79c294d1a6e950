#include "maam/plan/time_budget.hpp"

#include <algorithm>
#include <cmath>

namespace maam {

Deadline deadline_in(double seconds) {
  // Beyond any host's patience (or not a number): none, and no overflow of the clock.
  if (std::isnan(seconds) || seconds > 1e9) return kNoDeadline;
  using Duration = std::chrono::steady_clock::duration;
  return std::chrono::steady_clock::now() +
         std::chrono::duration_cast<Duration>(std::chrono::duration<double>(std::max(seconds, 0.0)));
}

void check_deadline(Deadline deadline, const char* what) {
  if (deadline != kNoDeadline && std::chrono::steady_clock::now() >= deadline)
    throw BudgetExceeded(std::string("the planning time budget ran out while planning ") + what);
}

}  // namespace maam
