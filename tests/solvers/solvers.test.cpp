#include <doctest/doctest.h>

#include <cmath>
#include <stdexcept>

#include "../mpc_fixtures.hpp"
#include "hlmpc/testing/lane_change_instances.hpp"

using hlmpc_test::Car;

namespace {

hlmpc::MpcInstance<Car> he_like_instance(const hlmpc::MpcSettings<Car>& settings) {
  hlmpc::MpcInstance<Car> in;
  in.x0 << 30, -2.5, 0, 5, 0, 0;
  in.x_goal << 50, 2.5, 0, 2, 0, 0;
  Eigen::VectorXd z(13);
  z << 45, 0.0, 0.1, 6, 0, 0, 1, 1, 1, 1, 1, 1, 2;
  in.tracking = hlmpc::AugmentedLayout::tracking<Car>(z, settings);
  return in;
}

// A model that throws from step() after a number of calls: user code failing inside a solve.
struct ThrowingCar : hlmpc::DynamicBicycle {
  mutable int calls = 0;
  int throw_after = 1000;
  template <class T>
  Eigen::Matrix<T, 6, 1> step(const Eigen::Matrix<T, 6, 1>& x, const Eigen::Matrix<T, 2, 1>& u,
                              double dt) const {
    if (++calls > throw_after) throw std::runtime_error("user model broke");
    return hlmpc::DynamicBicycle::step(x, u, dt);
  }
};

// A model that returns NaN above a speed: a broken user model.
struct NanCar : hlmpc::DynamicBicycle {
  NanCar() : hlmpc::DynamicBicycle() {}
  double nan_above = 6.0;
  template <class T>
  Eigen::Matrix<T, 6, 1> step(const Eigen::Matrix<T, 6, 1>& x, const Eigen::Matrix<T, 2, 1>& u,
                              double dt) const {
    Eigen::Matrix<T, 6, 1> next = hlmpc::DynamicBicycle::step(x, u, dt);
    if (x(3) > nan_above) next(1) = T(NAN);
    return next;
  }
};

}  // namespace

TEST_CASE("a model that returns NaN never yields a NaN plan marked usable") {
  hlmpc::MpcInstance<NanCar> in;
  in.x0 << 30, -2.5, 0, 5, 0, 0;
  in.x_goal << 60, -2.5, 0, 10, 0, 0;  // wants to accelerate past the NaN speed
  SUBCASE("NaN beyond the start: the solver keeps away from it or fails, never passes NaN on") {
    const hlmpc::MpcProblem<NanCar> problem;
    hlmpc::StructuredSolver<NanCar> structured(problem);
    const auto& a = structured.solve(in);
    CHECK((a.status == hlmpc::Status::failed || (a.usable() && a.x.allFinite())));
    hlmpc::NloptSolver<NanCar> slsqp(problem);
    const auto& b = slsqp.solve(in);
    CHECK((b.status == hlmpc::Status::failed || (b.usable() && b.x.allFinite())));
  }
  SUBCASE("NaN at the start: failed with a message") {
    NanCar broken;
    broken.nan_above = 4.0;
    const hlmpc::MpcProblem<NanCar> problem(broken);
    hlmpc::StructuredSolver<NanCar> structured(problem);
    const auto& a = structured.solve(in);
    CHECK(a.status == hlmpc::Status::failed);
    CHECK_FALSE(a.usable());
    CHECK(a.message.find("non-finite") != std::string::npos);
  }
}

TEST_CASE("NLopt respects a deadline and reports it") {
  const hlmpc::MpcProblem<Car> problem;
  hlmpc::NloptSolverSettings s;
  s.deadline = 0.005;
  hlmpc::NloptSolver<Car> slsqp(problem, s);
  const auto& r = slsqp.solve(he_like_instance(problem.settings()));
  CHECK(r.status == hlmpc::Status::deadline);
  CHECK(r.usable());
  CHECK(r.solve_time < 0.5);
}

TEST_CASE("solvers satisfy the Solver concept") {
  static_assert(hlmpc::Solver<hlmpc::StructuredSolver<Car>>);
  static_assert(hlmpc::Solver<hlmpc::NloptSolver<Car>>);
  static_assert(hlmpc::Solver<hlmpc::StructuredSolver<hlmpc::KinematicBicycle>>);
}

