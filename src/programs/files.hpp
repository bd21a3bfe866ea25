// Shared by the hlmpc programs: the files around the work. Output paths checked before the work
// starts, input paths checked with a message that says what is wrong, the shipped policies, and
// the plotting scripts run with a Python that has matplotlib. Compiled once (files.cpp).
#pragma once

#include <filesystem>
#include <string>
#include <vector>

namespace programs {

/// Throws std::invalid_argument unless `dir` is a directory this process may write into.
void require_writable_directory(const std::filesystem::path& dir, const std::string& option);

/// Prepares `path` for a file the program writes at the end of its work (`option` names it in
/// messages): refuses a directory, creates the parent directory, checks that it is writable.
/// Runs before the first trial or update, so a bad path costs nothing.
void prepare_output_file(const std::string& path, const std::string& option);

/// Prepares an output directory: refuses a file, creates the directory, checks that it is
/// writable.
void prepare_output_directory(const std::string& path, const std::string& option);

/// Throws std::invalid_argument unless `path` is a readable, non-empty regular file.
void check_input_file(const std::string& path, const std::string& option);

/// hlmpc's data directory (the shipped policies and the plotting scripts): the override if set,
/// else $HLMPC_DATA_DIR if set, else share/hlmpc beside the program's bin/ directory, which is
/// where both the build tree and an installed prefix keep them.
std::filesystem::path data_directory();

/// The override of data_directory(), for an embedding (the Python module) that knows better.
std::filesystem::path& data_directory_override();

/// The shipped policy of a learned method, by its command-line name ("mpc-crl", ...).
std::filesystem::path shipped_policy(const std::string& method);

/// A Python interpreter that has matplotlib: Debian's /usr/bin/python3 first (the `python3` on
/// PATH may be another interpreter without Debian's packages), then `python3` on PATH. Empty if
/// neither has it.
std::string plotting_python();

/// Runs the plotting script `script` (scripts/NAME.py in the data directory) with `args`.
/// Returns true when it succeeded; otherwise says on stderr why (no matplotlib: what to install).
bool run_plot_script(const std::string& script, const std::vector<std::string>& args);

}  // namespace programs
