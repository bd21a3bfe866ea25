/// @file
/// Ge et al.'s numerically stable dynamic bicycle model (IV 2021), the paper's Eq. 1.
#pragma once

#include <array>
#include <bit>
#include <cmath>
#include <cstdint>
#include <string>
#include <utility>

#include "hlmpc/core/exceptions.hpp"
#include "hlmpc/core/types.hpp"

namespace hlmpc {

/// Physical parameters of the dynamic bicycle (Ge et al.; the reference implementation).
/// Cornering stiffnesses are negative by convention, which keeps both denominators of the stable
/// discrete step positive for `v_x >= 0`.
struct DynamicBicycleParams {
  double mass = 1412.0;         ///< m, vehicle mass [kg]
  double yaw_inertia = 1536.7;  ///< I_z, yaw moment of inertia [kg m^2]
  double lf = 1.06;             ///< l_f, centre of mass to front axle [m]
  double lr = 1.85;             ///< l_r, centre of mass to rear axle [m]
  double kf = -128916.0;        ///< k_f, front cornering stiffness [N/rad], negative
  double kr = -85944.0;         ///< k_r, rear cornering stiffness [N/rad], negative
  int rk4_substeps = 4;         ///< RK4 sub-steps per step, used by Integrator::rk4 only

  /// Throws hlmpc::invalid_argument naming the first bad field.
  void validate() const {
    detail::require(std::isfinite(mass) && mass > 0, "mass", mass, "must be positive");
    detail::require(std::isfinite(yaw_inertia) && yaw_inertia > 0, "yaw_inertia", yaw_inertia,
                    "must be positive");
    detail::require(std::isfinite(lf) && lf > 0, "lf", lf, "must be positive");
    detail::require(std::isfinite(lr) && lr > 0, "lr", lr, "must be positive");
    detail::require(std::isfinite(kf) && kf < 0, "kf", kf, "must be negative (sign convention)");
    detail::require(std::isfinite(kr) && kr < 0, "kr", kr, "must be negative (sign convention)");
    detail::require(rk4_substeps >= 1, "rk4_substeps", rk4_substeps, "must be at least 1");
  }
};

/// Dynamic bicycle with state `[p_x, p_y, phi, v_x, v_y, omega]` (m, m, rad, m/s, m/s, rad/s) and
/// input `[a, delta]` (m/s^2, rad; positive delta turns left, towards +y).
///
/// The default step is Ge et al.'s discrete model: forward Euler for the first four rows and the
/// backward-Euler-inspired lateral rows, including the `m v_x v_y` term that the paper's printed
/// `v_y` row lacks. It has no low-speed singularity for `v_x >= 0`. `Integrator::rk4` integrates
/// the equivalent continuous rate form with RK4 as the reference implementation does; that form
/// divides by `v_x` and needs `v_x > 0`.
///
/// @code
/// hlmpc::DynamicBicycle car;                      // defaults of the paper
/// hlmpc::DynamicBicycle::StateVector x;
/// x << 0, -2.5, 0, 5, 0, 0;
/// auto next = car.step(x, hlmpc::DynamicBicycle::InputVector(1.0, 0.05), 0.1);
/// @endcode
class DynamicBicycle {
 public:
  static constexpr int nx = 6;                      ///< state dimension
  static constexpr int nu = 2;                      ///< input dimension
  static constexpr int lateral_position_index = 1;  ///< p_y, bounded by the road

  /// How one step is integrated.
  enum class Integrator {
    stable_discrete,  ///< Ge et al.'s discrete model (default)
    rk4               ///< RK4 on the continuous rate form, `rk4_substeps` sub-steps
  };

  using StateVector = Eigen::Matrix<double, nx, 1>;  ///< a state
  using InputVector = Eigen::Matrix<double, nu, 1>;  ///< an input

  /// A model with the given parameters (validated) and integrator.
  explicit DynamicBicycle(DynamicBicycleParams params = {},
                          Integrator integrator = Integrator::stable_discrete)
      : p_(params), integrator_(integrator) {
    p_.validate();
  }

