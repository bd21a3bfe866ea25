// The one instantiation of each real-time solver for the programs' car (solvers.hpp).
#include "programs/solvers.hpp"

template class hlmpc::StructuredSolver<hlmpc::DynamicBicycle>;
template class hlmpc::ActiveSetSolver<hlmpc::DynamicBicycle>;
