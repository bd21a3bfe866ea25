// The demo programs take no options; this gives them a --help (what they show, one example
// command) and refuses anything else with a message, as the programs with options do.
#pragma once

#include <cstdio>
#include <string_view>

namespace programs {

/// Returns -1 when the demo should run, else the exit code (0 after --help, 2 for a bad argument).
inline int demo_arguments(int argc, char** argv, const char* description, const char* example) {
  if (argc < 2) return -1;
  const std::string_view arg = argv[1];
  if (argc == 2 && (arg == "--help" || arg == "-h")) {
    std::printf("%s\nUsage: %s\n\nThe demo takes no options.\n\nExample: %s\n", description,
                argv[0], example);
    return 0;
  }
  std::fprintf(stderr, "%s: takes no arguments, got '%s' (run with --help)\n", argv[0], argv[1]);
  return 2;
}

}  // namespace programs