  /// The parameters.
  const DynamicBicycleParams& params() const { return p_; }
  /// The integrator.
  Integrator integrator() const { return integrator_; }

  /// Default state weight Q_x of the MPC (spec §2).
  static StateVector default_state_weight() {
    return (StateVector() << 100, 100, 100, 10, 1, 0.1).finished();
  }

  /// One step of length dt [s].
  template <class T>
  Eigen::Matrix<T, nx, 1> step(const Eigen::Matrix<T, nx, 1>& x, const Eigen::Matrix<T, nu, 1>& u,
                               double dt) const {
    if (integrator_ == Integrator::rk4) return rk4_step(x, u, dt);
    return stable_step(x, u, dt, p_.kf, p_.kr);
  }

  /// Ge et al.'s discrete step with the cornering stiffnesses `kf`, `kr` [N/rad, negative] in
  /// place of the parameters' (the same arithmetic as step() when they are the parameters'): a
  /// plant whose tyres saturate steps with their secant stiffnesses (plant/tyres.hpp).
  template <class T>
  Eigen::Matrix<T, nx, 1> stable_step(const Eigen::Matrix<T, nx, 1>& x,
                                      const Eigen::Matrix<T, nu, 1>& u, double dt, double kf,
                                      double kr) const {
    using std::cos;
    using std::sin;
    const T& phi = x(2);
    const T& vx = x(3);
    const T& vy = x(4);
    const T& omega = x(5);
    const T& a = u(0);
    const T& delta = u(1);
    const double lk = p_.lf * kf - p_.lr * kr;
    const double lq = p_.lf * p_.lf * kf + p_.lr * p_.lr * kr;
    Eigen::Matrix<T, nx, 1> next;
    next(0) = x(0) + (vx * cos(phi) - vy * sin(phi)) * dt;
    next(1) = x(1) + (vx * sin(phi) + vy * cos(phi)) * dt;
    next(2) = phi + omega * dt;
    next(3) = vx + a * dt;
    next(4) = (p_.mass * vx * vy + dt * lk * omega - dt * kf * delta * vx -
               dt * p_.mass * vx * vx * omega) /
              (p_.mass * vx - dt * (kf + kr));
    next(5) = (p_.yaw_inertia * vx * omega + dt * lk * vy - dt * p_.lf * kf * delta * vx) /
              (p_.yaw_inertia * vx - dt * lq);
    return next;
  }

  /// Analytic Jacobians of step(): A = d x+ / d x, B = d x+ / d u.
  void jacobians(const StateVector& x, const InputVector& u, double dt,
                 Eigen::Matrix<double, nx, nx>& a, Eigen::Matrix<double, nx, nu>& b) const {
    if (integrator_ == Integrator::rk4) {
      rk4_jacobians(x, u, dt, a, b);
      return;
    }
    const double phi = x(2), vx = x(3), vy = x(4), omega = x(5), delta = u(1);
    const auto [c, s] = heading_cos_sin(phi);
    const double m = p_.mass, iz = p_.yaw_inertia, kf = p_.kf, kr = p_.kr, lf = p_.lf;
    const double lk = p_.lf * kf - p_.lr * kr;
    const double lq = p_.lf * p_.lf * kf + p_.lr * p_.lr * kr;
    a.setIdentity();
    b.setZero();
    a(0, 2) = (-vx * s - vy * c) * dt;
    a(0, 3) = c * dt;
    a(0, 4) = -s * dt;
    a(1, 2) = (vx * c - vy * s) * dt;
    a(1, 3) = s * dt;
    a(1, 4) = c * dt;
    a(2, 5) = dt;
    b(3, 0) = dt;

    const double d1 = m * vx - dt * (kf + kr);
    const double n1 =
        m * vx * vy + dt * lk * omega - dt * kf * delta * vx - dt * m * vx * vx * omega;
    a(4, 3) = (m * vy - dt * kf * delta - 2.0 * dt * m * vx * omega) / d1 - n1 * m / (d1 * d1);
    a(4, 4) = m * vx / d1;
    a(4, 5) = (dt * lk - dt * m * vx * vx) / d1;
    b(4, 1) = -dt * kf * vx / d1;

    const double d2 = iz * vx - dt * lq;
    const double n2 = iz * vx * omega + dt * lk * vy - dt * lf * kf * delta * vx;
    a(5, 3) = (iz * omega - dt * lf * kf * delta) / d2 - n2 * iz / (d2 * d2);
    a(5, 4) = dt * lk / d2;
    a(5, 5) = iz * vx / d2;
    b(5, 1) = -dt * lf * kf * vx / d2;
  }

