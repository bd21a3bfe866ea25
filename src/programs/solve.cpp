// hlmpc-solve's solver choice (solve.hpp).
#include "programs/solve.hpp"

#include "hlmpc/solvers/nlopt_solver.hpp"
#ifdef HLMPC_HAVE_IPOPT
#include "hlmpc/solvers/ipopt_solver.hpp"
#endif

namespace programs {

namespace {

// The solver's settings with the instance's tolerance and iteration cap, where it gives them.
template <class Settings>
Settings with_instance_limits(Settings s, const hlmpc::io::JsonInstance<Car>& item) {
  if (item.tolerance) s.tolerance = *item.tolerance;
  if (item.max_iterations) s.max_iterations = *item.max_iterations;
  return s;
}

template <class S>
hlmpc::SolveResult<Car> solve_with(const hlmpc::MpcProblem<Car>& problem,
                                   const hlmpc::io::JsonInstance<Car>& item,
                                   typename S::Settings settings = {}) {
  S solver(problem, with_instance_limits(settings, item));
  return solver.solve(item.instance);
}

}  // namespace

std::string solver_name_for(const hlmpc::io::JsonInstance<Car>& item, const std::string& override) {
  const std::string name = !override.empty() ? override : item.solver ? *item.solver : "active-set";
#ifndef HLMPC_HAVE_IPOPT
  if (name == "ipopt") {
    throw hlmpc::invalid_argument("solver = \"ipopt\": not available in this build");
  }
#endif
  return name;
}

hlmpc::MpcSettings<Car> instance_base_settings(const std::string& actuation) {
  return hlmpc::with_actuation(hlmpc::MpcSettings<Car>{},
                               hlmpc::actuation_from_name(actuation, "--mpc"));
}

std::vector<hlmpc::io::JsonInstance<Car>> read_instances(const nlohmann::json& doc,
                                                         const std::string& actuation) {
  const hlmpc::MpcSettings<Car> base = instance_base_settings(actuation);
  const bool many = doc.is_array();
  const nlohmann::json items = many ? doc : nlohmann::json::array({doc});
  std::vector<hlmpc::io::JsonInstance<Car>> instances;
  for (std::size_t i = 0; i < items.size(); ++i) {
    const std::string where = many ? "instance " + std::to_string(i) + ": " : "";
    instances.push_back(hlmpc::io::read_instance<Car>(items[i], base, where));
  }
  return instances;
}

hlmpc::SolveResult<Car> solve_one(const hlmpc::io::JsonInstance<Car>& item,
                                  const std::string& solver_name) {
  const hlmpc::MpcProblem<Car> problem(Car{}, item.settings);
  if (solver_name == "structured") return solve_with<hlmpc::StructuredSolver<Car>>(problem, item);
  if (solver_name == "active-set") return solve_with<hlmpc::ActiveSetSolver<Car>>(problem, item);
#ifdef HLMPC_HAVE_IPOPT
  if (solver_name == "ipopt") return solve_with<hlmpc::IpoptSolver<Car>>(problem, item);
#endif
  hlmpc::NloptSolverSettings s;
  s.algorithm = hlmpc::nlopt_algorithm_from_name(solver_name);
  return solve_with<hlmpc::NloptSolver<Car>>(problem, item, s);
}

}  // namespace programs
