// hlmpc-train: trains the high-level policy through the closed-loop MPC over a curriculum.
// The program is programs::train_main (src/programs/train_main.cpp): the programs compile together,
// once, in the programs library (docs/architecture.md).
#include "programs/mains.hpp"

int main(int argc, char** argv) {
  return programs::train_main(argc, argv);
}
