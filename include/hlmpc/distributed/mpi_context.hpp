/// @file
/// The MPI layer: one world of P processes (ranks), each with its own threads. Every rank runs
/// the same program on the same inputs; only the closed-loop episodes are split, by contiguous
/// blocks of their index, and their results are exchanged, so the results do not depend on P.
/// Needs MPI (Debian's libopenmpi-dev): include it only where the program links MPI::MPI_CXX.
#pragma once

#include <mpi.h>

#include <Eigen/Core>

#include <algorithm>
#include <cstdint>
#include <cstdlib>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include "hlmpc/distributed/launch.hpp"

namespace hlmpc::distributed {

/// MPI's lifetime (init in the constructor, finalize in the destructor) and the world's
/// collectives, called from the main thread only.
class MpiContext {
 public:
  /// Starts MPI (thread level "funneled": only the main thread calls MPI) with the program's
  /// arguments; throws std::runtime_error when MPI cannot start.
  MpiContext(int& argc, char**& argv) {
    int provided = 0;
    check(MPI_Init_thread(&argc, &argv, MPI_THREAD_FUNNELED, &provided), "MPI_Init_thread");
    MPI_Comm_rank(MPI_COMM_WORLD, &rank_);
    MPI_Comm_size(MPI_COMM_WORLD, &size_);
  }
  /// Ends MPI.
  ~MpiContext() { MPI_Finalize(); }
  MpiContext(const MpiContext&) = delete;
  MpiContext& operator=(const MpiContext&) = delete;

  /// This process's rank, 0 .. size() - 1.
  int rank() const { return rank_; }
  /// The number of ranks.
  int size() const { return size_; }
  /// Whether this is rank 0, which writes the files.
  bool root() const { return rank_ == 0; }

  /// This rank's share of `count` items: the contiguous block [begin, end).
  std::pair<std::size_t, std::size_t> block(std::size_t count) const {
    return block_of(rank_, count);
  }
  /// Rank r's block of `count` items.
  std::pair<std::size_t, std::size_t> block_of(int r, std::size_t count) const {
    return distributed::block_of(r, size_, count);
  }

  /// Every rank's bytes, concatenated in rank order, on every rank.
  std::vector<char> all_gather(const std::vector<char>& mine) const {
    return gather(mine, /*everyone=*/true);
  }
  /// Every rank's bytes, concatenated in rank order, on rank 0 (empty elsewhere).
  std::vector<char> gather_to_root(const std::vector<char>& mine) const {
    return gather(mine, /*everyone=*/false);
  }
  /// Rank 0's values on every rank (the vector keeps its size, which must agree).
  void broadcast(Eigen::VectorXd& v) const {
    check(MPI_Bcast(v.data(), static_cast<int>(v.size()), MPI_DOUBLE, 0, MPI_COMM_WORLD),
          "MPI_Bcast");
  }
  /// Waits for every rank.
  void barrier() const { check(MPI_Barrier(MPI_COMM_WORLD), "MPI_Barrier"); }
  /// Ends every rank with `code` (after an error on one of them, so that none waits forever).
  [[noreturn]] void abort(int code) const {
    MPI_Abort(MPI_COMM_WORLD, code);
    std::exit(code);
  }

 private:
  static void check(int rc, const char* what) {
    if (rc != MPI_SUCCESS) throw std::runtime_error(std::string(what) + " failed");
  }
  std::vector<char> gather(const std::vector<char>& mine, bool everyone) const {
    const int n = static_cast<int>(mine.size());
    std::vector<int> counts(static_cast<std::size_t>(size_)), offsets(counts.size());
    if (everyone) {
      check(MPI_Allgather(&n, 1, MPI_INT, counts.data(), 1, MPI_INT, MPI_COMM_WORLD),
            "MPI_Allgather");
    } else {
      check(MPI_Gather(&n, 1, MPI_INT, counts.data(), 1, MPI_INT, 0, MPI_COMM_WORLD), "MPI_Gather");
    }
    long total = 0;
    for (std::size_t r = 0; r < counts.size(); ++r) {
      offsets[r] = static_cast<int>(total);
      total += counts[r];
    }
    if (total > 2147483647L) throw std::runtime_error("distributed: a message over 2 GiB");
    std::vector<char> all(everyone || root() ? static_cast<std::size_t>(total) : 0);
    if (everyone) {
      check(MPI_Allgatherv(mine.data(), n, MPI_CHAR, all.data(), counts.data(), offsets.data(),
                           MPI_CHAR, MPI_COMM_WORLD),
            "MPI_Allgatherv");
    } else {
      check(MPI_Gatherv(mine.data(), n, MPI_CHAR, all.data(), counts.data(), offsets.data(),
                        MPI_CHAR, 0, MPI_COMM_WORLD),
            "MPI_Gatherv");
    }
    return all;
  }

  int rank_ = 0;
  int size_ = 1;
};

}  // namespace hlmpc::distributed
