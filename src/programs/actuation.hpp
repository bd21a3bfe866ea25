// The programs' choice of MPC actuation where nothing else chooses one (MPC-HE, training,
// hlmpc-solve): one constant, so that every program and the Python module agree.
#pragma once

#include "hlmpc/mpc/actuation.hpp"

namespace programs {

/// The actuation of the programs' MPC by default (docs/mpc.md, "Input-rate bounds").
inline constexpr hlmpc::Actuation default_actuation = hlmpc::Actuation::paper;

}  // namespace programs
