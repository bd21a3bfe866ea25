// Input-rate bounds: validation, feasibility at every stage (the first against u_prev), first-order
// optimality, agreement between the solvers, and the closed loop.
#include <doctest/doctest.h>

#include <cmath>
#include <limits>
#include <random>

#include "mpc_fixtures.hpp"

namespace {

using hlmpc_test::Car;
constexpr double inf = std::numeric_limits<double>::infinity();

// A passenger car's limits (docs/mpc.md): 5 m/s^3 of jerk, 0.5 rad/s of road-wheel steering.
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
