/// @file
/// Decision sources: what chooses the decision vector z of an episode from its observation
/// (a fixed z, the human expert of MPC-HE, a trained policy), and how a z taken at a decision
/// time becomes the MPC's tracking term.
#pragma once

#include <Eigen/Core>
#include <cmath>
#include <concepts>
#include <limits>

#include "hlmpc/models/dynamic_bicycle.hpp"
#include "hlmpc/mpc/decision_layout.hpp"
#include "hlmpc/scenario/scenario_concept.hpp"

namespace hlmpc {

/// Chooses z from the (unnormalised) observation of Eq. 8, taken at the episode's start or, when
/// the episode re-decides (EpisodeOptions::decision_period), at each decision from the current
/// scene; `Layout` says how z becomes the MPC's tracking term (AugmentedLayout or Se3Layout). A
/// source may also take the decision's episode time, `decide(o, t)` (a policy whose input
/// holds the time since the start); the runner then calls that form.
template <class D>
concept DecisionSource = requires(const D& d, const Observation& o) {
  typename D::Layout;
  { d.decide(o) } -> std::convertible_to<Eigen::VectorXd>;
};

/// A source's z for observation `o` taken at episode time `t` [s].
template <DecisionSource D>
Eigen::VectorXd decide_at(const D& source, const Observation& o, double t) {
  if constexpr (requires { source.decide(o, t); }) {
    return source.decide(o, t);
  } else {
    return source.decide(o);
  }
}

/// "Once per episode" as a decision period: the decision taken at t = 0 is held.
inline constexpr double decide_once = std::numeric_limits<double>::infinity();

/// Throws hlmpc::invalid_argument unless `period` is positive (infinite: once per episode).
inline void validate_decision_period(double period) {
  detail::require(!std::isnan(period) && period > 0, "decision_period", period,
                  "must be positive (seconds between decisions; infinite: once per episode)");
}

/// The tracking term of a z decided at episode time `t_decision`: z's tracking time counts from
/// the decision (time-to-go), `t_tra = t_decision + tau`, so that a re-decided z keeps meaning
/// "this long from now"; at t = 0 it is Eq. 4 exactly.
template <class Layout, VehicleModel M>
TrackingTerm<M> decision_tracking(const Eigen::Ref<const Eigen::VectorXd>& z,
                                  const MpcSettings<M>& settings, double t_decision) {
  TrackingTerm<M> term = Layout::template tracking<M>(z, settings);
  term.t_tra += t_decision;
  return term;
}

/// The same z in every episode.
template <class L = AugmentedLayout>
struct FixedDecision {
  using Layout = L;   ///< how z is read
  Eigen::VectorXd z;  ///< the decision vector
  /// Returns z.
  Eigen::VectorXd decide(const Observation&) const { return z; }
};

/// MPC-HE, the human expert's decision (spec §6, from the reference implementation): track
/// `x_tra = [p_x^c(0) + 6, p_y(0), 0, 10, 0.5, 0]` until `t_tra = 2 s` with the effective weight
/// `Q_tra = diag(25000, 25000, 250, 50, 50, 10)`. In our scaling `Q~_max = Q_max (.) Q_x`, so the
/// expert's `Q_max` is that weight divided entry-wise by `Q_x` (with the default
/// `Q_x = diag(100, 100, 100, 10, 1, 0.1)`: `Q_max = (250, 250, 2.5, 5, 50, 100)`).
struct HumanExpert {
  using Layout = AugmentedLayout;  ///< the 13-entry z
  /// The effective tracking weight the expert chose.
  static State<DynamicBicycle> effective_weight() {
    State<DynamicBicycle> w;
    w << 25000, 25000, 250, 50, 50, 10;
    return w;
  }
  /// Q_x of the MPC the decision is for (its entries must be positive).
  State<DynamicBicycle> state_weight = MpcSettings<DynamicBicycle>{}.state_weight;

  /// The expert's z for an observation.
  Eigen::VectorXd decide(const Observation& o) const {
    detail::require((state_weight.array() > 0).all(), "HumanExpert::state_weight min",
                    state_weight.minCoeff(), "must be positive to convert the expert's weight");
    Eigen::VectorXd z(13);
    z.head<6>() << o(4) + 6.0, o(1), 0.0, 10.0, 0.5, 0.0;
    z.segment<6>(6) = effective_weight().cwiseQuotient(state_weight);
    z(12) = 2.0;
    return z;
  }
};

}  // namespace hlmpc
