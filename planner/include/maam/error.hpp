// The one exception type for invalid input: it names where the problem is and what to fix.
#pragma once

#include <stdexcept>
#include <string>

namespace maam {

class InputError : public std::runtime_error {
 public:
  //! `where`: file, file:line or profile field; `message`: what is wrong and what to do about it.
  InputError(std::string where, const std::string& message)
      : std::runtime_error(where.empty() ? message : where + ": " + message), where_(std::move(where)) {}

  const std::string& where() const { return where_; }

 private:
  std::string where_;
};

}  // namespace maam
