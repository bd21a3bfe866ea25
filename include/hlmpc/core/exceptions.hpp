/// @file
/// Exceptions thrown by hlmpc on misuse and bad input (never on solver non-convergence).
#pragma once

#include <cmath>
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

/// Throws "<name>[i] = <value>: must be finite" for the first non-finite entry of v. Builds the
/// message only on failure, so it is cheap enough for every solve.
template <class V>
void require_finite_entries(const V& v, const char* name) {
  for (int i = 0; i < static_cast<int>(v.size()); ++i) {
    if (!std::isfinite(v(i))) {
      throw invalid_argument(std::string(name) + "[" + std::to_string(i) +
                             "] = " + std::to_string(v(i)) + ": must be finite");
    }
  }
}

/// Validates the stopping criteria every solver's settings share: an iteration cap of at least 1,
/// a positive finite tolerance, a non-negative deadline (infinity allowed) [s].
inline void require_stopping_criteria(int max_iterations, double tolerance, double deadline) {
  require(max_iterations >= 1, "max_iterations", max_iterations, "must be at least 1");
  require(std::isfinite(tolerance) && tolerance > 0, "tolerance", tolerance, "must be positive");
  require(!std::isnan(deadline) && deadline >= 0, "deadline", deadline, "must be non-negative");
}
}  // namespace detail

}  // namespace hlmpc
