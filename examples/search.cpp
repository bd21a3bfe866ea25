// hlmpc-search: searches, for each scenario of an evaluation set, a decision vector z that
// succeeds. The program is programs::search_main (src/programs/search_main.cpp): the programs
// compile together, once, in the programs library (docs/architecture.md).
#include "programs/mains.hpp"

int main(int argc, char** argv) {
  return programs::search_main(argc, argv);
}
