#include <doctest/doctest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <random>
#include <utility>

#include "hlmpc/hlmpc.hpp"
#include "hlmpc/testing/check_model.hpp"
#include "programs/solvers.hpp"  // the programs library's solvers, compiled once

namespace {

template <class M>
struct RandomPoint {
  hlmpc::State<M> x;
  hlmpc::Input<M> u;
};

// States inside each model's domain: any heading, moderate lateral motion, speeds from min_speed
// to 30 m/s.
template <class M>
RandomPoint<M> random_point(std::mt19937_64& rng, double min_speed) {
  std::uniform_real_distribution<double> pos(-100, 100), heading(-3.1, 3.1), speed(min_speed, 30),
      lateral(-2, 2), yaw_rate(-1, 1), accel(-6, 3), steer(-0.6, 0.6);
  RandomPoint<M> p;
  p.x(0) = pos(rng);
  p.x(1) = pos(rng);
  p.x(2) = heading(rng);
  p.x(3) = speed(rng);
  if constexpr (M::nx == 6) {
    p.x(4) = lateral(rng);
    p.x(5) = yaw_rate(rng);
  }
  p.u << accel(rng), steer(rng);
  return p;
}

hlmpc::DynamicBicycle rk4_bicycle() {
  return hlmpc::DynamicBicycle({}, hlmpc::DynamicBicycle::Integrator::rk4);
}

// The RK4 rate form is explicit: below about 3 m/s its stiff lateral modes (rate (k_f + k_r) / (m
// v_x)) leave RK4's stability region at dt = 0.1 s, 4 sub-steps. That is its domain.
struct DynamicRk4 : hlmpc::DynamicBicycle {
  DynamicRk4() : hlmpc::DynamicBicycle({}, Integrator::rk4) {}
  static constexpr double min_speed = 3.0;
};

template <class M>
constexpr double min_speed() {
  if constexpr (requires { M::min_speed; }) return M::min_speed;
  return 0.5;
}

}  // namespace

TEST_CASE_TEMPLATE("conformance: analytic Jacobians, finite outputs", M, hlmpc::DynamicBicycle,
                   DynamicRk4, hlmpc::KinematicBicycle) {
  static_assert(hlmpc::VehicleModel<M>);
  const M model;
  std::mt19937_64 rng(7);
  double worst_fd = 0, worst_ad = 0;
  for (int trial = 0; trial < 200; ++trial) {
    const auto p = random_point<M>(rng, min_speed<M>());
    const auto next = model.step(p.x, p.u, 0.1);
    REQUIRE(next.allFinite());
    worst_fd = std::max(
        worst_fd, hlmpc::testing::jacobian_error_vs_central_differences(model, p.x, p.u, 0.1));
    worst_ad = std::max(worst_ad, hlmpc::testing::jacobian_error_vs_autodiff(model, p.x, p.u, 0.1));
  }
  CHECK(worst_fd < 1e-6);
  CHECK(worst_ad < 1e-10);
}

namespace {

// A model whose declaration is wrong: its Jacobians vary with the heading, which it leaves out.
struct HeadingLeftOut : hlmpc::DynamicBicycle {
  std::array<bool, nx + nu> jacobian_variables() const {
    return {false, false, false, true, true, true, false, true};
  }
};

}  // namespace

TEST_CASE_TEMPLATE("the declared Jacobian variables hold, and the curvature skips only those", M,
                   hlmpc::DynamicBicycle, DynamicRk4, hlmpc::KinematicBicycle) {
  const M model;
  const auto varies = hlmpc::jacobian_variables(model);
  CHECK(std::count(varies.begin(), varies.end(), false) >= 2);  // at least the position
  std::mt19937_64 rng(11);
  std::normal_distribution<double> costate(0.0, 100.0);
  for (int trial = 0; trial < 100; ++trial) {
    const auto p = random_point<M>(rng, min_speed<M>());
    REQUIRE(hlmpc::testing::undeclared_jacobian_variable(model, p.x, p.u, 0.1) == -1);
    hlmpc::State<M> lambda;
    for (int i = 0; i < M::nx; ++i) lambda(i) = costate(rng);
    hlmpc::StateJacobian<M> a;
    hlmpc::InputJacobian<M> b;
    model.jacobians(p.x, p.u, 0.1, a, b);
    const auto skipped = hlmpc::weighted_dynamics_curvature(model, p.x, p.u, 0.1, lambda, a, b);
    // The same curvature by every direction: exactly, not to round-off.
    struct All : M {
      std::array<bool, M::nx + M::nu> jacobian_variables() const {
        std::array<bool, M::nx + M::nu> all{};
        all.fill(true);
        return all;
      }
    };
    const All all;
    const auto full = hlmpc::weighted_dynamics_curvature(all, p.x, p.u, 0.1, lambda, a, b);
    REQUIRE(skipped == full);
  }
}

