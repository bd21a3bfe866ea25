// hlmpc-solve: solves MPC instances read from JSON (a file or "-" for stdin) and prints the
// results as JSON. Schema: docs/solve_json.md.
#include <fstream>
#include <iostream>
#include <sstream>

#include "programs/command_line.hpp"
#include "programs/files.hpp"
#include "programs/solve.hpp"

using programs::Car;
using programs::solve_one;

int main(int argc, char** argv) {
  programs::CommandLine cli{"Solve hlmpc MPC instances given as JSON; prints the results as JSON."};
  std::string input;
  std::string solver_override;
  std::string mpc = std::string(hlmpc::to_string(programs::default_actuation));
  cli.add("input", input, "JSON file with one instance or an array of them, or - for stdin")
      .required();
  cli.add("--solver", solver_override,
          "solver for every instance (default: the instance's \"solver\", else active-set): "
          "structured, active-set, slsqp, ipopt, mma, ccsaq, lbfgs, ...");
  cli.add("--mpc", mpc,
          "the MPC of instances without an \"mpc\" key: paper (input bounds only) or "
          "rate-limited (a passenger car's jerk and steering-rate bounds too)")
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
    const hlmpc::MpcSettings<Car> base = programs::instance_base_settings(mpc);
    const bool many = doc.is_array();
    const nlohmann::json items = many ? doc : nlohmann::json::array({doc});
    std::vector<hlmpc::io::JsonInstance<Car>> instances;
    for (std::size_t i = 0; i < items.size(); ++i) {
      const std::string where = many ? "instance " + std::to_string(i) + ": " : "";
      instances.push_back(hlmpc::io::read_instance<Car>(items[i], base, where));
    }
    nlohmann::json out = nlohmann::json::array();
    for (const auto& item : instances) {
      out.push_back(hlmpc::io::result_to_json(
          solve_one(item, programs::solver_name_for(item, solver_override))));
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
