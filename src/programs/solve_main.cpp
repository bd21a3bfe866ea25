// hlmpc-solve: solves MPC instances read from JSON (a file or "-" for stdin) and prints the
// results as JSON. Schema: docs/solve_json.md. Compiled with the solver choice (solve.cpp) in
// hlmpc_programs_solve: the two share the JSON instance's instantiations.
#include <fstream>
#include <iostream>
#include <sstream>

#include "programs/command_line.hpp"
#include "programs/files.hpp"
#include "programs/mains.hpp"
#include "programs/solve.hpp"

namespace programs {

int solve_main(int argc, char** argv) {
  CommandLine cli{"Solve hlmpc MPC instances given as JSON; prints the results as JSON."};
  std::string input;
  std::string solver_override;
  std::string mpc = std::string(hlmpc::to_string(default_actuation));
  cli.add("input", input, "JSON file with one instance or an array of them, or - for stdin")
      .required();
  cli.add("--solver", solver_override,
          "solver for every instance (default: the instance's \"solver\", else active-set): "
          "structured, active-set, slsqp, ipopt, mma, ccsaq, lbfgs, ...");
  cli.add("--mpc", mpc,
          "the MPC of instances without an \"mpc\" key: paper (input bounds only) or "
          "rate-limited (a passenger car's jerk and steering-rate bounds too, and a "
          "steering-rate weight)")
      .one_of({"paper", "rate-limited"})
      .show_default();
  cli.footer("Example: hlmpc-solve --solver active-set tests/data/instance.json\n");
  if (const int exit_code = cli.parse(argc, argv); exit_code >= 0) return exit_code;
  try {
    nlohmann::json doc;
    try {
      if (input == "-") {
        doc = nlohmann::json::parse(std::cin);
      } else {
        try {
          check_input_file(input, "input");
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
    const std::vector<hlmpc::io::JsonInstance<Car>> instances = read_instances(doc, mpc);
    nlohmann::json out = nlohmann::json::array();
    for (const auto& item : instances) {
      out.push_back(
          hlmpc::io::result_to_json(solve_one(item, solver_name_for(item, solver_override))));
    }
    std::cout << (doc.is_array() ? out : out[0]).dump() << "\n";
    return 0;
  } catch (const hlmpc::invalid_argument& e) {
    std::cerr << "hlmpc-solve: " << e.what() << "\n";
    return 2;
  } catch (const nlohmann::json::exception& e) {
    std::cerr << "hlmpc-solve: bad input: " << e.what() << "\n";
    return 2;
  }
}

}  // namespace programs
