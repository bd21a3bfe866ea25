/// @file
/// Decision-vector layouts: how a policy's output z parameterises the MPC's tracking term.
#pragma once

#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <string>
#include <string_view>

#include "hlmpc/core/exceptions.hpp"
#include "hlmpc/core/name_table.hpp"
#include "hlmpc/mpc/settings.hpp"
#include "hlmpc/mpc/tracking.hpp"

namespace hlmpc {

/// Which decision vector a policy outputs.
enum class LayoutKind {
  augmented,  ///< the 13-entry z of Eq. 7 (AugmentedLayout)
  se3         ///< the 4-entry (p_x, p_y, phi, t_tra) of the SE(3) baseline (Se3Layout)
};

/// The layouts' names: "augmented" and "se3".
constexpr NameTable<LayoutKind, 2> name_table(std::type_identity<LayoutKind>) {
  return {{{{LayoutKind::augmented, "augmented"}, {LayoutKind::se3, "se3"}}}};
}

/// The name of a layout: "augmented" or "se3".
constexpr std::string_view to_string(LayoutKind k) {
  return name_of(k);
}

/// Size of z for a layout kind (13 or 4).
constexpr int decision_size(LayoutKind k) {
  return k == LayoutKind::augmented ? 13 : 4;
}

/// The augmented decision vector of Eq. 7: `z = [x_tra (nx), Q_max (nx), t_tra]`, world frame,
/// absolute time. `Q~_max = max(Q_max, 0) (.) Q_x` (Hadamard product, Sec. III-B): negative entries
/// are clamped to 0 inside the MPC; the shaping reward R_DV penalises them.
struct AugmentedLayout {
  /// Number of entries for model M (13 for the dynamic bicycle).
  template <VehicleModel M>
  static constexpr int size() {
    return 2 * M::nx + 1;
  }

  /// The tracking term that z encodes; throws hlmpc::invalid_argument on a wrong size or a
  /// non-finite entry.
  template <VehicleModel M>
  static TrackingTerm<M> tracking(const Eigen::Ref<const Eigen::VectorXd>& z,
                                  const MpcSettings<M>& settings) {
    detail::require(
        z.size() == size<M>(), "z.size()", z.size(),
        ("the augmented layout needs " + std::to_string(size<M>()) + " entries").c_str());
    detail::require_finite_entries(z, "z");
    TrackingTerm<M> term;
    term.reference = z.head<M::nx>();
    term.weight_max = z.segment<M::nx>(M::nx).cwiseMax(0.0).cwiseProduct(settings.state_weight);
    term.t_tra = z(2 * M::nx);
    term.gamma = settings.gamma;
    return term;
  }
};

/// The SE(3)-only baseline (MPC-SE3-CRL): `z = (p_x, p_y, phi, t_tra)`, fixed
/// `Q_tra = diag(100, 100, 10)` on `(p_x, p_y, phi)`, zero on the other states, `gamma = 10`.
/// Needs a model whose first three states are `p_x, p_y, phi`.
struct Se3Layout {
  static constexpr double position_weight = 100.0;  ///< Q_tra on p_x and p_y
  static constexpr double heading_weight = 10.0;    ///< Q_tra on phi
  static constexpr double gamma = 10.0;             ///< decay rate [1/s^2]

  /// Number of entries (4).
  template <VehicleModel M>
  static constexpr int size() {
    return 4;
  }

  /// The tracking term that z encodes; throws hlmpc::invalid_argument on a wrong size or a
  /// non-finite entry.
  template <VehicleModel M>
  requires(M::nx >= 3) static TrackingTerm<M> tracking(const Eigen::Ref<const Eigen::VectorXd>& z,
                                                       const MpcSettings<M>&) {
    detail::require(z.size() == 4, "z.size()", z.size(), "the SE3 layout needs 4 entries");
    detail::require_finite_entries(z, "z");
    TrackingTerm<M> term;
    term.reference.template head<3>() = z.head<3>();
    term.weight_max(0) = position_weight;
    term.weight_max(1) = position_weight;
    term.weight_max(2) = heading_weight;
    term.t_tra = z(3);
    term.gamma = gamma;
    return term;
  }
};

}  // namespace hlmpc