  /// The entries of [x; u] the Jacobians vary with: not the position (the dynamics are the same
  /// everywhere on the plane), and, with the stable discrete step, not the acceleration (x+ is
  /// affine in it; RK4's inner stages move v_x by it).
  std::array<bool, nx + nu> jacobian_variables() const {
    return {false, false, true, true, true, true, integrator_ == Integrator::rk4, true};
  }

  /// Continuous rate form dx/dt of the dynamic bicycle (divides by v_x).
  template <class T>
  Eigen::Matrix<T, nx, 1> rates(const Eigen::Matrix<T, nx, 1>& x,
                                const Eigen::Matrix<T, nu, 1>& u) const {
    using std::cos;
    using std::sin;
    const T& phi = x(2);
    const T& vx = x(3);
    const T& vy = x(4);
    const T& omega = x(5);
    const double lk = p_.lf * p_.kf - p_.lr * p_.kr;
    const double lq = p_.lf * p_.lf * p_.kf + p_.lr * p_.lr * p_.kr;
    Eigen::Matrix<T, nx, 1> r;
    r(0) = vx * cos(phi) - vy * sin(phi);
    r(1) = vx * sin(phi) + vy * cos(phi);
    r(2) = omega;
    r(3) = u(0);
    r(4) =
        ((p_.kf + p_.kr) * vy + lk * omega) / (p_.mass * vx) - p_.kf * u(1) / p_.mass - vx * omega;
    r(5) = (lk * vy + lq * omega) / (p_.yaw_inertia * vx) - p_.lf * p_.kf * u(1) / p_.yaw_inertia;
    return r;
  }

  /// Jacobians of rates() with respect to state (fx) and input (fu).
  void rate_jacobians(const StateVector& x, const InputVector&, Eigen::Matrix<double, nx, nx>& fx,
                      Eigen::Matrix<double, nx, nu>& fu) const {
    const double phi = x(2), vx = x(3), vy = x(4), omega = x(5);
    const double c = std::cos(phi), s = std::sin(phi);
    const double m = p_.mass, iz = p_.yaw_inertia;
    const double lk = p_.lf * p_.kf - p_.lr * p_.kr;
    const double lq = p_.lf * p_.lf * p_.kf + p_.lr * p_.lr * p_.kr;
    const double ks = p_.kf + p_.kr;
    fx.setZero();
    fu.setZero();
    fx(0, 2) = -vx * s - vy * c;
    fx(0, 3) = c;
    fx(0, 4) = -s;
    fx(1, 2) = vx * c - vy * s;
    fx(1, 3) = s;
    fx(1, 4) = c;
    fx(2, 5) = 1.0;
    fu(3, 0) = 1.0;
    fx(4, 3) = -(ks * vy + lk * omega) / (m * vx * vx) - omega;
    fx(4, 4) = ks / (m * vx);
    fx(4, 5) = lk / (m * vx) - vx;
    fu(4, 1) = -p_.kf / m;
    fx(5, 3) = -(lk * vy + lq * omega) / (iz * vx * vx);
    fx(5, 4) = lk / (iz * vx);
    fx(5, 5) = lq / (iz * vx);
    fu(5, 1) = -p_.lf * p_.kf / iz;
  }

