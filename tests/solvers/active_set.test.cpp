#include <doctest/doctest.h>

#include <cmath>
#include <limits>
#include <random>
#include <vector>

#include "../mpc_fixtures.hpp"
#include "hlmpc/solvers/detail/riccati.hpp"

using hlmpc_test::Car;

namespace {

using ColdStart = hlmpc::ActiveSetSolverSettings::ColdStart;

hlmpc::ActiveSetSolverSettings cold_start(ColdStart c) {
  hlmpc::ActiveSetSolverSettings s;
  s.cold_start = c;
  return s;
}

// The interior-point minimum a cold active-set solve with settings `s` starts from: the centred
// steps' when they converge within s.cold_start_centred_iterations, else the corrector's (the
// structured solver's defaults).
double start_minimum_cost(const hlmpc::MpcProblem<Car>& problem, const hlmpc::MpcInstance<Car>& in,
                          const hlmpc::ActiveSetSolverSettings& s = {}) {
  if (s.cold_start_centred_iterations > 0) {
    hlmpc::StructuredSolverSettings centred;
    centred.second_order_correction = false;
    centred.max_iterations = s.cold_start_centred_iterations;
    hlmpc::StructuredSolver<Car> ip(problem, centred);
    const auto& r = ip.solve(in);
    if (r.status == hlmpc::Status::converged) return r.cost;
  }
  hlmpc::StructuredSolver<Car> ip(problem);
  const auto& r = ip.solve(in);
  return r.status == hlmpc::Status::converged ? r.cost : NAN;
}

// One receding-horizon step: apply the first input, advance time and the goal.
template <class R>
void advance(const hlmpc::MpcProblem<Car>& problem, const R& r, hlmpc::MpcInstance<Car>& in) {
  in.u_prev = r.u.col(0);
  in.x0 = problem.model().step(hlmpc::State<Car>(in.x0), hlmpc::Input<Car>(r.u.col(0)), 0.1);
  in.t += 0.1;
  in.x_goal(0) += 0.1 * in.x_goal(3);
}

bool within_bounds(const hlmpc::MpcProblem<Car>& problem, const hlmpc::InputTrajectory<Car>& u) {
  const auto& s = problem.settings();
  for (int k = 0; k < u.cols(); ++k) {
    if ((u.col(k).array() < s.input_lower.array()).any()) return false;
    if ((u.col(k).array() > s.input_upper.array()).any()) return false;
  }
  return true;
}

}  // namespace

TEST_CASE("the active-set solver satisfies the Solver concept") {
  static_assert(hlmpc::Solver<hlmpc::ActiveSetSolver<Car>>);
  static_assert(hlmpc::Solver<hlmpc::ActiveSetSolver<hlmpc::KinematicBicycle>>);
}

TEST_CASE("active-set solver: converged, first-order optimal, inputs exactly within bounds") {
  const hlmpc::MpcProblem<Car> problem;
  for (const ColdStart c : {ColdStart::interior_point, ColdStart::active_set}) {
    CAPTURE(static_cast<int>(c));
    hlmpc::ActiveSetSolver<Car> solver(problem, cold_start(c));
    std::mt19937_64 rng(11);
    int converged = 0, at_bound = 0;
    for (int i = 0; i < 6; ++i) {
      const auto in = hlmpc_test::random_instance(rng, problem.settings());
      const auto& r = solver.solve(in);
      REQUIRE(r.usable());
      CHECK(within_bounds(problem, r.u));
      if (r.status != hlmpc::Status::converged) continue;
      ++converged;
      CHECK(r.kkt_residual <= 1e-6);
      CHECK(hlmpc_test::projected_gradient(problem, in, r.u) < 1e-6);
      CHECK(r.cost == doctest::Approx(problem.cost(in, r.x, r.u)).epsilon(1e-12));
      const auto& s = problem.settings();
      for (int k = 0; k < problem.horizon(); ++k) {
        at_bound += (r.u.col(k).array() == s.input_lower.array()).count() +
                    (r.u.col(k).array() == s.input_upper.array()).count();
      }
    }
    CHECK(converged >= 5);
    // The optima are bang-bang: an active-set solution sits exactly on its bounds.
    CHECK(at_bound > 0);
  }
}

