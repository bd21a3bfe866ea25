/// @file
/// The nonlinear MPC problem of Eq. 2-6: model, settings, cost and road-bound evaluation.
#pragma once

#include <algorithm>
#include <cmath>

#include "hlmpc/core/concepts.hpp"
#include "hlmpc/mpc/settings.hpp"
#include "hlmpc/mpc/tracking.hpp"

namespace hlmpc {

/// The MPC problem for model M (Eq. 2):
///
///     J = sum_{k=0}^{N-1} [ |x_k - x_g|^2_{Q_x} + |u_k|^2_{Q_u} + |u_k - u_{k-1}|^2_{Q_du}
///                           + |x_k - x_tra|^2_{Q_tra(k)} ]  +  |x_N - x_g|^2_{Q_x}
///
/// subject to the model's dynamics, the input bounds, and the road bounds on the lateral position
/// for k = 1..N, softened by an exact L1 penalty (`road_penalty` per metre per stage) so that an
/// initial state outside the road stays solvable. Immutable once built; cheap to copy.
///
/// @code
/// hlmpc::MpcProblem<hlmpc::DynamicBicycle> problem(hlmpc::DynamicBicycle{}, {});
/// hlmpc::StructuredSolver<hlmpc::DynamicBicycle> solver(problem);
/// const auto& result = solver.solve(instance);
/// @endcode
template <VehicleModel M>
class MpcProblem {
 public:
  using Model = M;  ///< the vehicle model

  /// A problem with the given model and (validated) settings.
  explicit MpcProblem(M model = M{}, MpcSettings<M> settings = {})
      : model_(std::move(model)), settings_(std::move(settings)) {
    settings_.validate();
  }

  /// The vehicle model.
  const M& model() const { return model_; }
  /// The settings.
  const MpcSettings<M>& settings() const { return settings_; }
  /// Horizon N.
  int horizon() const { return settings_.horizon; }

  /// Throws hlmpc::invalid_argument when the instance has a bad entry (MpcInstance::validate) or
  /// its u_prev leaves no feasible first input (MpcSettings::require_reachable).
  void validate(const MpcInstance<M>& in) const {
    in.validate();
    settings_.require_reachable(in.u_prev);
  }

  /// Largest violation of the input-rate bounds by inputs u (nu x N) after `u_prev` [input unit/s]
  /// (0 when none is violated).
  template <class U>
  double max_rate_violation(const U& u, const Input<M>& u_prev) const {
    double v = 0.0;
    for (int k = 0; k < settings_.horizon; ++k) {
      const Input<M> rate =
          (Input<M>(u.col(k)) - (k == 0 ? u_prev : Input<M>(u.col(k - 1)))) / settings_.dt;
      v = std::max({v, (rate - settings_.input_rate_upper).maxCoeff(),
                    (settings_.input_rate_lower - rate).maxCoeff()});
    }
    return v;
  }

  /// Diagonal of the tracking weight at stage k of an instance (zero at the terminal stage N).
  State<M> tracking_weight(const MpcInstance<M>& in, int k) const {
    if (k >= settings_.horizon) return State<M>::Zero();
    return in.tracking.weight_at(in.t + k * settings_.dt);
  }

  /// Road-bound violation of a lateral position [m] (0 inside the road).
  double road_violation(double lateral) const {
    return std::max({0.0, lateral - settings_.lateral_max, settings_.lateral_min - lateral});
  }

  /// Stage cost of state x_k (with tracking weight) at stage k < N, without the input terms.
  double state_cost(const MpcInstance<M>& in, int k, const State<M>& x) const {
    const State<M> dg = x - in.goal_at(k, settings_.dt);
    double c = dg.dot(settings_.state_weight.cwiseProduct(dg));
    if (k < settings_.horizon) {
      const State<M> dt = x - in.tracking.reference;
      c += dt.dot(tracking_weight(in, k).cwiseProduct(dt));
    }
    return c;
  }

  /// Input cost of u_k given the previous input.
  double input_cost(const Input<M>& u, const Input<M>& u_before) const {
    const Input<M> du = u - u_before;
    return u.dot(settings_.input_weight.cwiseProduct(u)) +
           du.dot(settings_.input_rate_weight.cwiseProduct(du));
  }

  /// Cost J of Eq. 2 of trajectories (x: nx x (N+1), u: nu x N), including the constant k = 0
  /// state term, plus the road-bound penalty where a bound is violated (stages 1..N).
  template <class X, class U>
  double cost(const MpcInstance<M>& in, const X& x, const U& u) const {
    double j = 0.0;
    for (int k = 0; k < settings_.horizon; ++k) {
      j += state_cost(in, k, x.col(k));
      j += input_cost(u.col(k), k == 0 ? in.u_prev : Input<M>(u.col(k - 1)));
    }
    j += state_cost(in, settings_.horizon, x.col(settings_.horizon));
    for (int k = 1; k <= settings_.horizon; ++k) {
      j += settings_.road_penalty * road_violation(x(M::lateral_position_index, k));
    }
    return j;
  }

  /// Largest road-bound violation over stages 1..N [m].
  template <class X>
  double max_road_violation(const X& x) const {
    double v = 0.0;
    for (int k = 1; k <= settings_.horizon; ++k) {
      v = std::max(v, road_violation(x(M::lateral_position_index, k)));
    }
    return v;
  }

  /// Rolls out inputs u from x0 into x (column 0 is x0).
  template <class X, class U>
  void rollout(const State<M>& x0, const U& u, X& x) const {
    x.col(0) = x0;
    for (int k = 0; k < settings_.horizon; ++k) {
      x.col(k + 1) = model_.step(State<M>(x.col(k)), Input<M>(u.col(k)), settings_.dt);
    }
  }

 private:
  M model_;
  MpcSettings<M> settings_;
};

}  // namespace hlmpc
