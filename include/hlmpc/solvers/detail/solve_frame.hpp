/// @file
/// What every Riccati-based solve does around its iterations: the input checks of a given start,
/// the guard that turns an unexpected exception into a failed status, and the result assembly.
#pragma once

#include <chrono>
#include <cmath>
#include <exception>
#include <string>

#include "hlmpc/core/exceptions.hpp"
#include "hlmpc/mpc/problem.hpp"
#include "hlmpc/mpc/solve_result.hpp"

namespace hlmpc::detail {

// Runs a solve: `run` throws hlmpc::invalid_argument for bad input (passed on); any other
// exception becomes a failed status with its message, as does one from `finish`, after which the
// result's states are NaN and `has_solution` is cleared.
template <class M, class Run, class Finish>
void guarded_solve(SolveResult<M>& result, std::chrono::steady_clock::time_point t0,
                   bool& has_solution, Run&& run, Finish&& finish) {
  const auto failed = [&](const std::exception& e) {
    result.status = Status::failed;
    result.message = std::string("exception during the solve: ") + e.what();
  };
  try {
    run();
  } catch (const invalid_argument&) {
    throw;
  } catch (const std::exception& e) {
    failed(e);
  }
  try {
    finish();
  } catch (const std::exception& e) {
    failed(e);
    result.x.setConstant(NAN);
    has_solution = false;
    result.solve_time =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  }
}

// Points `slot` at a value for one scope, then back at nothing (also when the scope throws).
template <class T>
class ScopedPointer {
 public:
  ScopedPointer(const T*& slot, const T& value) : slot_(slot) { slot_ = &value; }
  ScopedPointer(const ScopedPointer&) = delete;
  ScopedPointer& operator=(const ScopedPointer&) = delete;
  ~ScopedPointer() { slot_ = nullptr; }

 private:
  const T*& slot_;
};

// Throws hlmpc::invalid_argument unless `u` is a finite nu x horizon input trajectory.
template <class M>
void require_initial_inputs(const InputTrajectory<M>& u, int horizon) {
  if (u.rows() != M::nu || u.cols() != horizon) {
    throw invalid_argument("initial inputs: " + std::to_string(u.rows()) + " x " +
                           std::to_string(u.cols()) + ", expected " + std::to_string(M::nu) +
                           " x " + std::to_string(horizon));
  }
  for (Eigen::Index k = 0; k < u.cols(); ++k) {
    for (Eigen::Index i = 0; i < u.rows(); ++i) {
      if (!std::isfinite(u(i, k))) {
        throw invalid_argument("initial inputs: u(" + std::to_string(i) + ", " + std::to_string(k) +
                               ") = " + std::to_string(u(i, k)) + " is not finite");
      }
    }
  }
}

// Fills `result` from the stages' inputs: their rollout from x_0 (NaN if the inputs are not
// finite), cost, road violation, residual (NaN for a failed solve) and solve time. Returns whether
// it holds a solution that may warm-start the next solve.
template <class M, class Stages>
bool finish_result(const MpcProblem<M>& problem, const MpcInstance<M>& in, const Stages& stages,
                   double kkt, std::chrono::steady_clock::time_point t0, SolveResult<M>& result) {
  const int n = problem.horizon();
  for (int k = 0; k < n; ++k) result.u.col(k) = stages[k].u;
  if (result.u.allFinite()) {
    problem.rollout(in.x0, result.u, result.x);
  } else {
    result.x.setConstant(NAN);
  }
  result.cost = problem.cost(in, result.x, result.u);
  result.constraint_violation = problem.max_road_violation(result.x);
  result.kkt_residual = result.status == Status::failed ? NAN : kkt;
  if (result.status != Status::failed && !result.x.allFinite()) {
    result.status = Status::failed;
    result.message = "the rollout of the solution is not finite";
  }
  result.solve_time = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return result.status != Status::failed;
}

// What a Riccati-based solver keeps of its current solve besides its stages (the result it
// returns, the instance and the given start it works on, its residual, whether its solution may
// warm-start the next solve), and the solve around the solver's own start and iterations: one
// piece for both solvers.
template <class M>
struct SolveRecord {
  explicit SolveRecord(int horizon) {
    result.x.resize(M::nx, horizon + 1);
    result.u.resize(M::nu, horizon);
  }

  SolveResult<M> result;
  const MpcInstance<M>* instance = nullptr;
  const InputTrajectory<M>* initial_inputs = nullptr;  // of a cold solve, when given
  double kkt = NAN;
  bool has_solution = false;

  // Solves `in`: `iterate(t0)` runs the solver's start and iterations on `stages`, whose inputs
  // then become the result (guarded_solve, finish_result).
  template <class Stages, class Iterate>
  const SolveResult<M>& run(const MpcProblem<M>& problem, const MpcInstance<M>& in,
                            const Stages& stages, Iterate&& iterate) {
    problem.validate(in);
    const auto t0 = std::chrono::steady_clock::now();
    instance = &in;
    result.message.clear();
    guarded_solve(
        result, t0, has_solution, [&] { iterate(t0); },
        [&] { has_solution = finish_result(problem, in, stages, kkt, t0, result); });
    return result;
  }

  // A cold solve from the inputs `u` (checked against the horizon): `solve_cold()`, with `u` as
  // initial_inputs for its duration.
  template <class SolveCold>
  const SolveResult<M>& from_inputs(const InputTrajectory<M>& u, int horizon,
                                    SolveCold&& solve_cold) {
    require_initial_inputs<M>(u, horizon);
    const ScopedPointer<InputTrajectory<M>> start(initial_inputs, u);
    return solve_cold();
  }
};

}  // namespace hlmpc::detail
