// The programs' choice of MPC where nothing else chooses one (MPC-HE, training without a policy
// to follow, hlmpc-search, hlmpc-solve): constants, so that every program and the Python module
// agree.
#pragma once

#include "hlmpc/mpc/actuation.hpp"

namespace programs {

/// The actuation of the programs' MPC by default (docs/mpc.md, "Input-rate bounds").
inline constexpr hlmpc::Actuation default_actuation = hlmpc::Actuation::paper;

/// Whether the programs' MPC has the moving goal by default (docs/mpc.md, "The moving goal");
/// `--goal static` gives the paper's.
inline constexpr bool default_moving_goal = true;

/// The name of the default goal, as --goal spells it.
inline constexpr const char* default_goal_name = default_moving_goal ? "moving" : "static";

}  // namespace programs
