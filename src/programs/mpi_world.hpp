// Shared by hlmpc-eval and hlmpc-train: the MPI world when an MPI launcher (mpirun, srun)
// started the program, in a build with MPI (docs/distributed.md). Without MPI in the build, P
// launched copies would each do all the work and write the same files: refused with a message.
#pragma once

#include <cstdio>
#include <memory>
#include <stdexcept>
#include <string>

#include "hlmpc/distributed/launch.hpp"
#if HLMPC_HAVE_MPI
#include "hlmpc/distributed/mpi_context.hpp"
#endif

namespace programs {

#if HLMPC_HAVE_MPI
using World = hlmpc::distributed::MpiContext;
#else
/// Stands in for the MPI world in a build without MPI; never constructed.
struct World {
  int rank() const { return 0; }
  int size() const { return 1; }
  bool root() const { return true; }
  [[noreturn]] void abort(int code) const { std::exit(code); }
};
#endif

/// The MPI world if an MPI launcher started this process (null otherwise). Throws
/// std::invalid_argument when a launcher started several copies of a build without MPI.
inline std::unique_ptr<World> start_world([[maybe_unused]] int& argc,
                                          [[maybe_unused]] char**& argv) {
  if (!hlmpc::distributed::launched_by_mpi()) return nullptr;
#if HLMPC_HAVE_MPI
  return std::make_unique<World>(argc, argv);
#else
  const int n = hlmpc::distributed::launched_world_size();
  if (n > 1) {
    throw std::invalid_argument(
        "started by an MPI launcher as one of " + std::to_string(n) +
        " processes, but this build has no MPI: install libopenmpi-dev and openmpi-bin "
        "(scripts/install-deps.sh) and reconfigure, or run a single process");
  }
  return nullptr;
#endif
}

/// After an error on one rank: ends every rank (the others may be waiting for this one).
inline void end_world_after_error(const World* world, int code) {
  if (world && world->size() > 1) world->abort(code);
}

}  // namespace programs
