// Input-rate bounds: validation, feasibility at every stage (the first against u_prev), first-order
// optimality, agreement between the solvers, and the closed loop.
#include <doctest/doctest.h>

#include <Eigen/LU>
#include <array>
#include <cmath>
#include <limits>
#include <random>
#include <vector>

#include "hlmpc/solvers/detail/riccati.hpp"
#include "mpc_fixtures.hpp"

namespace {

using hlmpc_test::Car;
constexpr double inf = std::numeric_limits<double>::infinity();

// Rate bounds of a passenger car's size (5 m/s^3 of jerk, 0.5 rad/s of road-wheel steering), with
// the paper's rate weights: the solvers' handling of the bounds, not the programs' preset.
hlmpc::MpcSettings<Car> limited() {
  hlmpc::MpcSettings<Car> s;
  s.input_rate_lower << -5.0, -0.5;
  s.input_rate_upper << 5.0, 0.5;
  return s;
}

// An instance whose previous input is far from zero, so that the first stage's bound binds.
hlmpc::MpcInstance<Car> instance(unsigned seed) {
  std::mt19937_64 rng(seed);
  auto in = hlmpc_test::random_instance(rng, limited());
  in.u_prev << 1.5, 0.4;
  return in;
}

// Every rate of u after u_prev within the bounds, to round-off.
void check_rates(const hlmpc::MpcProblem<Car>& problem, const hlmpc::InputTrajectory<Car>& u,
                 const hlmpc::Input<Car>& u_prev) {
  const auto& s = problem.settings();
  for (int k = 0; k < problem.horizon(); ++k) {
    const hlmpc::Input<Car> before = k == 0 ? u_prev : hlmpc::Input<Car>(u.col(k - 1));
    const hlmpc::Input<Car> rate = (hlmpc::Input<Car>(u.col(k)) - before) / s.dt;
    CAPTURE(k);
    CHECK((rate.array() <= s.input_rate_upper.array() + 1e-7).all());
    CHECK((rate.array() >= s.input_rate_lower.array() - 1e-7).all());
    CHECK((u.col(k).array() <= s.input_upper.array()).all());
    CHECK((u.col(k).array() >= s.input_lower.array()).all());
  }
  CHECK(problem.max_rate_violation(u, u_prev) <= 1e-7);
}

// Cost of the inputs u + eps d, with u + eps d projected, stage by stage, into the bounds (the
// feasible set is convex in the inputs): a local minimum is not improved by any of them.
double perturbed_cost(const hlmpc::MpcProblem<Car>& problem, const hlmpc::MpcInstance<Car>& in,
                      hlmpc::InputTrajectory<Car> u, const hlmpc::InputTrajectory<Car>& d,
                      double eps) {
  const auto& s = problem.settings();
  for (int k = 0; k < problem.horizon(); ++k) {
    const hlmpc::Input<Car> before = k == 0 ? in.u_prev : hlmpc::Input<Car>(u.col(k - 1));
    u.col(k) = s.project_input(hlmpc::Input<Car>(u.col(k) + eps * d.col(k)), before);
  }
  hlmpc::StateTrajectory<Car> x(Car::nx, problem.horizon() + 1);
  problem.rollout(in.x0, u, x);
  return problem.cost(in, x, u);
}

}  // namespace

TEST_CASE("rate bounds are validated with a message naming the field") {
  auto s = limited();
  CHECK_NOTHROW(s.validate());
  CHECK(s.has_input_rate_bounds());
  CHECK_FALSE(hlmpc::MpcSettings<Car>{}.has_input_rate_bounds());

  s.input_rate_lower(1) = NAN;
  CHECK_THROWS_WITH_AS(s.validate(), doctest::Contains("input_rate_lower[1]"),
                       hlmpc::invalid_argument);
  s = limited();
  s.input_rate_upper(0) = NAN;
  CHECK_THROWS_WITH_AS(s.validate(), doctest::Contains("input_rate_upper[0]"),
                       hlmpc::invalid_argument);
  s = limited();
  s.input_rate_lower(0) = 1.0;  // above the upper bound's side of zero: lower > 0
  CHECK_THROWS_WITH_AS(s.validate(), doctest::Contains("input_rate_lower[0]"),
                       hlmpc::invalid_argument);
  s = limited();
  s.input_rate_lower(1) = 0.7;  // lower > upper
  CHECK_THROWS_AS(s.validate(), hlmpc::invalid_argument);
  s = limited();
  s.input_rate_lower(1) = 0.0;  // zero width: no interior
  s.input_rate_upper(1) = 0.0;
  CHECK_THROWS_WITH_AS(s.validate(), doctest::Contains("input_rate_lower[1]"),
                       hlmpc::invalid_argument);
  CHECK_THROWS_AS(hlmpc::MpcProblem<Car>(Car{}, s), hlmpc::invalid_argument);
  s = limited();
  s.input_rate_upper(0) = -inf;
  CHECK_THROWS_WITH_AS(s.validate(), doctest::Contains("input_rate_upper[0]"),
                       hlmpc::invalid_argument);
}