TEST_CASE("active-set and interior-point solvers reach the same optimal cost") {
  // From the interior-point solution the active-set solver only polishes (the same local
  // minimum), whether that start took centred steps (the default) or the corrector's (the
  // structured solver's defaults); from zero inputs, or from the other interior point, it may
  // end in a neighbouring minimum of this non-convex problem, which lies within about 1e-3 in
  // relative cost on these instances.
  const hlmpc::MpcProblem<Car> problem;
  hlmpc::StructuredSolver<Car> ip(problem);
  hlmpc::ActiveSetSolverSettings corrector_start = cold_start(ColdStart::interior_point);
  corrector_start.cold_start_centred_iterations = 0;
  hlmpc::ActiveSetSolver<Car> seeded(problem, corrector_start);
  hlmpc::ActiveSetSolver<Car> centred_first(problem, cold_start(ColdStart::interior_point));
  hlmpc::ActiveSetSolver<Car> from_zero(problem, cold_start(ColdStart::active_set));
  std::mt19937_64 rng(21);
  int compared = 0, seeded_converged = 0, zero_compared = 0, centred_compared = 0;
  for (int i = 0; i < 8; ++i) {
    CAPTURE(i);
    const auto in = hlmpc_test::random_instance(rng, problem.settings());
    const auto& a = ip.solve(in);
    const auto& b = seeded.solve(in);
    const auto& c = from_zero.solve(in);
    const auto& d = centred_first.solve(in);
    seeded_converged += b.status == hlmpc::Status::converged;
    seeded_converged += d.status == hlmpc::Status::converged;
    if (a.status == hlmpc::Status::converged && b.status == hlmpc::Status::converged) {
      ++compared;
      CHECK(std::abs(b.cost - a.cost) / a.cost < 1e-4);
      CHECK(b.cost <= a.cost * (1 + 1e-9));  // exactly on the bounds: never worse
    }
    const double start = start_minimum_cost(problem, in);
    if (std::isfinite(start) && d.status == hlmpc::Status::converged) {
      ++centred_compared;
      CHECK(std::abs(d.cost - start) / start < 1e-4);
      CHECK(d.cost <= start * (1 + 1e-9));
    }
    if (a.status == hlmpc::Status::converged && d.status == hlmpc::Status::converged) {
      CHECK(std::abs(d.cost - a.cost) / a.cost < 5e-3);
    }
    if (a.status == hlmpc::Status::converged && c.status == hlmpc::Status::converged) {
      ++zero_compared;
      CHECK(std::abs(c.cost - a.cost) / a.cost < 5e-3);
    }
  }
  // Seeded, it converges even where the interior point stops at its cap (2 of these 8).
  CHECK(seeded_converged == 16);
  CHECK(compared >= 5);
  CHECK(centred_compared >= 5);
  CHECK(zero_compared >= 3);
}

TEST_CASE("active-set warm starts: few iterations, and the RTI stays close to the converged loop") {
  const hlmpc::MpcProblem<Car> problem;
  double converged_cost = 0, rti_cost = 0;
  long warm_iterations = 0, steps = 0;
  for (int seed = 0; seed < 2; ++seed) {
    for (const bool rti : {false, true}) {
      hlmpc::ActiveSetSolver<Car> solver(problem);
      std::mt19937_64 rng(static_cast<unsigned>(seed));
      auto in = hlmpc_test::random_instance(rng, problem.settings());
      const auto* r = &solver.solve(in);
      REQUIRE(r->status == hlmpc::Status::converged);
      auto s = solver.settings();
      s.real_time_iteration = rti;
      solver.set_settings(s);
      double executed = 0;
      for (int step = 0; step < 60; ++step) {
        executed += problem.state_cost(in, 0, in.x0) +
                    problem.input_cost(hlmpc::Input<Car>(r->u.col(0)), in.u_prev);
        advance(problem, *r, in);
        r = &solver.solve(in, hlmpc::WarmStart::shifted);
        REQUIRE(r->usable());
        CHECK(within_bounds(problem, r->u));
        if (rti) {
          CHECK(r->iterations <= 1);
        } else {
          CHECK(r->status == hlmpc::Status::converged);
          warm_iterations += r->iterations;
          ++steps;
        }
      }
      (rti ? rti_cost : converged_cost) += executed;
    }
  }
  // A cold solve of these instances takes tens of iterations (the interior point's included).
  CHECK(static_cast<double>(warm_iterations) / static_cast<double>(steps) < 8.0);
  CHECK(std::abs(rti_cost - converged_cost) / converged_cost < 1e-2);
}

