// hlmpc-policy: looks at and exports policy files.
// The program is programs::policy_main (src/programs/policy_main.cpp): the programs compile
// together, once, in the programs library (docs/architecture.md).
#include "programs/mains.hpp"

int main(int argc, char** argv) {
  return programs::policy_main(argc, argv);
}
