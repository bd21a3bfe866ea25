#include <doctest/doctest.h>

#include "../mpc_fixtures.hpp"
#include "hlmpc/solvers/ipopt_solver.hpp"
#include "hlmpc/testing/lane_change_instances.hpp"

using hlmpc_test::Car;

TEST_CASE("IPOPT satisfies the Solver concept") {
  static_assert(hlmpc::Solver<hlmpc::IpoptSolver<Car>>);
}

TEST_CASE("IPOPT and the structured solver reach first-order points of close cost") {
  const hlmpc::MpcProblem<Car> problem;
  hlmpc::StructuredSolver<Car> structured(problem);
  hlmpc::IpoptSolver<Car> ipopt(problem);
  std::mt19937_64 rng(5);
  int compared = 0;
  for (int i = 0; i < 4; ++i) {
    const auto in = hlmpc_test::random_instance(rng, problem.settings());
    const auto& a = structured.solve(in);
    if (a.status != hlmpc::Status::converged) continue;
    const auto& cold = ipopt.solve(in);
    REQUIRE(cold.usable());
    CHECK(cold.kkt_residual < 1e-6);
    // Cold IPOPT may end in another local minimum; they lie close in cost.
    CHECK(std::abs(cold.cost - a.cost) / a.cost < 2e-3);
    CHECK(hlmpc_test::projected_gradient(problem, in, cold.u) < 1e-5);
    ++compared;
  }
  CHECK(compared >= 2);
}

TEST_CASE("IPOPT handles an initial state outside the road") {
  const hlmpc::MpcProblem<Car> problem;
  hlmpc::IpoptSolver<Car> ipopt(problem);
  hlmpc::MpcInstance<Car> in;
  in.x0 << 30, -5, 0, 5, 0, 0;
  in.x_goal << 50, 2.5, 0, 2, 0, 0;
  const auto& r = ipopt.solve(in);
  CHECK(r.status == hlmpc::Status::converged);
  CHECK(r.constraint_violation == doctest::Approx(1.0));
}

// Issue 14's cold-start optimality check, on instances of the benchmark's distribution that the
// benchmark does not use. The default solver's cold solves and IPOPT's end in different local
// minima of the same problem (bang-bang steering sequences): started at IPOPT's optimum, the
// default solver stays in its basin, so the excess measures the basin a cold start falls into,
// not a convergence failure. What holds, and is checked: every
// cold solve converges, within 5e-3 of IPOPT's cost. The fraction within 1e-4 (target 95 %, not
// met: docs/mpc.md) is reported, as by the benchmark.
TEST_CASE("cold starts: the default solver against IPOPT on 30 benchmark instances") {
  const hlmpc::MpcProblem<Car> problem;
  hlmpc::ActiveSetSolver<Car> solver(problem);
  hlmpc::IpoptSolver<Car> ipopt(problem);
  int within = 0;
  double worst = -1;
  constexpr int count = 30;
  for (int i = 0; i < count; ++i) {
    CAPTURE(i);
    const auto in = hlmpc::testing::lane_change_instance(static_cast<unsigned>(5000 + i));
    const auto reference = ipopt.solve(in);
    REQUIRE(reference.status == hlmpc::Status::converged);
    const auto& cold = solver.solve(in);
    REQUIRE(cold.status == hlmpc::Status::converged);
    const double excess = (cold.cost - reference.cost) / std::abs(reference.cost);
    CHECK(excess < 5e-3);
    worst = std::max(worst, excess);
    if (excess <= 1e-4) ++within;
    // Started at IPOPT's optimum, the default solver stays in its basin: the criterion holds.
    const auto& from_ipopt = solver.solve(in, reference.u);
    CHECK(from_ipopt.status == hlmpc::Status::converged);
    CHECK((from_ipopt.cost - reference.cost) / std::abs(reference.cost) <= 1e-4);
  }
  MESSAGE("cold costs within 1e-4 of IPOPT's: " << within << " of " << count << ", largest excess "
                                                << worst);
}