TEST_CASE("structured solver: converged, first-order optimal, within bounds") {
  const hlmpc::MpcProblem<Car> problem;
  hlmpc::StructuredSolver<Car> solver(problem);
  std::mt19937_64 rng(11);
  int converged = 0;
  for (int i = 0; i < 6; ++i) {
    const auto in = hlmpc_test::random_instance(rng, problem.settings());
    const auto& r = solver.solve(in);
    REQUIRE(r.usable());
    if (r.status != hlmpc::Status::converged) continue;
    ++converged;
    CHECK(r.kkt_residual <= 1e-6);
    CHECK(hlmpc_test::projected_gradient(problem, in, r.u) < 1e-6);
    for (int k = 0; k < problem.horizon(); ++k) {
      CHECK((r.u.col(k).array() >= problem.settings().input_lower.array()).all());
      CHECK((r.u.col(k).array() <= problem.settings().input_upper.array()).all());
    }
    CHECK(r.cost == doctest::Approx(problem.cost(in, r.x, r.u)).epsilon(1e-12));
  }
  // Not every random instance converges within the iteration cap (docs/mpc.md): most do.
  CHECK(converged >= 4);
}

TEST_CASE("SLSQP started at the structured optimum finds no better point") {
  // The problem is non-convex with bang-bang optima; started at the same point, both solvers
  // must agree that it is a local optimum.
  const hlmpc::MpcProblem<Car> problem;
  hlmpc::StructuredSolver<Car> structured(problem);
  hlmpc::NloptSolver<Car> slsqp(problem);
  std::mt19937_64 rng(5);
  int compared = 0;
  for (int i = 0; i < 4; ++i) {
    const auto in = hlmpc_test::random_instance(rng, problem.settings());
    const auto& a = structured.solve(in);
    if (a.status != hlmpc::Status::converged) continue;
    slsqp.set_start(a.u);
    const auto& b = slsqp.solve(in, hlmpc::WarmStart::previous);
    REQUIRE(b.usable());
    CHECK(b.cost >= a.cost * (1 - 1e-6));
    CHECK(b.cost <= a.cost * (1 + 1e-6));
    ++compared;
  }
  CHECK(compared >= 2);
}

TEST_CASE("SLSQP from a cold start reaches a first-order point of the same problem") {
  const hlmpc::MpcProblem<Car> problem;
  hlmpc::NloptSolver<Car> slsqp(problem);
  hlmpc::StructuredSolver<Car> structured(problem);
  const auto in = he_like_instance(problem.settings());
  const auto& b = slsqp.solve(in);
  const auto& a = structured.solve(in);
  REQUIRE(a.status == hlmpc::Status::converged);
  REQUIRE(b.usable());
  // Distinct local minima of this non-convex problem lie close in cost; a solver that stops
  // early or finds a worse minimum shows as a clearly higher cost.
  CHECK(std::abs(b.cost - a.cost) / a.cost < 1e-3);
}

TEST_CASE("warm start from the shifted solution cuts iterations in closed loop") {
  // Over whole receding-horizon runs; during the manoeuvre itself a warm start can need as many
  // iterations as a cold one (docs/mpc.md).
  const hlmpc::MpcProblem<Car> problem;
  long warm_iterations = 0, cold_iterations = 0;
  for (int seed = 0; seed < 2; ++seed) {
    hlmpc::StructuredSolver<Car> warm(problem), cold(problem);
    std::mt19937_64 rng(static_cast<unsigned>(seed));
    auto in = hlmpc_test::random_instance(rng, problem.settings());
    const auto* r = &warm.solve(in);
    REQUIRE(r->usable());
    for (int step = 0; step < 60; ++step) {
      in.u_prev = r->u.col(0);
      in.x0 = problem.model().step(hlmpc::State<Car>(in.x0), hlmpc::Input<Car>(r->u.col(0)), 0.1);
      in.t += 0.1;
      in.x_goal(0) += 0.1 * in.x_goal(3);
      r = &warm.solve(in, hlmpc::WarmStart::shifted);
      REQUIRE(r->usable());
      warm_iterations += r->iterations;
      cold_iterations += cold.solve(in).iterations;
    }
  }
  CHECK(warm_iterations < cold_iterations);
}