namespace {

// A model that declares nothing: its Jacobians may vary with everything.
struct Undeclared {
  static constexpr int nx = 2, nu = 1, lateral_position_index = 1;
  hlmpc::State<Undeclared> step(const hlmpc::State<Undeclared>& x,
                                const hlmpc::Input<Undeclared>& u, double dt) const {
    return {x(0) + dt * u(0), x(1) + dt * x(0)};
  }
  void jacobians(const hlmpc::State<Undeclared>&, const hlmpc::Input<Undeclared>&, double dt,
                 hlmpc::StateJacobian<Undeclared>& a, hlmpc::InputJacobian<Undeclared>& b) const {
    a << 1, 0, dt, 1;
    b << dt, 0;
  }
};

}  // namespace

TEST_CASE("a model without a declaration has every Jacobian variable") {
  const auto varies = hlmpc::jacobian_variables(Undeclared{});
  CHECK(std::all_of(varies.begin(), varies.end(), [](bool v) { return v; }));
}

TEST_CASE("a Jacobian variable left out of the declaration is found") {
  const HeadingLeftOut model;
  const hlmpc::DynamicBicycle::StateVector x(1.0, 2.0, 0.3, 12.0, 0.2, 0.1);
  const hlmpc::DynamicBicycle::InputVector u(0.5, 0.05);
  CHECK(hlmpc::testing::undeclared_jacobian_variable(model, x, u, 0.1) == 2);
}

TEST_CASE("dynamic bicycle: Jacobians at a heading just seen equal fresh ones, to the bit") {
  const hlmpc::DynamicBicycle car;
  const auto jacobians = [&](double heading, double vx) {
    hlmpc::DynamicBicycle::StateVector x(1.0, 2.0, heading, vx, 0.2, 0.1);
    std::pair<hlmpc::StateJacobian<hlmpc::DynamicBicycle>,
              hlmpc::InputJacobian<hlmpc::DynamicBicycle>>
        j;
    car.jacobians(x, hlmpc::DynamicBicycle::InputVector(0.5, 0.05), 0.1, j.first, j.second);
    return j;
  };
  const auto same_bits = [](const auto& p, const auto& q) {
    for (int i = 0; i < p.first.size(); ++i) {
      if (std::signbit(p.first(i)) != std::signbit(q.first(i)) || p.first(i) != q.first(i)) {
        return false;
      }
    }
    return p.second == q.second;
  };
  for (const double heading : {0.3, -2.9, 0.0, -0.0, 1e-300}) {
    CAPTURE(heading);
    jacobians(1.0, 10.0);  // another heading first: computed afresh
    const auto fresh = jacobians(heading, 12.0);
    jacobians(heading, 9.0);  // the same heading: kept
    CHECK(same_bits(jacobians(heading, 12.0), fresh));
    // +0 and -0 are equal, with sines of opposite signs: neither is taken for the other.
    jacobians(1.0, 10.0);
    const auto fresh_opposite = jacobians(-heading, 12.0);
    jacobians(1.0, 10.0);
    jacobians(heading, 12.0);  // kept, then asked for at the opposite zero
    CHECK(same_bits(jacobians(-heading, 12.0), fresh_opposite));
  }
}  // (Kept per thread: the TSan run of the threaded evaluation and training would see a race.)