 private:
  // The exact Hessian's finite differences (weighted_dynamics_curvature) ask for the Jacobians at
  // one heading four times in a row (v_x, v_y, omega and delta perturbed): the last heading's
  // cosine and sine are kept, per thread, and reused for the same heading to the bit.
  static std::pair<double, double> heading_cos_sin(double phi) {
    thread_local std::uint64_t last = std::bit_cast<std::uint64_t>(0.0);
    thread_local std::pair<double, double> cos_sin{1.0, 0.0};
    const auto bits = std::bit_cast<std::uint64_t>(phi);
    if (bits != last) {
      cos_sin = {std::cos(phi), std::sin(phi)};
      last = bits;
    }
    return cos_sin;
  }

  template <class T>
  Eigen::Matrix<T, nx, 1> rk4_step(Eigen::Matrix<T, nx, 1> x, const Eigen::Matrix<T, nu, 1>& u,
                                   double dt) const {
    const double h = dt / p_.rk4_substeps;
    for (int i = 0; i < p_.rk4_substeps; ++i) {
      const Eigen::Matrix<T, nx, 1> k1 = rates(x, u);
      const Eigen::Matrix<T, nx, 1> k2 = rates<T>(x + (0.5 * h) * k1, u);
      const Eigen::Matrix<T, nx, 1> k3 = rates<T>(x + (0.5 * h) * k2, u);
      const Eigen::Matrix<T, nx, 1> k4 = rates<T>(x + h * k3, u);
      x += (h / 6.0) * (k1 + 2.0 * k2 + 2.0 * k3 + k4);
    }
    return x;
  }

  void rk4_jacobians(StateVector x, const InputVector& u, double dt,
                     Eigen::Matrix<double, nx, nx>& a, Eigen::Matrix<double, nx, nu>& b) const {
    using Jx = Eigen::Matrix<double, nx, nx>;
    using Ju = Eigen::Matrix<double, nx, nu>;
    const double h = dt / p_.rk4_substeps;
    a.setIdentity();
    b.setZero();
    Jx fx;
    Ju fu;
    for (int i = 0; i < p_.rk4_substeps; ++i) {
      // Sensitivities of each stage rate with respect to the sub-step's start state and input.
      const StateVector k1 = rates(x, u);
      rate_jacobians(x, u, fx, fu);
      const Jx k1x = fx;
      const Ju k1u = fu;
      const StateVector x2 = x + (0.5 * h) * k1;
      const StateVector k2 = rates(x2, u);
      rate_jacobians(x2, u, fx, fu);
      const Jx k2x = fx * (Jx::Identity() + (0.5 * h) * k1x);
      const Ju k2u = fx * ((0.5 * h) * k1u) + fu;
      const StateVector x3 = x + (0.5 * h) * k2;
      const StateVector k3 = rates(x3, u);
      rate_jacobians(x3, u, fx, fu);
      const Jx k3x = fx * (Jx::Identity() + (0.5 * h) * k2x);
      const Ju k3u = fx * ((0.5 * h) * k2u) + fu;
      const StateVector x4 = x + h * k3;
      const StateVector k4 = rates(x4, u);
      rate_jacobians(x4, u, fx, fu);
      const Jx k4x = fx * (Jx::Identity() + h * k3x);
      const Ju k4u = fx * (h * k3u) + fu;
      const Jx sub_a = Jx::Identity() + (h / 6.0) * (k1x + 2.0 * k2x + 2.0 * k3x + k4x);
      const Ju sub_b = (h / 6.0) * (k1u + 2.0 * k2u + 2.0 * k3u + k4u);
      b = sub_a * b + sub_b;
      a = sub_a * a;
      x += (h / 6.0) * (k1 + 2.0 * k2 + 2.0 * k3 + k4);
    }
  }

  DynamicBicycleParams p_;
  Integrator integrator_;
};

}  // namespace hlmpc