TEST_CASE("an initial state outside the road stays solvable and reports the violation") {
  const hlmpc::MpcProblem<Car> problem;
  hlmpc::StructuredSolver<Car> solver(problem);
  auto in = he_like_instance(problem.settings());
  in.x0(1) = -5.0;  // 1 m below p_y,min = -4
  const auto& r = solver.solve(in);
  REQUIRE(r.usable());
  // x_1 cannot differ from x_0 in p_y (v_y = 0, phi = 0): the violation is the initial 1 m, and
  // the plan heads back onto the road.
  CHECK(r.constraint_violation == doctest::Approx(1.0));
  CHECK(r.x(1, 20) >= problem.settings().lateral_min - 1e-6);
}

TEST_CASE("negative Q_max entries are clamped: same solution as zero entries") {
  const hlmpc::MpcProblem<Car> problem;
  hlmpc::StructuredSolver<Car> solver(problem);
  Eigen::VectorXd z(13);
  z << 45, 0.0, 0.1, 6, 0, 0, 1, -3, 1, -1, 1, 1, 2;
  auto in = he_like_instance(problem.settings());
  in.tracking = hlmpc::AugmentedLayout::tracking<Car>(z, problem.settings());
  const double negative = solver.solve(in).cost;
  z(7) = 0;
  z(9) = 0;
  in.tracking = hlmpc::AugmentedLayout::tracking<Car>(z, problem.settings());
  CHECK(solver.solve(in).cost == doctest::Approx(negative).epsilon(1e-9));
}

TEST_CASE("SE3 layout instance solves") {
  const hlmpc::MpcProblem<Car> problem;
  hlmpc::StructuredSolver<Car> solver(problem);
  auto in = he_like_instance(problem.settings());
  in.tracking =
      hlmpc::Se3Layout::tracking<Car>(Eigen::Vector4d(45, 0.0, 0.1, 2.0), problem.settings());
  const auto& r = solver.solve(in);
  CHECK(r.status == hlmpc::Status::converged);
  CHECK(hlmpc_test::projected_gradient(problem, in, r.u) < 1e-6);
}

TEST_CASE("iteration cap and zero deadline give a usable early result with its status") {
  const hlmpc::MpcProblem<Car> problem;
  hlmpc::StructuredSolverSettings capped;
  capped.max_iterations = 1;
  hlmpc::StructuredSolver<Car> solver(problem, capped);
  const auto in = he_like_instance(problem.settings());
  const auto& r = solver.solve(in);
  CHECK(r.status == hlmpc::Status::max_iterations);
  CHECK(r.iterations == 1);
  CHECK(r.usable());
  hlmpc::StructuredSolverSettings zero;
  zero.deadline = 0.0;
  solver.set_settings(zero);
  const auto& d = solver.solve(in);
  CHECK(d.status == hlmpc::Status::deadline);
  CHECK(d.usable());
}

TEST_CASE("an exception inside the model becomes a failed status with its message") {
  ThrowingCar car;
  car.throw_after = 500;
  const hlmpc::MpcProblem<ThrowingCar> problem(car);
  hlmpc::StructuredSolver<ThrowingCar> structured(problem);
  hlmpc::MpcInstance<ThrowingCar> in;
  in.x0 << 30, -2.5, 0, 5, 0, 0;
  const auto& a = structured.solve(in);
  CHECK(a.status == hlmpc::Status::failed);
  CHECK(a.message.find("user model broke") != std::string::npos);
  CHECK_FALSE(a.usable());
  hlmpc::NloptSolver<ThrowingCar> slsqp(problem);
  const auto& b = slsqp.solve(in);
  CHECK(b.status == hlmpc::Status::failed);
  CHECK(b.message.find("user model broke") != std::string::npos);
}

// This instance stalled above tolerance while the exact Hessian started only below a residual of
// 1e-2 (Gauss-Newton converges linearly here); it converges in 75 iterations with the default 1
// (88 before 2026-12-25).
TEST_CASE("kinematic lane keeping converges within the default cap") {
  const hlmpc::MpcProblem<hlmpc::KinematicBicycle> problem;
  hlmpc::StructuredSolver<hlmpc::KinematicBicycle> solver(problem);
  hlmpc::MpcInstance<hlmpc::KinematicBicycle> in;
  in.x0 << 30, -2.5, 0.05, 5;
  in.x_goal << 60, -1.5, 0, 6;  // follow the lane, drift 1 m left
  const auto& r = solver.solve(in);
  CHECK(r.status == hlmpc::Status::converged);
  CHECK(hlmpc_test::projected_gradient(problem, in, r.u) < 1e-6);
}

