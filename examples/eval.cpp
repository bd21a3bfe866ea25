// hlmpc-eval: evaluates one method over seeded closed-loop trials (success, collision, time-out).
// The program is programs::eval_main (src/programs/eval_main.cpp): the programs compile together,
// once, in the programs library (docs/architecture.md).
#include "programs/mains.hpp"

int main(int argc, char** argv) {
  return programs::eval_main(argc, argv);
}
