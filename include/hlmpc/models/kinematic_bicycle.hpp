/// @file
/// Kinematic bicycle model: the second model, which shows that models swap at compile time.
#pragma once

#include <array>
#include <cmath>

#include "hlmpc/core/exceptions.hpp"
#include "hlmpc/core/types.hpp"

namespace hlmpc {

/// Parameters of the kinematic bicycle.
struct KinematicBicycleParams {
  double wheelbase = 2.91;  ///< l_f + l_r [m]

  /// Throws hlmpc::invalid_argument when the wheelbase is not positive.
  void validate() const {
    detail::require(std::isfinite(wheelbase) && wheelbase > 0, "wheelbase", wheelbase,
                    "must be positive");
  }
};

/// Kinematic bicycle with state `[p_x, p_y, phi, v]` (m, m, rad, m/s) and input `[a, delta]`
/// (m/s^2, rad), rear-axle reference point, forward Euler:
/// `p+ = p + dt v (cos phi, sin phi)`, `phi+ = phi + dt v tan(delta) / L`, `v+ = v + dt a`.
///
/// @code
/// hlmpc::KinematicBicycle car;
/// hlmpc::KinematicBicycle::StateVector x(0, -2.5, 0, 5);
/// auto next = car.step(x, hlmpc::KinematicBicycle::InputVector(0.0, 0.1), 0.1);
/// @endcode
class KinematicBicycle {
 public:
  static constexpr int nx = 4;                      ///< state dimension
  static constexpr int nu = 2;                      ///< input dimension
  static constexpr int lateral_position_index = 1;  ///< p_y, bounded by the road

  using StateVector = Eigen::Matrix<double, nx, 1>;  ///< a state
  using InputVector = Eigen::Matrix<double, nu, 1>;  ///< an input

  /// A model with the given (validated) parameters.
  explicit KinematicBicycle(KinematicBicycleParams params = {}) : p_(params) { p_.validate(); }

  /// The parameters.
  const KinematicBicycleParams& params() const { return p_; }

  /// Default state weight Q_x of the MPC: the dynamic model's first four entries.
  static StateVector default_state_weight() { return StateVector(100, 100, 100, 10); }

  /// One step of length dt [s].
  template <class T>
  Eigen::Matrix<T, nx, 1> step(const Eigen::Matrix<T, nx, 1>& x, const Eigen::Matrix<T, nu, 1>& u,
                               double dt) const {
    using std::cos;
    using std::sin;
    using std::tan;
    Eigen::Matrix<T, nx, 1> next;
    next(0) = x(0) + dt * x(3) * cos(x(2));
    next(1) = x(1) + dt * x(3) * sin(x(2));
    next(2) = x(2) + dt * x(3) * tan(u(1)) / p_.wheelbase;
    next(3) = x(3) + dt * u(0);
    return next;
  }

  /// Analytic Jacobians of step().
  void jacobians(const StateVector& x, const InputVector& u, double dt,
                 Eigen::Matrix<double, nx, nx>& a, Eigen::Matrix<double, nx, nu>& b) const {
    const double c = std::cos(x(2)), s = std::sin(x(2)), t = std::tan(u(1));
    a.setIdentity();
    b.setZero();
    a(0, 2) = -dt * x(3) * s;
    a(0, 3) = dt * c;
    a(1, 2) = dt * x(3) * c;
    a(1, 3) = dt * s;
    a(2, 3) = dt * t / p_.wheelbase;
    b(2, 1) = dt * x(3) * (1.0 + t * t) / p_.wheelbase;
    b(3, 0) = dt;
  }

  /// The entries of [x; u] the Jacobians vary with: heading, speed and steering (not the
  /// position, nor the acceleration, in which x+ is affine).
  std::array<bool, nx + nu> jacobian_variables() const {
    return {false, false, true, true, false, true};
  }

 private:
  KinematicBicycleParams p_;
};

}  // namespace hlmpc
