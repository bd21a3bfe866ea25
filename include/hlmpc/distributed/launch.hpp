/// @file
/// Whether this process was started by an MPI launcher (mpirun, mpiexec, SLURM's srun), read from
/// the environment the launchers set: needs no MPI headers, so a build without MPI can still
/// refuse to run P unaware copies.
#pragma once

#include <algorithm>
#include <cstddef>
#include <cstdlib>
#include <string>
#include <utility>

namespace hlmpc::distributed {

/// The number of processes the launcher started, or 1 when none did (or it does not say).
inline int launched_world_size() {
  for (const char* name : {"OMPI_COMM_WORLD_SIZE", "PMI_SIZE", "PMIX_SIZE", "MPI_LOCALNRANKS"}) {
    if (const char* v = std::getenv(name); v && *v) {
      const int n = std::atoi(v);
      if (n > 0) return n;
    }
  }
  return 1;
}

/// This process's rank as the launcher set it, 0 when none did.
inline int launched_rank() {
  for (const char* name : {"OMPI_COMM_WORLD_RANK", "PMI_RANK", "PMIX_RANK"}) {
    if (const char* v = std::getenv(name); v && *v) return std::atoi(v);
  }
  return 0;
}

/// Whether an MPI launcher started this process (even as a single rank).
inline bool launched_by_mpi() {
  for (const char* name : {"OMPI_COMM_WORLD_SIZE", "PMI_SIZE", "PMIX_RANK", "PMI_RANK"}) {
    if (const char* v = std::getenv(name); v && *v) return true;
  }
  return false;
}

/// Rank r's share of `count` items among `size` ranks: the contiguous block [begin, end), the
/// first `count % size` ranks one item longer.
inline std::pair<std::size_t, std::size_t> block_of(int r, int size, std::size_t count) {
  const std::size_t p = static_cast<std::size_t>(size), q = count / p, extra = count % p;
  const std::size_t rr = static_cast<std::size_t>(r);
  const std::size_t begin = rr * q + std::min(rr, extra);
  return {begin, begin + q + (rr < extra ? 1 : 0)};
}

}  // namespace hlmpc::distributed
