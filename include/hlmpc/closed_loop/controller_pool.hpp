/// @file
/// One MPC controller per worker thread, each over its own copy of a prototype solver: what the
/// parallel evaluation, training and decision search hand their workers.
#pragma once

#include <algorithm>
#include <cstddef>
#include <memory>
#include <vector>

#include "hlmpc/closed_loop/controller.hpp"
#include "hlmpc/core/parallel.hpp"
#include "hlmpc/mpc/solver_concept.hpp"

namespace hlmpc {

/// `workers` controllers, each with its own copy of `prototype` (a solver's workspace is not
/// shared between threads). The controllers keep their addresses for the pool's lifetime.
template <Solver S>
class ControllerPool {
 public:
  /// `workers` >= 1 copies of `prototype`, each under its own controller.
  ControllerPool(const S& prototype, int workers) {
    for (int w = 0; w < std::max(workers, 1); ++w) {
      workers_.push_back(std::make_unique<Worker>(prototype));
    }
  }

  /// The number of controllers.
  int size() const { return static_cast<int>(workers_.size()); }

  /// Calls `f(controller, i)` for every i in [0, count) on at most size() threads, each thread
  /// with its own controller (parallel_for: items in increasing order, the first exception
  /// rethrown).
  template <class F>
  void for_each(std::size_t count, F&& f) {
    const int used =
        static_cast<int>(std::min<std::size_t>(workers_.size(), std::max<std::size_t>(count, 1)));
    parallel_for(count, used, [&](int w, std::size_t i) { f(workers_[w]->controller, i); });
  }

 private:
  struct Worker {
    S solver;
    MpcController<S> controller;
    explicit Worker(const S& prototype) : solver(prototype), controller(solver) {}
  };
  std::vector<std::unique_ptr<Worker>> workers_;
};

}  // namespace hlmpc