TEST_CASE("active-set solver: an initial state outside the road stays solvable") {
  const hlmpc::MpcProblem<Car> problem;
  for (const ColdStart c : {ColdStart::interior_point, ColdStart::active_set}) {
    CAPTURE(static_cast<int>(c));
    hlmpc::ActiveSetSolver<Car> solver(problem, cold_start(c));
    hlmpc::MpcInstance<Car> in;
    in.x0 << 30, -5.0, 0, 5, 0, 0;  // 1 m below p_y,min = -4
    in.x_goal << 50, 2.5, 0, 2, 0, 0;
    Eigen::VectorXd z(13);
    z << 45, 0.0, 0.1, 6, 0, 0, 1, 1, 1, 1, 1, 1, 2;
    in.tracking = hlmpc::AugmentedLayout::tracking<Car>(z, problem.settings());
    const auto& r = solver.solve(in);
    REQUIRE(r.usable());
    CHECK(r.status == hlmpc::Status::converged);
    CHECK(r.constraint_violation == doctest::Approx(1.0));
    CHECK(r.x(1, 20) >= problem.settings().lateral_min - 1e-6);
    CHECK(hlmpc_test::projected_gradient(problem, in, r.u) < 1e-6);
  }
}

TEST_CASE("active-set solver holds a road bound that the optimum touches") {
  // The goal and the reference lie beyond the upper road bound: the optimum drives along it.
  const hlmpc::MpcProblem<Car> problem;
  hlmpc::MpcInstance<Car> in;
  in.x0 << 30, 2.0, 0, 6, 0, 0;
  in.x_goal << 70, 6.0, 0, 6, 0, 0;
  Eigen::VectorXd z(13);
  z << 60, 6.0, 0, 6, 0, 0, 1, 10, 1, 1, 1, 1, 2;
  in.tracking = hlmpc::AugmentedLayout::tracking<Car>(z, problem.settings());
  const double ip_cost = start_minimum_cost(problem, in);
  REQUIRE(std::isfinite(ip_cost));
  for (const ColdStart c : {ColdStart::interior_point, ColdStart::active_set}) {
    CAPTURE(static_cast<int>(c));
    hlmpc::ActiveSetSolver<Car> solver(problem, cold_start(c));
    const auto& r = solver.solve(in);
    REQUIRE(r.status == hlmpc::Status::converged);
    CHECK(r.constraint_violation < 1e-6);
    int on_bound = 0;
    for (int k = 1; k <= problem.horizon(); ++k) {
      on_bound += std::abs(r.x(1, k) - problem.settings().lateral_max) < 1e-6;
    }
    CHECK(on_bound >= 10);
    // Seeded: the interior point's minimum; from zero inputs: a neighbouring one.
    CHECK(std::abs(r.cost - ip_cost) / ip_cost < (c == ColdStart::interior_point ? 1e-4 : 5e-3));
  }
}

TEST_CASE("active-set solver: clamped negative weights, SE3 layout, cap and deadline") {
  const hlmpc::MpcProblem<Car> problem;
  hlmpc::ActiveSetSolver<Car> solver(problem);
  hlmpc::MpcInstance<Car> in;
  in.x0 << 30, -2.5, 0, 5, 0, 0;
  in.x_goal << 50, 2.5, 0, 2, 0, 0;
  Eigen::VectorXd z(13);
  z << 45, 0.0, 0.1, 6, 0, 0, 1, -3, 1, -1, 1, 1, 2;
  in.tracking = hlmpc::AugmentedLayout::tracking<Car>(z, problem.settings());
  const double negative = solver.solve(in).cost;
  z(7) = 0;
  z(9) = 0;
  in.tracking = hlmpc::AugmentedLayout::tracking<Car>(z, problem.settings());
  CHECK(solver.solve(in).cost == doctest::Approx(negative).epsilon(1e-9));

  in.tracking =
      hlmpc::Se3Layout::tracking<Car>(Eigen::Vector4d(45, 0.0, 0.1, 2.0), problem.settings());
  const auto& se3 = solver.solve(in);
  CHECK(se3.status == hlmpc::Status::converged);
  CHECK(hlmpc_test::projected_gradient(problem, in, se3.u) < 1e-6);

  auto capped = cold_start(ColdStart::active_set);
  capped.max_iterations = 1;
  solver.set_settings(capped);
  const auto& c = solver.solve(in);
  CHECK(c.status == hlmpc::Status::max_iterations);
  CHECK(c.iterations == 1);
  CHECK(c.usable());
  capped.deadline = 0.0;
  capped.max_iterations = 100;
  solver.set_settings(capped);
  const auto& d = solver.solve(in);
  CHECK(d.status == hlmpc::Status::deadline);
  CHECK(d.usable());
}

