// The real-time solvers for the programs' car, compiled once: every translation unit of the
// programs, the Python module, the benchmarks and the tests that includes this header uses the
// instantiation in solvers.cpp instead of compiling its own (docs/architecture.md).
#pragma once

#include "hlmpc/models/dynamic_bicycle.hpp"
#include "hlmpc/solvers/active_set_solver.hpp"
#include "hlmpc/solvers/structured_solver.hpp"

namespace programs {

/// The vehicle model of the programs.
using Car = hlmpc::DynamicBicycle;

}  // namespace programs

extern template class hlmpc::StructuredSolver<hlmpc::DynamicBicycle>;
extern template class hlmpc::ActiveSetSolver<hlmpc::DynamicBicycle>;