TEST_CASE("the kinematic model solves with the same solver (lane change, 1000 iterations)") {
  const hlmpc::MpcProblem<hlmpc::KinematicBicycle> problem;
  hlmpc::StructuredSolverSettings slow;
  slow.max_iterations = 1000;
  hlmpc::StructuredSolver<hlmpc::KinematicBicycle> solver(problem, slow);
  hlmpc::MpcInstance<hlmpc::KinematicBicycle> in;
  in.x0 << 30, -2.5, 0, 5;
  in.x_goal << 50, 2.5, 0, 2;
  const auto& r = solver.solve(in);
  CHECK(r.status == hlmpc::Status::converged);
  CHECK(hlmpc_test::projected_gradient(problem, in, r.u) < 1e-6);
}

TEST_CASE("stress: extreme random instances give a status, finite plans and inputs in bounds") {
  // Speeds near 0, any heading, off-road starts, negative and huge weights, t_tra far outside
  // the horizon. docs/mpc.md reports the status counts of a 2000-instance run of this generator.
  const hlmpc::MpcProblem<Car> problem;
  hlmpc::StructuredSolverSettings settings;
  settings.max_iterations = 100;
  hlmpc::StructuredSolver<Car> solver(problem, settings);
  std::mt19937_64 rng(42);
  std::uniform_real_distribution<double> unit(0, 1);
  int converged = 0;
  for (int i = 0; i < 150; ++i) {
    hlmpc::MpcInstance<Car> in;
    in.x0 << 100 * unit(rng), -6 + 12 * unit(rng), -3 + 6 * unit(rng), 15 * unit(rng) * unit(rng),
        -2 + 4 * unit(rng), -1 + 2 * unit(rng);
    in.u_prev << -6 + 9 * unit(rng), -0.6 + 1.2 * unit(rng);
    in.t = 15 * unit(rng);
    in.x_goal << 100 * unit(rng), 2.5, 0, 8 * unit(rng), 0, 0;
    Eigen::VectorXd z(13);
    const double scale[6] = {100, 10, 2, 15, 2, 2};
    for (int j = 0; j < 6; ++j) z(j) = scale[j] * (2 * unit(rng) - 1);
    for (int j = 6; j < 12; ++j) {
      z(j) = (unit(rng) < 0.1 ? -1 : 1) * std::pow(10.0, -2 + 5 * unit(rng));
    }
    z(12) = -20 + 60 * unit(rng);
    in.tracking = hlmpc::AugmentedLayout::tracking<Car>(z, problem.settings());
    const auto& r = solver.solve(in);
    converged += r.status == hlmpc::Status::converged;
    if (r.status == hlmpc::Status::failed) {
      CHECK_FALSE(r.usable());
      continue;
    }
    REQUIRE(r.usable());
    CHECK(r.x.allFinite());
    for (int k = 0; k < problem.horizon(); ++k) {
      CHECK((r.u.col(k).array() >= problem.settings().input_lower.array()).all());
      CHECK((r.u.col(k).array() <= problem.settings().input_upper.array()).all());
    }
  }
  CHECK(converged > 0);
}

TEST_CASE("structured solver without the second-order corrector: fewer cold iterations") {
  const hlmpc::MpcProblem<Car> problem;
  hlmpc::StructuredSolverSettings centred;
  centred.second_order_correction = false;
  hlmpc::StructuredSolver<Car> with_corrector(problem), without(problem, centred);
  int iterations_with = 0, iterations_without = 0;
  for (unsigned seed = 0; seed < 16; ++seed) {
    CAPTURE(seed);
    const auto in = hlmpc::testing::lane_change_instance(seed);
    iterations_with += with_corrector.solve(in).iterations;
    const auto& r = without.solve(in);
    REQUIRE(r.status == hlmpc::Status::converged);
    CHECK(r.kkt_residual <= 1e-6);
    iterations_without += r.iterations;
  }
  // The benchmark's cold set (docs/mpc.md: 23.5 against 38.4 per solve before the
  // regularisation's scale of 2026-12-25, when the corrector ran instance 7 to its cap).
  CHECK(iterations_without < iterations_with);
}