TEST_CASE("active-set settings are validated") {
  hlmpc::ActiveSetSolverSettings s;
  s.max_qp_iterations = 0;
  CHECK_THROWS_AS(s.validate(), hlmpc::invalid_argument);
  s = {};
  s.cold_start_centred_iterations = -1;
  CHECK_THROWS_WITH_AS(s.validate(), doctest::Contains("cold_start_centred_iterations"),
                       hlmpc::invalid_argument);
  s = {};
  s.cold_start_iterations = 0;
  CHECK_THROWS_WITH_AS(s.validate(), doctest::Contains("cold_start_iterations"),
                       hlmpc::invalid_argument);
  s = {};
  s.road_stiffness = -1;
  CHECK_THROWS_AS(s.validate(), hlmpc::invalid_argument);
  s = {};
  s.tolerance = 0;
  const hlmpc::MpcProblem<Car> problem;
  CHECK_THROWS_AS(hlmpc::ActiveSetSolver<Car>(problem, s), hlmpc::invalid_argument);
}

TEST_CASE("active-set solver: the kinematic model and a broken model") {
  const hlmpc::MpcProblem<hlmpc::KinematicBicycle> problem;
  hlmpc::ActiveSetSolver<hlmpc::KinematicBicycle> solver(problem);
  hlmpc::MpcInstance<hlmpc::KinematicBicycle> in;
  in.x0 << 30, -2.5, 0.05, 5;
  in.x_goal << 60, -1.5, 0, 6;
  // (Its cold start's centred steps stall on this instance: the corrector's start takes over.)
  const auto& r = solver.solve(in);
  CHECK(r.status == hlmpc::Status::converged);
  CHECK(hlmpc_test::projected_gradient(problem, in, r.u) < 1e-6);

  hlmpc::MpcInstance<Car> bad;
  bad.x0 << 30, -2.5, 0, 5, 0, 0;
  bad.x0(3) = NAN;
  hlmpc::ActiveSetSolver<Car> car(hlmpc::MpcProblem<Car>{});
  CHECK_THROWS_AS(car.solve(bad), hlmpc::invalid_argument);
}

TEST_CASE("active-set solver: a warm start from an unrelated plan still reaches the optimum") {
  // The previous plan of another instance is a poor start; a warm solve that does not converge
  // within cold_restart_after iterations restarts once from the interior-point cold start.
  const hlmpc::MpcProblem<Car> problem;
  hlmpc::StructuredSolver<Car> ip(problem);
  std::mt19937_64 rng(8);
  int compared = 0, converged = 0;
  for (int i = 0; i < 4; ++i) {
    const auto first = hlmpc_test::random_instance(rng, problem.settings(), 30.0);
    auto second = hlmpc_test::random_instance(rng, problem.settings(), 30.0);
    second.x0(3) = 12.0;  // much faster than any plan of the first instance expects
    hlmpc::ActiveSetSolverSettings s;
    s.cold_restart_after = 3;
    hlmpc::ActiveSetSolver<Car> solver(problem, s);
    REQUIRE(solver.solve(first).usable());
    const auto& r = solver.solve(second, hlmpc::WarmStart::previous);
    REQUIRE(r.usable());
    CHECK(within_bounds(problem, r.u));
    CHECK(r.status == hlmpc::Status::converged);
    converged += r.status == hlmpc::Status::converged;
    // The finite-difference check does not apply where a stage sits on a road bound (a kink).
    const auto& set = problem.settings();
    bool on_road_bound = false;
    for (int k = 1; k <= problem.horizon(); ++k) {
      on_road_bound = on_road_bound || std::abs(r.x(1, k) - set.lateral_max) < 1e-6 ||
                      std::abs(r.x(1, k) - set.lateral_min) < 1e-6;
    }
    if (!on_road_bound) CHECK(hlmpc_test::projected_gradient(problem, second, r.u) < 1e-6);
    const auto& a = ip.solve(second);
    if (a.status != hlmpc::Status::converged) continue;
    ++compared;
    CHECK(std::abs(r.cost - a.cost) / a.cost < 1e-4);
  }
  CHECK(converged == 4);
  CHECK(compared >= 2);
}

