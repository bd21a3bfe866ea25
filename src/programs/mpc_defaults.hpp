// The programs' choice of MPC where nothing else chooses one (MPC-HE, training without a policy
// to follow, hlmpc-search, hlmpc-solve): constants, so that every program and the Python module
// agree.
#pragma once

#include "hlmpc/mpc/actuation.hpp"
#include "programs/run_config.hpp"

namespace programs {

/// The actuation of the programs' MPC by default (docs/mpc.md, "Input-rate bounds").
inline constexpr hlmpc::Actuation default_actuation = hlmpc::Actuation::paper;

/// The goal of the programs' MPC by default (docs/mpc.md, "The moving goal"); `--goal static`
/// gives the paper's.
inline constexpr Goal default_goal = Goal::moving;

/// The plant of the programs by default (docs/plant.md): the paper's ideal plant, until the
/// policies are trained in the passenger car's (`--plant passenger-car`).
inline constexpr hlmpc::PlantKind default_plant = hlmpc::PlantKind::ideal;

}  // namespace programs