TEST_CASE("structured solver with the corrector: every cold instance of the benchmark converges") {
  // The regularisation of the exact Hessian is scaled by the cost's curvature: scaled by the
  // barrier-inflated Hessian (1e9 at a steering angle near its bound), it alternated between too
  // little and far too much, and benchmark instance 7 ran to the 200-iteration cap (docs/mpc.md).
  const hlmpc::MpcProblem<Car> problem;
  hlmpc::StructuredSolver<Car> solver(problem);
  for (unsigned seed = 0; seed < 16; ++seed) {
    CAPTURE(seed);
    const auto& r = solver.solve(hlmpc::testing::lane_change_instance(seed));
    REQUIRE(r.status == hlmpc::Status::converged);
    CHECK(r.kkt_residual <= 1e-6);
    CHECK(r.iterations < 100);
  }
}

TEST_CASE("structured solver settings: a hysteresis below 1 or NaN is rejected by name") {
  for (double bad : {0.5, -1.0, std::nan("")}) {
    CAPTURE(bad);
    hlmpc::StructuredSolverSettings s;
    s.exact_hessian_hysteresis = bad;
    CHECK_THROWS_WITH_AS(s.validate(), doctest::Contains("exact_hessian_hysteresis"),
                         hlmpc::invalid_argument);
  }
  hlmpc::StructuredSolverSettings one;
  one.exact_hessian_hysteresis = 1.0;  // no hysteresis: the switch of before 2026-12-25
  CHECK_NOTHROW(one.validate());
}

TEST_CASE("a moving goal: every stage's goal moves on, and the solvers optimise that cost") {
  const hlmpc::MpcProblem<Car> problem;
  hlmpc::MpcInstance<Car> in = he_like_instance(problem.settings());
  const double dt = problem.settings().dt;
  CHECK(in.goal_at(7, dt) == in.x_goal);  // zero velocity: the paper's goal at every stage
  hlmpc::MpcInstance<Car> moving = in;
  moving.goal_velocity(0) = in.x_goal(3);  // on at the goal's own speed, 2 m/s
  CHECK(moving.goal_at(0, dt) == in.x_goal);
  CHECK(moving.goal_at(10, dt)(0) == doctest::Approx(in.x_goal(0) + 2.0));
  CHECK(moving.goal_at(10, dt).tail<5>() == in.x_goal.tail<5>());
  moving.goal_velocity(0) = NAN;
  CHECK_THROWS_WITH_AS(moving.validate(), doctest::Contains("goal_velocity"),
                       hlmpc::invalid_argument);
  moving.goal_velocity(0) = in.x_goal(3);

  hlmpc::StructuredSolver<Car> structured(problem);
  hlmpc::ActiveSetSolver<Car> active_set(problem);
  const auto fixed = structured.solve(in);
  REQUIRE(fixed.status == hlmpc::Status::converged);
  for (const auto* r : {&structured.solve(moving), &active_set.solve(moving)}) {
    REQUIRE(r->status == hlmpc::Status::converged);
    // Both the cost and its gradient (by finite differences of problem.cost) are the moving
    // goal's: the solvers' own derivatives read the same goal at each stage.
    CHECK(r->cost == doctest::Approx(problem.cost(moving, r->x, r->u)).epsilon(1e-12));
    CHECK(hlmpc_test::projected_gradient(problem, moving, r->u) < 1e-6);
    // The goal ahead pulls the plan further along than the goal held still.
    CHECK(r->x(0, problem.horizon()) > fixed.x(0, problem.horizon()) + 1.0);
  }
  // SLSQP started at the structured optimum agrees that it is a local optimum.
  const auto& a = structured.solve(moving);
  hlmpc::NloptSolver<Car> slsqp(problem);
  slsqp.set_start(a.u);
  const auto& b = slsqp.solve(moving, hlmpc::WarmStart::previous);
  REQUIRE(b.usable());
  CHECK(b.cost >= a.cost * (1 - 1e-6));
  CHECK(b.cost <= a.cost * (1 + 1e-6));
}
