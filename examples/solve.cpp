// hlmpc-solve: solves MPC instances read from JSON (a file or "-" for stdin) and prints the
// results as JSON. Schema: docs/solve_json.md.
#include <CLI/CLI.hpp>
#include <fstream>
#include <iostream>
#include <sstream>

#include "hlmpc/hlmpc.hpp"
#include "hlmpc/io/json_instance.hpp"
#include "program_files.hpp"
#ifdef HLMPC_HAVE_IPOPT
#include "hlmpc/solvers/ipopt_solver.hpp"
#endif

namespace {

using Car = hlmpc::DynamicBicycle;

hlmpc::SolveResult<Car> solve_one(const hlmpc::MpcProblem<Car>& problem,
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

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"Solve hlmpc MPC instances given as JSON; prints the results as JSON."};
  std::string input;
  std::string solver_override;
  app.add_option("input", input, "JSON file with one instance or an array of them, or - for stdin")
      ->required();
  app.add_option("--solver", solver_override,
                 "solver for every instance (default: the instance's \"solver\", else active-set): "
                 "structured, active-set, slsqp, ipopt, mma, ccsaq, lbfgs, ...");
  app.footer("Example: hlmpc-solve --solver active-set tests/data/instance.json\n");
  CLI11_PARSE(app, argc, argv);
  try {
    nlohmann::json doc;
    try {
      if (input == "-") {
        doc = nlohmann::json::parse(std::cin);
      } else {
        try {
          programs::check_input_file(input, "input");
        } catch (const std::invalid_argument& e) {
          throw hlmpc::invalid_argument(e.what());
        }
        std::ifstream file(input);
        if (!file) throw hlmpc::invalid_argument("input = \"" + input + "\": cannot open the file");
        doc = nlohmann::json::parse(file);
      }
    } catch (const nlohmann::json::parse_error& e) {
      throw hlmpc::invalid_argument(std::string("input is not valid JSON: ") + e.what());
    }
    const hlmpc::MpcProblem<Car> problem;
    const bool many = doc.is_array();
    const nlohmann::json items = many ? doc : nlohmann::json::array({doc});
    std::vector<hlmpc::io::JsonInstance<Car>> instances;
    for (std::size_t i = 0; i < items.size(); ++i) {
      const std::string where = many ? "instance " + std::to_string(i) + ": " : "";
      instances.push_back(hlmpc::io::read_instance<Car>(items[i], problem.settings(), where));
    }
    nlohmann::json out = nlohmann::json::array();
    for (const auto& item : instances) {
      const std::string name = !solver_override.empty() ? solver_override
                               : item.solver            ? *item.solver
                                                        : "active-set";
#ifndef HLMPC_HAVE_IPOPT
      if (name == "ipopt") {
        throw hlmpc::invalid_argument("solver = \"ipopt\": not available in this build");
      }
#endif
      out.push_back(hlmpc::io::result_to_json(solve_one(problem, item, name)));
    }
    std::cout << (many ? out : out[0]).dump() << "\n";
    return 0;
  } catch (const hlmpc::invalid_argument& e) {
    std::cerr << "hlmpc-solve: " << e.what() << "\n";
    return 2;
  } catch (const nlohmann::json::exception& e) {
    std::cerr << "hlmpc-solve: bad input: " << e.what() << "\n";
    return 2;
  }
}
