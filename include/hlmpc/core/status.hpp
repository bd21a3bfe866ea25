/// @file
/// Solver status: an outcome is a value, not an exception.
#pragma once

#include <string_view>

namespace hlmpc {

/// How a solve ended.
enum class Status {
  converged,       ///< first-order optimality within tolerance
  max_iterations,  ///< the iteration cap was reached; the result is the last iterate
  deadline,        ///< the wall-clock deadline was reached; the result is the last iterate
  failed,          ///< numerical failure or an error inside a callback; see the message
};

/// The status as a lower-case word ("converged", "max_iterations", "deadline", "failed").
constexpr std::string_view to_string(Status s) {
  switch (s) {
    case Status::converged:
      return "converged";
    case Status::max_iterations:
      return "max_iterations";
    case Status::deadline:
      return "deadline";
    case Status::failed:
      return "failed";
  }
  return "unknown";
}

}  // namespace hlmpc
