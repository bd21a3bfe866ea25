// hlmpc-stress: solves seeded random MPC instances and drives episodes, and counts what goes wrong.
// The program is programs::stress_main (src/programs/stress_main.cpp): the programs compile
// together, once, in the programs library (docs/architecture.md).
#include "programs/mains.hpp"

int main(int argc, char** argv) {
  return programs::stress_main(argc, argv);
}
