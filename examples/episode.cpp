// hlmpc-episode: runs one closed-loop episode and writes it as CSV (and, with --plot, PNG).
// The program is programs::episode_main (src/programs/episode_main.cpp): the programs compile
// together, once, in the programs library (docs/architecture.md).
#include "programs/mains.hpp"

int main(int argc, char** argv) {
  return programs::episode_main(argc, argv);
}
