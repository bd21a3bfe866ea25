// hlmpc-solve: solves MPC instances read from JSON (a file or "-" for stdin) and prints the
// results as JSON. Schema: docs/solve_json.md. The program is programs::solve_main
// (src/programs/solve_main.cpp), compiled once in the programs library (docs/architecture.md).
#include "programs/mains.hpp"

int main(int argc, char** argv) {
  return programs::solve_main(argc, argv);
}
