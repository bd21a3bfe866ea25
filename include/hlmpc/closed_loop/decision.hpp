/// @file
/// Decision sources: what chooses the decision vector z of an episode from its observation
/// (a fixed z, the human expert of MPC-HE, a trained policy).
#pragma once

#include <Eigen/Core>
#include <concepts>

#include "hlmpc/models/dynamic_bicycle.hpp"
#include "hlmpc/mpc/decision_layout.hpp"
#include "hlmpc/scenario/scenario_concept.hpp"

namespace hlmpc {

/// Chooses z once per episode from the (unnormalised) observation of Eq. 8; `Layout` says how z
/// becomes the MPC's tracking term (AugmentedLayout or Se3Layout).
template <class D>
concept DecisionSource = requires(const D& d, const Observation& o) {
  typename D::Layout;
  { d.decide(o) } -> std::convertible_to<Eigen::VectorXd>;
};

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