TEST_CASE_TEMPLATE("a u_prev the first stage cannot bring back into the input bounds is refused", S,
                   hlmpc::ActiveSetSolver<Car>, hlmpc::StructuredSolver<Car>,
                   hlmpc::NloptSolver<Car>) {
  const hlmpc::MpcProblem<Car> problem(Car{}, limited());
  S solver(problem);
  auto in = instance(4);
  in.u_prev(1) = 0.7;  // 0.1 rad above the steering bound, 0.05 rad per stage at most
  CHECK_THROWS_WITH_AS(solver.solve(in), doctest::Contains("u_prev[1]"), hlmpc::invalid_argument);
  in.u_prev(1) = 0.64;  // outside, but one stage brings it back
  const auto& r = solver.solve(in);
  CHECK(r.usable());
  check_rates(problem, r.u, in.u_prev);
}

TEST_CASE_TEMPLATE("the solvers keep every rate within its bounds, the first one too", S,
                   hlmpc::ActiveSetSolver<Car>, hlmpc::StructuredSolver<Car>) {
  const hlmpc::MpcProblem<Car> problem(Car{}, limited());
  S solver(problem);
  for (unsigned seed = 0; seed < 8; ++seed) {
    CAPTURE(seed);
    const auto in = instance(seed);
    const auto& r = solver.solve(in);
    CHECK(r.status == hlmpc::Status::converged);
    CHECK(r.kkt_residual <= 1e-6);
    check_rates(problem, r.u, in.u_prev);
    // The first input moves from u_prev = (1.5, 0.4) towards a plan that starts near zero: its
    // rate bound binds on at least one input.
    const hlmpc::Input<Car> first = (hlmpc::Input<Car>(r.u.col(0)) - in.u_prev) / 0.1;
    CHECK(((first - problem.settings().input_rate_upper).cwiseAbs().minCoeff() < 1e-6 ||
           (first - problem.settings().input_rate_lower).cwiseAbs().minCoeff() < 1e-6));
  }
}

TEST_CASE("a rate-limited solution is a local minimum: no feasible perturbation improves it") {
  const hlmpc::MpcProblem<Car> problem(Car{}, limited());
  hlmpc::ActiveSetSolver<Car> solver(problem);
  std::mt19937_64 rng(11);
  std::normal_distribution<double> normal(0, 1);
  for (unsigned seed = 20; seed < 24; ++seed) {
    CAPTURE(seed);
    const auto in = instance(seed);
    const auto& r = solver.solve(in);
    REQUIRE(r.status == hlmpc::Status::converged);
    const double cost = perturbed_cost(problem, in, r.u, r.u * 0.0, 0.0);
    CHECK(cost == doctest::Approx(r.cost).epsilon(1e-12));
    for (int trial = 0; trial < 40; ++trial) {
      hlmpc::InputTrajectory<Car> d(Car::nu, problem.horizon());
      for (int k = 0; k < d.cols(); ++k) d.col(k) << normal(rng), 0.1 * normal(rng);
      for (const double eps : {1e-3, 1e-4}) {
        CHECK(perturbed_cost(problem, in, r.u, d, eps) >= cost * (1 - 1e-9));
      }
    }
  }
}

TEST_CASE("the active-set and interior-point solvers find the same rate-limited optimum") {
  const hlmpc::MpcProblem<Car> problem(Car{}, limited());
  hlmpc::ActiveSetSolver<Car> active_set(problem);
  hlmpc::StructuredSolver<Car> interior_point(problem);
  hlmpc::NloptSolver<Car> slsqp(problem);
  int agree = 0;
  for (unsigned seed = 30; seed < 36; ++seed) {
    const auto in = instance(seed);
    const double a = active_set.solve(in).cost, b = interior_point.solve(in).cost;
    agree += std::abs(a - b) <= 1e-5 * std::abs(b);
    if (seed < 33) {  // SLSQP takes about a second per solve
      const auto& c = slsqp.solve(in);
      check_rates(problem, c.u, in.u_prev);
      CHECK(a <= c.cost * (1 + 1e-4));
    }
  }
  CHECK(agree >= 5);
}

