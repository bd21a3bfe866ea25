#include <doctest/doctest.h>

#include "../mpc_fixtures.hpp"
#include "hlmpc/solvers/ipopt_solver.hpp"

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
