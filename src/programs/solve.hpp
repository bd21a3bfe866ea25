// One MPC instance solved as hlmpc-solve solves it, shared by hlmpc-solve and the Python
// module (hlmpc.solve). Compiled once (solve.cpp), which is the only place of the programs that
// sees NLopt's and IPOPT's solvers.
#pragma once

#include <string>
#include <vector>

#include "hlmpc/io/json_instance.hpp"
#include "hlmpc/mpc/problem.hpp"
#include "hlmpc/mpc/solve_result.hpp"
#include "programs/mpc_defaults.hpp"
#include "programs/solvers.hpp"

namespace programs {

/// The solver for an instance: `override` if set, else the instance's "solver", else the
/// default (active-set). Throws hlmpc::invalid_argument for IPOPT in a build without it.
std::string solver_name_for(const hlmpc::io::JsonInstance<Car>& item, const std::string& override);

/// Solves one instance with the named solver, on the MPC of the instance's settings (its
/// actuation), with its tolerance and iteration cap when given.
hlmpc::SolveResult<Car> solve_one(const hlmpc::io::JsonInstance<Car>& item,
                                  const std::string& solver_name);

/// The instances of a JSON document, one instance or an array of them (docs/solve_json.md), each
/// on the MPC of `actuation` ("paper" or "rate-limited") unless its own keys say otherwise.
/// Throws hlmpc::invalid_argument naming the bad value (after "instance i: " in an array), or
/// nlohmann::json::exception for a value of the wrong JSON type.
std::vector<hlmpc::io::JsonInstance<Car>> read_instances(const nlohmann::json& doc,
                                                         const std::string& actuation);

/// The MPC settings an instance starts from: the defaults with `actuation` ("paper" or
/// "rate-limited"; an instance's "mpc" and rate keys override them).
hlmpc::MpcSettings<Car> instance_base_settings(const std::string& actuation);

}  // namespace programs