TEST_CASE("an NLopt algorithm without constraints refuses rate bounds") {
  hlmpc::NloptSolverSettings settings;
  settings.algorithm = nlopt::LD_LBFGS;
  hlmpc::NloptSolver<Car> solver(hlmpc::MpcProblem<Car>(Car{}, limited()), settings);
  CHECK_THROWS_WITH_AS(solver.solve(instance(1)), doctest::Contains("input-rate bounds"),
                       hlmpc::invalid_argument);
}

TEST_CASE("explicitly infinite rate bounds are the paper's MPC, bit for bit") {
  hlmpc::MpcSettings<Car> unlimited;
  unlimited.input_rate_lower = hlmpc::Input<Car>::Constant(-inf);
  unlimited.input_rate_upper = hlmpc::Input<Car>::Constant(inf);
  CHECK_FALSE(unlimited.has_input_rate_bounds());
  const hlmpc::MpcProblem<Car> paper, explicit_infinite(Car{}, unlimited);
  hlmpc::ActiveSetSolver<Car> a(paper), b(explicit_infinite);
  for (unsigned seed = 40; seed < 43; ++seed) {
    const auto in = instance(seed);
    const auto& ra = a.solve(in);
    const auto& rb = b.solve(in);
    CHECK(ra.u == rb.u);
    CHECK(ra.cost == rb.cost);
  }
}

TEST_CASE_TEMPLATE("a warm closed loop under rate bounds applies inputs a car can follow", S,
                   hlmpc::ActiveSetSolver<Car>, hlmpc::StructuredSolver<Car>) {
  const hlmpc::MpcProblem<Car> problem(Car{}, limited());
  S solver(problem);
  auto in = instance(50);
  const auto* r = &solver.solve(in);
  int converged = 0;
  for (int step = 0; step < 40; ++step) {
    const hlmpc::Input<Car> applied = r->u.col(0);
    const hlmpc::Input<Car> rate = (applied - in.u_prev) / 0.1;
    CHECK((rate.array() <= problem.settings().input_rate_upper.array() + 1e-7).all());
    CHECK((rate.array() >= problem.settings().input_rate_lower.array() - 1e-7).all());
    in.u_prev = applied;
    in.x0 = problem.model().step(hlmpc::State<Car>(in.x0), applied, 0.1);
    in.t += 0.1;
    r = &solver.solve(in, hlmpc::WarmStart::shifted);
    converged += r->status == hlmpc::Status::converged;
  }
  CHECK(converged >= 38);
}

namespace {

// The rows a test fixes in the Riccati recursion: input 1 of stage 2 follows input 1 of stage 1
// (a rate bound held exactly), input 0 of stage 3 is fixed (an input bound).
struct TwoFixedRows {
  static constexpr double follow_step = 0.3, fixed_step = -0.2;
  bool operator()(int k, int i) const { return (k == 2 && i == 1) || (k == 3 && i == 0); }
  double step(int k, int) const { return k == 2 ? follow_step : fixed_step; }
  bool follows_previous(int k, int) const { return k == 2; }
};

}  // namespace

