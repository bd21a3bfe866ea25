/// @file
/// Training spread over the ranks. Every rank runs the same training loop on the same seeds; an
/// update's closed-loop rollouts are split by contiguous blocks and their summaries (four
/// numbers each) exchanged, so every rank computes the same gradient and Adam step. Rank 0's
/// parameters are then broadcast, so that the ranks cannot drift apart, and only rank 0 writes
/// files. The result does not depend on the number of ranks.
#pragma once

#include <functional>
#include <vector>

#include "hlmpc/distributed/byte_buffer.hpp"
#include "hlmpc/distributed/mpi_context.hpp"
#include "hlmpc/learning/adam.hpp"
#include "hlmpc/learning/policy.hpp"
#include "hlmpc/learning/rewards.hpp"

namespace hlmpc::distributed {

/// The `TrainerOptions::exchange` that spreads rollouts over the world of `mpi` (which must
/// outlive the trainer).
inline auto rollout_exchange(const MpiContext& mpi) {
  return [&mpi](std::size_t count, const std::function<void(std::size_t, std::size_t)>& run,
                std::vector<RewardContext::EpisodeSummary>& summaries) {
    const auto [begin, end] = mpi.block(count);
    run(begin, end);
    ByteWriter w;
    for (std::size_t i = begin; i < end; ++i) w.put(summaries[i]);
    const std::vector<char> all = mpi.all_gather(w.bytes());
    ByteReader r(all.data(), all.size());
    for (std::size_t i = 0; i < count; ++i) summaries[i] = r.get<RewardContext::EpisodeSummary>();
    if (!r.done()) throw std::runtime_error("distributed: the rollout exchange is inconsistent");
  };
}

/// Makes every rank's parameters rank 0's (after an update).
inline void synchronise(const MpiContext& mpi, Policy& policy) {
  mpi.broadcast(policy.network().parameters());
}

}  // namespace hlmpc::distributed