TEST_CASE("dynamic bicycle: the discrete step keeps the v_y memory term") {
  const hlmpc::DynamicBicycle car;
  hlmpc::DynamicBicycle::StateVector x;
  x << 0, 0, 0, 10, 0.5, 0;
  // With zero steering and yaw rate, v_y must decay gradually, not drop to zero in one step.
  const auto next = car.step(x, hlmpc::DynamicBicycle::InputVector(0, 0), 0.1);
  CHECK(next(4) > 0.05);
  CHECK(next(4) < 0.5);
}

TEST_CASE("dynamic bicycle: steady cornering at 10 m/s and 0.05 rad") {
  const hlmpc::DynamicBicycle car;
  hlmpc::DynamicBicycle::StateVector x;
  x << 0, 0, 0, 10, 0, 0;
  const hlmpc::DynamicBicycle::InputVector u(0, 0.05);
  for (int k = 0; k < 300; ++k) x = car.step(x, u, 0.1);
  CHECK(x(4) == doctest::Approx(0.2080).epsilon(1e-3));
  CHECK(x(5) == doctest::Approx(0.1662).epsilon(1e-3));
  // The RK4 rate form has the same equilibrium.
  const auto rk4 = rk4_bicycle();
  hlmpc::DynamicBicycle::StateVector y;
  y << 0, 0, 0, 10, 0, 0;
  for (int k = 0; k < 300; ++k) y = rk4.step(y, u, 0.1);
  CHECK(y(4) == doctest::Approx(x(4)).epsilon(1e-3));
  CHECK(y(5) == doctest::Approx(x(5)).epsilon(1e-3));
}

TEST_CASE("dynamic bicycle: stable at low speed where forward Euler of the rate form diverges") {
  const hlmpc::DynamicBicycle car;
  hlmpc::DynamicBicycle::StateVector stable, euler;
  stable << 0, 0, 0, 0.5, 0, 0;
  euler = stable;
  const hlmpc::DynamicBicycle::InputVector u(0, 0.3);
  const double dt = 0.1;
  double euler_peak = 0;
  for (int k = 0; k < 100; ++k) {
    stable = car.step(stable, u, dt);
    euler = euler + dt * car.rates(euler, u);
    if (euler.allFinite())
      euler_peak = std::max(euler_peak, euler.tail<2>().cwiseAbs().maxCoeff());
    else
      euler_peak = INFINITY;
  }
  CHECK(stable.allFinite());
  CHECK(stable.tail<2>().cwiseAbs().maxCoeff() < 1.0);
  CHECK(euler_peak > 1e6);
}

TEST_CASE("dynamic bicycle: stable discrete and RK4 agree over 1 s") {
  const hlmpc::DynamicBicycle car;
  const auto rk4 = rk4_bicycle();
  hlmpc::DynamicBicycle::StateVector a, b;
  a << 0, -2.5, 0.05, 8, 0.1, 0.05;
  b = a;
  const hlmpc::DynamicBicycle::InputVector u(1.0, 0.05);
  for (int k = 0; k < 10; ++k) {
    a = car.step(a, u, 0.1);
    b = rk4.step(b, u, 0.1);
  }
  // Both integrate the same dynamics; their first-order difference stays at the decimetre level.
  CHECK((a.head<3>() - b.head<3>()).cwiseAbs().maxCoeff() < 0.2);
  CHECK((a.tail<3>() - b.tail<3>()).cwiseAbs().maxCoeff() < 0.1);
}

TEST_CASE("model parameters are validated and name the bad field") {
  hlmpc::DynamicBicycleParams p;
  p.mass = -1;
  CHECK_THROWS_WITH_AS(hlmpc::DynamicBicycle{p}, doctest::Contains("mass"),
                       hlmpc::invalid_argument);
  hlmpc::DynamicBicycleParams q;
  q.kf = 1000;
  CHECK_THROWS_WITH_AS(hlmpc::DynamicBicycle{q}, doctest::Contains("kf"), hlmpc::invalid_argument);
  CHECK_THROWS_AS(hlmpc::KinematicBicycle({0.0}), hlmpc::invalid_argument);
}
