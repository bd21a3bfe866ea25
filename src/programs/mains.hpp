// The hlmpc programs' entry points (examples/*.cpp are their main functions). The six
// closed-loop programs are compiled together in one translation unit of hlmpc_program_mains
// (src/programs/CMakeLists.txt), where the closed loop, the trainer and the search are
// instantiated once for all six; hlmpc-solve's is in hlmpc_programs_solve, with the solver choice.
#pragma once

namespace programs {

/// hlmpc-eval: Evaluates one method over seeded closed-loop trials (success, collision, time-out).
/// Returns the exit status.
int eval_main(int argc, char** argv);

/// hlmpc-episode: Runs one closed-loop episode and writes it as CSV (and, with --plot, PNG).
/// Returns the exit status.
int episode_main(int argc, char** argv);

/// hlmpc-train: Trains the high-level policy through the closed-loop MPC over a curriculum. Returns
/// the exit status.
int train_main(int argc, char** argv);

/// hlmpc-stress: Solves seeded random MPC instances and drives episodes, and counts what goes
/// wrong. Returns the exit status.
int stress_main(int argc, char** argv);

/// hlmpc-search: Searches, for each scenario of an evaluation set, a decision vector z that
/// succeeds. Returns the exit status.
int search_main(int argc, char** argv);

/// hlmpc-policy: Looks at and exports policy files. Returns the exit status.
int policy_main(int argc, char** argv);

/// hlmpc-solve: Solves MPC instances read from JSON and prints the results as JSON. Returns the
/// exit status.
int solve_main(int argc, char** argv);

}  // namespace programs