TEST_CASE("both Riccati solvers start a cold solve from given inputs, and check them") {
  const hlmpc::MpcProblem<Car> problem;
  std::mt19937_64 rng(11);
  const auto in = hlmpc_test::random_instance(rng, problem.settings());
  hlmpc::ActiveSetSolver<Car> active_set(problem);
  hlmpc::StructuredSolver<Car> structured(problem);
  const auto reference = active_set.solve(in);
  REQUIRE(reference.status == hlmpc::Status::converged);
  SUBCASE("from a solution, each solver stays there") {
    const auto& a = active_set.solve(in, reference.u);
    CHECK(a.status == hlmpc::Status::converged);
    CHECK(a.cost == doctest::Approx(reference.cost).epsilon(1e-8));
    const auto& s = structured.solve(in, reference.u);
    CHECK(s.status == hlmpc::Status::converged);
    CHECK(s.cost == doctest::Approx(reference.cost).epsilon(1e-6));
  }
  SUBCASE("inputs outside the bounds are projected into them") {
    const hlmpc::InputTrajectory<Car> wild =
        hlmpc::InputTrajectory<Car>::Constant(Car::nu, problem.horizon(), 1e3);
    CHECK(active_set.solve(in, wild).status == hlmpc::Status::converged);
    CHECK(structured.solve(in, wild).status == hlmpc::Status::converged);
  }
  SUBCASE("a wrong size or a non-finite entry is refused with its place") {
    const hlmpc::InputTrajectory<Car> short_plan =
        hlmpc::InputTrajectory<Car>::Zero(Car::nu, problem.horizon() - 1);
    CHECK_THROWS_WITH_AS(active_set.solve(in, short_plan),
                         doctest::Contains("initial inputs: 2 x 49, expected 2 x 50"),
                         hlmpc::invalid_argument);
    hlmpc::InputTrajectory<Car> nan_plan =
        hlmpc::InputTrajectory<Car>::Zero(Car::nu, problem.horizon());
    nan_plan(1, 7) = NAN;
    CHECK_THROWS_WITH_AS(structured.solve(in, nan_plan), doctest::Contains("u(1, 7) = nan"),
                         hlmpc::invalid_argument);
    // The refused start leaves nothing behind: the next cold solve is the usual one.
    CHECK(active_set.solve(in).cost == doctest::Approx(reference.cost).epsilon(1e-12));
  }
}

namespace {

// Fixed rows of a recursion: input 1 of every third stage, following the previous input at every
// sixth (a held rate bound), input 0 of stage `extra` as well.
struct SomeFixed {
  int extra = -1;
  bool follows = false;
  bool operator()(int k, int i) const { return (i == 1 && k % 3 == 0) || (i == 0 && k == extra); }
  double step(int k, int i) const { return 0.01 * (k + 1) * (i == 0 ? -1.0 : 1.0); }
  bool follows_previous(int k, int i) const { return follows && i == 1 && k % 6 == 0 && k > 0; }
};

}  // namespace

