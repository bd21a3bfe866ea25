/// @file
/// Exceptions thrown by hlmpc on misuse and bad input (never on solver non-convergence).
#pragma once

#include <stdexcept>
#include <string>

namespace hlmpc {

/// Thrown when a setting, an argument or a file holds a bad value; the message names it.
class invalid_argument : public std::invalid_argument {
 public:
  using std::invalid_argument::invalid_argument;
};

namespace detail {
/// Throws hlmpc::invalid_argument "<field> = <value>: <why>" when `ok` is false.
template <class T>
void require(bool ok, const char* field, const T& value, const char* why) {
  if (!ok) {
    throw invalid_argument(std::string(field) + " = " + std::to_string(value) + ": " + why);
  }
}
}  // namespace detail

}  // namespace hlmpc
