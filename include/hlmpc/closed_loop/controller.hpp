/// @file
/// A receding-horizon controller around any Solver, with a safe fallback when a solve fails.
#pragma once

#include <algorithm>
#include <cmath>
#include <exception>
#include <string>

#include "hlmpc/core/status.hpp"
#include "hlmpc/mpc/solver_concept.hpp"

namespace hlmpc {

/// Where an applied input came from.
enum class InputSource {
  mpc,           ///< the first input of this step's (usable) solution
  shifted_plan,  ///< the next input of the last usable plan, because this solve was not usable
  brake          ///< no plan left: brake to standstill, steering the heading back to zero
};

/// Name of an input source ("mpc", "shifted_plan", "brake").
constexpr std::string_view to_string(InputSource s) {
  switch (s) {
    case InputSource::mpc:
      return "mpc";
    case InputSource::shifted_plan:
      return "shifted_plan";
    case InputSource::brake:
      return "brake";
  }
  return "unknown";
}

/// What the controller applied at one step and why.
template <class M>
struct ControlStep {
  Input<M> u = Input<M>::Zero();            ///< applied input: finite and within the bounds
  InputSource source = InputSource::brake;  ///< where it came from
  Status status = Status::failed;           ///< the solver's status at this step
  int iterations = 0;                       ///< solver iterations
  double solve_time = 0.0;                  ///< [s]
  std::string message;                      ///< the solver's message, or the exception caught
};

/// Solves the MPC once per call (warm-started from the shifted previous solution) and returns an
/// input that is always finite and within the input bounds. When a solve is not usable (failed,
/// non-finite, or threw), it applies the next input of the last usable plan (its deceleration
/// limited so that the speed stops at zero); when that plan is used up, it brakes to a standstill
/// (never reversing) and steers the heading back towards zero.
///
/// The fallback assumes the pose convention of the closed-loop runner: state 2 is the heading and
/// state 3 the longitudinal speed; input 0 is the acceleration and input 1 the steering angle.
template <Solver S>
class MpcController {
 public:
  using Model = typename S::Model;  ///< the vehicle model
  static_assert(Model::nx >= 4 && Model::nu == 2,
                "MpcController's fallback needs states (p_x, p_y, phi, v, ...) and inputs "
                "(a, delta)");

  /// A controller driving `solver` (kept by reference; it must outlive the controller).
  explicit MpcController(S& solver) : solver_(solver) {
    plan_.resize(Model::nu, solver.problem().horizon());
    plan_states_.resize(Model::nx, solver.problem().horizon() + 1);
  }

  /// Starts a new episode: forgets the plan and the solver's warm start.
  void reset() {
    solver_.reset();
    plan_left_ = 0;
    plan_next_ = 0;
    warm_ = false;
  }

  /// The solver.
  S& solver() { return solver_; }
  /// The solver's problem.
  const MpcProblem<Model>& problem() const { return solver_.problem(); }
  /// The planned states of the last usable solution (x_0..x_N).
  const StateTrajectory<Model>& planned_states() const { return plan_states_; }

  /// One control step for `instance` (its `u_prev` should be the previously applied input).
  ControlStep<Model> control(const MpcInstance<Model>& instance) {
    ControlStep<Model> step;
    const SolveResult<Model>* r = nullptr;
    try {
      r = &solver_.solve(instance, warm_ ? WarmStart::shifted : WarmStart::cold);
      step.status = r->status;
      step.iterations = r->iterations;
      step.solve_time = r->solve_time;
      step.message = r->message;
    } catch (const std::exception& e) {
      step.status = Status::failed;
      step.message = std::string("solver threw: ") + e.what();
      solver_.reset();
    }
    const auto& set = solver_.problem().settings();
    if (r != nullptr && r->usable() && r->u.cols() == plan_.cols()) {
      plan_ = r->u;  // same sizes every step: no allocation
      plan_states_ = r->x;
      plan_next_ = 1;
      plan_left_ = static_cast<int>(plan_.cols()) - 1;
      warm_ = true;
      step.u = clamp(r->u.col(0), set, instance.u_prev);
      step.source = InputSource::mpc;
      return step;
    }
    warm_ = false;
    if (plan_left_ > 0) {
      step.u = plan_.col(plan_next_);
      // An open-loop plan may brake through zero speed; the fallback stops instead.
      const double v = std::isfinite(instance.x0(3)) ? std::max(instance.x0(3), 0.0) : 0.0;
      step.u(0) = std::max(step.u(0), std::min(-v / set.dt, 0.0));
      step.u = clamp(step.u, set, instance.u_prev);
      ++plan_next_;
      --plan_left_;
      step.source = InputSource::shifted_plan;
      return step;
    }
    step.u = clamp(brake(instance.x0, set), set, instance.u_prev);
    step.source = InputSource::brake;
    return step;
  }

 private:
  // Into the input bounds and, where the rates are bounded, into what the actuators reach from
  // the previous input: a fallback brakes or steers no faster than the MPC would.
  static Input<Model> clamp(const Input<Model>& u, const MpcSettings<Model>& set,
                            const Input<Model>& u_prev) {
    if (!set.has_input_rate_bounds() || !u_prev.allFinite()) {
      return u.cwiseMax(set.input_lower).cwiseMin(set.input_upper);
    }
    return set.project_input(u, u_prev);
  }
  Input<Model> brake(const State<Model>& x, const MpcSettings<Model>& set) const {
    Input<Model> u;
    const double v = std::isfinite(x(3)) ? std::max(x(3), 0.0) : 0.0;
    const double phi = std::isfinite(x(2)) ? x(2) : 0.0;
    u(0) = std::clamp(-v / set.dt, set.input_lower(0), std::max(set.input_lower(0), 0.0));
    u(1) = std::clamp(-phi, set.input_lower(1), set.input_upper(1));
    return u;
  }

  S& solver_;
  InputTrajectory<Model> plan_;
  StateTrajectory<Model> plan_states_;
  int plan_next_ = 0, plan_left_ = 0;
  bool warm_ = false;
};

}  // namespace hlmpc