TEST_CASE("a recursion from a changed stage down gives every stage what a full one gives") {
  using Stage = hlmpc::detail::RiccatiStage<Car>;
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> unit(-1.0, 1.0), positive(0.5, 2.0);
  std::vector<Stage> stages(51);
  for (Stage& s : stages) {
    s.a = hlmpc::StateJacobian<Car>::Identity() +
          0.05 * hlmpc::StateJacobian<Car>::NullaryExpr([&] { return unit(rng); });
    s.b = 0.1 * hlmpc::InputJacobian<Car>::NullaryExpr([&] { return unit(rng); });
    s.qx = Stage::Xv::NullaryExpr([&] { return unit(rng); });
    s.hx = Stage::Xv::NullaryExpr([&] { return positive(rng); });
    s.qu = Stage::Uv::NullaryExpr([&] { return unit(rng); });
    s.qv = Stage::Uv::NullaryExpr([&] { return unit(rng); });
    // The rate term's Hessian in (u_{k-1}, u_k) is [R, -R; -R, R]: huu holds R and more.
    s.hvv = Stage::Uv::NullaryExpr([&] { return positive(rng); });
    s.huu = s.hvv + Stage::Uv::NullaryExpr([&] { return positive(rng); });
  }
  for (const bool follows : {false, true}) {
    CAPTURE(follows);
    SomeFixed fixed{-1, follows};
    REQUIRE(hlmpc::detail::riccati<false>(stages, true, false, 0.0, fixed));
    for (const int changed : {0, 17, 49, 50}) {
      CAPTURE(changed);
      std::vector<Stage> partial = stages;
      // A bound met at the changed stage, and its road term.
      SomeFixed moved{changed, follows};
      partial[changed].qx(1) += 3.0;
      partial[changed].hx(1) += 10.0;
      std::vector<Stage> full = partial;
      REQUIRE(hlmpc::detail::riccati<false>(full, true, false, 0.0, moved));
      REQUIRE(hlmpc::detail::riccati<false>(partial, true, false, 0.0, moved, changed));
      for (int k = 0; k <= 50; ++k) {
        CAPTURE(k);
        CHECK(partial[k].p_mat == full[k].p_mat);
        CHECK(partial[k].p_vec == full[k].p_vec);
        CHECK(partial[k].gain == full[k].gain);
        CHECK(partial[k].feedforward == full[k].feedforward);
        CHECK(partial[k].quu == full[k].quu);
      }
      // And not a check that cannot fail: stopping above the changed stage misses the change.
      if (changed > 0) {
        std::vector<Stage> stale = stages;
        stale[changed].qx(1) += 3.0;
        stale[changed].hx(1) += 10.0;
        REQUIRE(hlmpc::detail::riccati<false>(stale, true, false, 0.0, moved, changed - 1));
        CHECK(stale[0].feedforward != full[0].feedforward);
      }
    }
  }
}

TEST_CASE("the recursion's pivot test and symmetrisation give what Eigen's expressions give") {
  std::mt19937_64 rng(8);
  std::uniform_real_distribution<double> unit(-1.0, 1.0);
  const double nan = std::numeric_limits<double>::quiet_NaN();
  int indefinite = 0;
  for (int trial = 0; trial < 2000; ++trial) {
    Eigen::Matrix2d m = Eigen::Matrix2d::NullaryExpr([&] { return unit(rng); });
    m = (m * m.transpose()).eval();
    m.diagonal().array() += 0.4 * unit(rng);                      // near singular, either side
    if (trial % 100 == 0) m(1, 1) = m(1, 0) * m(1, 0) / m(0, 0);  // a zero pivot
    if (trial % 250 == 1) m(trial % 500 == 1 ? 0 : 1, 0) = nan;
    const bool eigen = Eigen::LLT<Eigen::Matrix2d>(m).info() == Eigen::Success;
    CHECK(hlmpc::detail::cholesky_succeeds<2>(m) == eigen);
    indefinite += !eigen;
    const Eigen::Matrix<double, 1, 1> one = m.topLeftCorner<1, 1>();
    CHECK(hlmpc::detail::cholesky_succeeds<1>(one) ==
          (Eigen::LLT<Eigen::Matrix<double, 1, 1>>(one).info() == Eigen::Success));

    Eigen::Matrix<double, 8, 8> p = Eigen::Matrix<double, 8, 8>::NullaryExpr(
        [&] { return std::ldexp(unit(rng), static_cast<int>(40 * unit(rng))); });
    const Eigen::Matrix<double, 8, 8> expected = 0.5 * (p + p.transpose());
    hlmpc::detail::symmetrise(p);
    CHECK((p.array() == expected.array()).all());  // to the bit
  }
  CHECK(indefinite > 200);  // both answers drawn often
}
