// The command-line flags of the options every closed-loop program takes (CLI11), compiled once
// (command_line.cpp).
#pragma once

#include <CLI/CLI.hpp>
#include <string>

#include "programs/options.hpp"

namespace programs {

/// `--sim` and `--road`: the simulator (numeric or SUMO) and, in SUMO, the road.
void add_simulator_options(CLI::App& app, std::string& sim, std::string& road);

/// `--decision-period`, for the programs that run closed loops with a decision source.
void add_decision_period_option(CLI::App& app, CommonOptions& o);

/// `--solver`, for the programs that run closed loops with either real-time solver.
void add_solver_option(CLI::App& app, CommonOptions& o);

/// `--method`, `--policy`, `--scenario`, `--sim`, `--road`, `--curriculum`, `--max-iterations`.
void add_common_options(CLI::App& app, CommonOptions& o);

/// --mpc (part of the common options; hlmpc-train adds it alone).
void add_mpc_option(CLI::App& app, CommonOptions& o);

}  // namespace programs
