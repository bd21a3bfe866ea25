// What the tests need to check an error's message.
#pragma once

#include <string>

#include "hlmpc/core/exceptions.hpp"

namespace hlmpc_tests {

/// The message of the hlmpc::invalid_argument that `f()` throws, or "" when it throws none.
template <class F>
std::string message_of(F&& f) {
  try {
    f();
  } catch (const hlmpc::invalid_argument& e) {
    return e.what();
  }
  return "";
}

}  // namespace hlmpc_tests
