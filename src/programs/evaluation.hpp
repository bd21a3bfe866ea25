// One evaluation as hlmpc-eval runs it, shared by hlmpc-eval and the Python module
// (hlmpc.evaluate), so that both give the same numbers and the same summary keys. Compiled once:
// evaluation.cpp dispatches to one translation unit per (scenario, solver) pair
// (evaluation_pair.hpp), which also build in parallel.
#pragma once

#include <nlohmann/json_fwd.hpp>  // the summary is built in evaluation.cpp

#include <cstdint>
#include <functional>
#include <optional>

#include "hlmpc/closed_loop/evaluation.hpp"
#include "programs/options.hpp"

namespace programs {

/// What to evaluate: the method and its world, the trials and their seed.
struct EvaluationRequest {
  CommonOptions common;
  int trials = 100;
  std::uint64_t seed = 1;
  int threads = 0;
  std::optional<double> flow_speed_std;    ///< paper scenario: replaces the flow speed's std
  std::function<void(int, int)> progress;  ///< (done, total), from the workers; may be empty
  /// Under MPI: this process runs rank `rank`'s block of the trials among `ranks`
  /// (hlmpc::distributed::block_of), and the ranks' results are gathered afterwards
  /// (hlmpc::distributed::gather_evaluation).
  int rank = 0;
  int ranks = 1;
};

/// Runs the evaluation (this rank's block of it). Throws std::invalid_argument for a request that
/// cannot run.
hlmpc::Evaluation run_evaluation(const EvaluationRequest& r);

/// The summary of hlmpc-eval --json (keys: docs/scenario.md) for the request's whole
/// evaluation `ev`.
nlohmann::json evaluation_summary(const EvaluationRequest& r, const hlmpc::Evaluation& ev);

}  // namespace programs