TEST_CASE("a rate bound held exactly in the Riccati recursion gives the dense KKT solution") {
  // A random stage-wise QP in z_k = [x_k; u_{k-1}]: diagonal costs, the rate term's cross
  // coupling -hvv between du_k and du_{k-1}, linear dynamics; two rows fixed (TwoFixedRows).
  // The recursion's step and the fixed rows' multipliers must be those of the dense KKT system.
  constexpr int nx = Car::nx, nu = Car::nu, n = 5;
  using Stage = hlmpc::detail::RiccatiStage<Car>;
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> unit(0.1, 1.0), sym(-1.0, 1.0);
  std::vector<Stage> stages(n + 1);
  for (int k = 0; k <= n; ++k) {
    Stage& s = stages[k];
    for (int r = 0; r < nx; ++r) {
      s.qx(r) = sym(rng);
      s.hx(r) = unit(rng);
      for (int c = 0; c < nx; ++c) s.a(r, c) = (r == c ? 1.0 : 0.0) + 0.1 * sym(rng);
      for (int c = 0; c < nu; ++c) s.b(r, c) = 0.3 * sym(rng);
    }
    for (int i = 0; i < nu; ++i) {
      s.qu(i) = sym(rng);
      s.hvv(i) = k == 0 ? 0.0 : unit(rng);
      s.qv(i) = k == 0 ? 0.0 : sym(rng);
      s.huu(i) = s.hvv(i) + unit(rng);
    }
  }
  REQUIRE(hlmpc::detail::riccati<false>(stages, true, false, 0.0, TwoFixedRows{}));
  Eigen::Matrix<double, nu * n, 1> du_riccati;
  std::array<Eigen::Matrix<double, nu, 1>, n> gradient;
  {
    Eigen::Matrix<double, nx + nu, 1> dz = Eigen::Matrix<double, nx + nu, 1>::Zero();
    for (int k = 0; k < n; ++k) {
      const Stage& s = stages[k];
      const Eigen::Matrix<double, nu, 1> du = s.gain * dz + s.feedforward;
      gradient[k] = s.quu * du + s.quz * dz + s.qu_total;
      du_riccati.segment<nu>(nu * k) = du;
      Eigen::Matrix<double, nx + nu, 1> next;
      next.head<nx>() = s.a * dz.head<nx>() + s.b * du;
      next.tail<nu>() = du;
      dz = next;
    }
  }
  // Dense: dx = S du (dx_0 = 0), the cost 0.5 du' H du + g' du, the two rows C du = d.
  constexpr int m = nu * n;
  Eigen::MatrixXd sens = Eigen::MatrixXd::Zero(nx * (n + 1), m);
  for (int k = 0; k < n; ++k) {
    sens.block(nx * (k + 1), 0, nx, m) = stages[k].a * sens.block(nx * k, 0, nx, m);
    sens.block(nx * (k + 1), nu * k, nx, nu) += stages[k].b;
  }
  Eigen::MatrixXd h = Eigen::MatrixXd::Zero(m, m);
  Eigen::VectorXd g = Eigen::VectorXd::Zero(m);
  for (int k = 0; k <= n; ++k) {
    const Eigen::MatrixXd sk = sens.block(nx * k, 0, nx, m);
    h += sk.transpose() * stages[k].hx.asDiagonal() * sk;
    g += sk.transpose() * stages[k].qx;
    if (k == n) continue;
    for (int i = 0; i < nu; ++i) {
      const int u = nu * k + i;
      h(u, u) += stages[k].huu(i);
      g(u) += stages[k].qu(i);
      if (k == 0) continue;
      const int v = nu * (k - 1) + i;
      h(v, v) += stages[k].hvv(i);
      h(u, v) -= stages[k].hvv(i);
      h(v, u) -= stages[k].hvv(i);
      g(v) += stages[k].qv(i);
    }
  }
  Eigen::MatrixXd kkt = Eigen::MatrixXd::Zero(m + 2, m + 2);
  Eigen::VectorXd rhs(m + 2);
  kkt.topLeftCorner(m, m) = h;
  rhs.head(m) = -g;
  kkt(m, nu * 2 + 1) = 1.0;  // du_2,1 - du_1,1 = follow_step
  kkt(m, nu * 1 + 1) = -1.0;
  rhs(m) = TwoFixedRows::follow_step;
  kkt(m + 1, nu * 3 + 0) = 1.0;  // du_3,0 = fixed_step
  rhs(m + 1) = TwoFixedRows::fixed_step;
  kkt.topRightCorner(m, 2) = kkt.bottomLeftCorner(2, m).transpose();
  const Eigen::VectorXd solution = kkt.fullPivLu().solve(rhs);
  CHECK((du_riccati - solution.head(m)).norm() <= 1e-9 * (1 + solution.head(m).norm()));
  // The fixed rows' input gradients are minus their multipliers (each row enters u_k with +1).
  CHECK(gradient[2](1) == doctest::Approx(-solution(m)).epsilon(1e-8));
  CHECK(gradient[3](0) == doctest::Approx(-solution(m + 1)).epsilon(1e-8));
  // The free rows are stationary.
  for (int k = 0; k < n; ++k) {
    for (int i = 0; i < nu; ++i) {
      if (TwoFixedRows{}(k, i)) continue;
      CHECK(std::abs(gradient[k](i)) <= 1e-9);
    }
  }
}
