// One MPC instance solved as hlmpc-solve solves it, shared by hlmpc-solve and the Python
// module (hlmpc.solve).
#pragma once

#include "hlmpc/hlmpc.hpp"
#include "hlmpc/io/json_instance.hpp"
#ifdef HLMPC_HAVE_IPOPT
#include "hlmpc/solvers/ipopt_solver.hpp"
#endif

namespace programs {

using Car = hlmpc::DynamicBicycle;

/// The solver for an instance: `override` if set, else the instance's "solver", else the
/// default (active-set). Throws hlmpc::invalid_argument for IPOPT in a build without it.
inline std::string solver_name_for(const hlmpc::io::JsonInstance<Car>& item,
                                   const std::string& override) {
  const std::string name = !override.empty() ? override : item.solver ? *item.solver : "active-set";
#ifndef HLMPC_HAVE_IPOPT
  if (name == "ipopt") {
    throw hlmpc::invalid_argument("solver = \"ipopt\": not available in this build");
  }
#endif
  return name;
}

/// Solves one instance with the named solver (its tolerance and iteration cap from the
/// instance when given).
inline hlmpc::SolveResult<Car> solve_one(const hlmpc::MpcProblem<Car>& problem,
                                         const hlmpc::io::JsonInstance<Car>& item,
                                         const std::string& solver_name) {
  if (solver_name == "structured") {
    hlmpc::StructuredSolverSettings s;
    if (item.tolerance) s.tolerance = *item.tolerance;
    if (item.max_iterations) s.max_iterations = *item.max_iterations;
    hlmpc::StructuredSolver<Car> solver(problem, s);
    return solver.solve(item.instance);
  }
  if (solver_name == "active-set") {
    hlmpc::ActiveSetSolverSettings s;
    if (item.tolerance) s.tolerance = *item.tolerance;
    if (item.max_iterations) s.max_iterations = *item.max_iterations;
    hlmpc::ActiveSetSolver<Car> solver(problem, s);
    return solver.solve(item.instance);
  }
#ifdef HLMPC_HAVE_IPOPT
  if (solver_name == "ipopt") {
    hlmpc::IpoptSolverSettings s;
    if (item.tolerance) s.tolerance = *item.tolerance;
    if (item.max_iterations) s.max_iterations = *item.max_iterations;
    hlmpc::IpoptSolver<Car> solver(problem, s);
    return solver.solve(item.instance);
  }
#endif
  hlmpc::NloptSolverSettings s;
  s.algorithm = hlmpc::nlopt_algorithm_from_name(solver_name);
  if (item.tolerance) s.tolerance = *item.tolerance;
  if (item.max_iterations) s.max_iterations = *item.max_iterations;
  hlmpc::NloptSolver<Car> solver(problem, s);
  return solver.solve(item.instance);
}

}  // namespace programs
