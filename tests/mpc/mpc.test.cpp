#include <doctest/doctest.h>

#include "../mpc_fixtures.hpp"

using hlmpc_test::Car;

TEST_CASE("time-Gaussian weight peaks at t_tra in absolute time") {
  hlmpc::TrackingTerm<Car> term;
  term.weight_max.setConstant(2.0);
  term.t_tra = 3.0;
  term.gamma = 1.0;
  CHECK(term.weight_at(3.0)(0) == doctest::Approx(2.0));
  CHECK(term.weight_at(4.0)(0) == doctest::Approx(2.0 * std::exp(-1.0)));
  hlmpc::MpcProblem<Car> problem;
  hlmpc::MpcInstance<Car> in;
  in.tracking = term;
  in.t = 1.0;  // re-solved one second later, stage 20 is at absolute time 3.0
  CHECK(problem.tracking_weight(in, 20)(0) == doctest::Approx(2.0));
  CHECK(problem.tracking_weight(in, problem.horizon())(0) == 0.0);  // no tracking at x_N
}

TEST_CASE("augmented layout: Hadamard scaling and clamped negative weights") {
  const hlmpc::MpcSettings<Car> settings;
  Eigen::VectorXd z(13);
  z << 1, 2, 3, 4, 5, 6, 2, -1, 0.5, -3, 1, 1, 2.5;
  const auto term = hlmpc::AugmentedLayout::tracking<Car>(z, settings);
  CHECK(term.reference(1) == 2.0);
  CHECK(term.weight_max(0) == doctest::Approx(200.0));  // 2 * Q_x[0] = 2 * 100
  CHECK(term.weight_max(1) == 0.0);                     // negative entry clamped
  CHECK(term.weight_max(3) == 0.0);
  CHECK(term.weight_max(2) == doctest::Approx(50.0));
  CHECK(term.t_tra == 2.5);
  CHECK(term.gamma == settings.gamma);
  Eigen::VectorXd bad = z;
  bad(4) = NAN;
  CHECK_THROWS_WITH_AS(hlmpc::AugmentedLayout::tracking<Car>(bad, settings),
                       doctest::Contains("z[4]"), hlmpc::invalid_argument);
  CHECK_THROWS_AS(hlmpc::AugmentedLayout::tracking<Car>(z.head(12), settings),
                  hlmpc::invalid_argument);
}

TEST_CASE("SE3 layout: fixed weights on the pose, gamma 10") {
  const hlmpc::MpcSettings<Car> settings;
  const Eigen::Vector4d z(55, 2.5, 0.1, 2.0);
  const auto term = hlmpc::Se3Layout::tracking<Car>(z, settings);
  CHECK(term.reference.head<3>() == z.head<3>());
  CHECK(term.weight_max(0) == 100.0);
  CHECK(term.weight_max(1) == 100.0);
  CHECK(term.weight_max(2) == 10.0);
  CHECK(term.weight_max.tail<3>().isZero());
  CHECK(term.gamma == 10.0);
  CHECK(term.t_tra == 2.0);
}

TEST_CASE("cost is J of Eq. 2 with the constant k = 0 terms and the road penalty") {
  hlmpc::MpcSettings<Car> settings;
  settings.horizon = 2;
  const hlmpc::MpcProblem<Car> problem(Car{}, settings);
  hlmpc::MpcInstance<Car> in;
  in.x0 << 0, 0, 0, 1, 0, 0;
  in.x_goal << 1, 0, 0, 1, 0, 0;
  in.u_prev << 1, 0;
  hlmpc::InputTrajectory<Car> u(2, 2);
  u << 0, 0, 0, 0;
  hlmpc::StateTrajectory<Car> x(6, 3);
  problem.rollout(in.x0, u, x);
  // x_k = (0.1 k, 0, 0, 1, 0, 0): state terms 100 (1 - 0.1 k)^2, rate term 0.1 * 1^2 at k = 0.
  const double expected = 100 * (1.0 + 0.81 + 0.64) + 0.1;
  CHECK(problem.cost(in, x, u) == doctest::Approx(expected));
  hlmpc::StateTrajectory<Car> outside = x;
  outside(1, 2) = 5.0;  // 1 m beyond p_y,max = 4 at stage 2
  CHECK(problem.cost(in, outside, u) ==
        doctest::Approx(expected + 100 * 25 + settings.road_penalty * 1.0));
  CHECK(problem.max_road_violation(outside) == doctest::Approx(1.0));
}

TEST_CASE("settings and instances are validated with the field named") {
  hlmpc::MpcSettings<Car> s;
  s.horizon = 0;
  CHECK_THROWS_WITH_AS(s.validate(), doctest::Contains("horizon"), hlmpc::invalid_argument);
  s = {};
  s.input_upper(1) = -1;
  CHECK_THROWS_WITH_AS(s.validate(), doctest::Contains("input_upper[1]"), hlmpc::invalid_argument);
  s = {};
  s.state_weight(3) = -1;
  CHECK_THROWS_WITH_AS(s.validate(), doctest::Contains("state_weight[3]"), hlmpc::invalid_argument);
  hlmpc::MpcInstance<Car> in;
  in.x0(2) = NAN;
  CHECK_THROWS_WITH_AS(in.validate(), doctest::Contains("x0[2]"), hlmpc::invalid_argument);
}

TEST_CASE("an actuation sets the rate bounds and the steering rate's weight, and nothing else") {
  hlmpc::MpcSettings<Car> custom;
  custom.input_rate_weight(0) = 3.0;  // the jerk's weight is the caller's
  custom.horizon = 20;
  const auto limited = hlmpc::with_actuation(custom, hlmpc::Actuation::rate_limited);
  CHECK(limited.input_rate_upper(0) == hlmpc::passenger_car_jerk);
  CHECK(limited.input_rate_lower(1) == -hlmpc::passenger_car_steering_rate);
  CHECK(limited.input_rate_weight(1) == hlmpc::passenger_car_steering_rate_weight);
  CHECK(limited.input_rate_weight(0) == 3.0);
  CHECK(limited.horizon == 20);
  // Back to the paper's from the rate-limited one (a JSON instance's "mpc": "paper" under
  // hlmpc-solve --mpc rate-limited): no bounds, and the paper's weight again.
  const auto paper = hlmpc::with_actuation(limited, hlmpc::Actuation::paper);
  const hlmpc::MpcSettings<Car> defaults;
  CHECK_FALSE(paper.has_input_rate_bounds());
  CHECK(paper.input_rate_weight(1) == defaults.input_rate_weight(1));
  CHECK(paper.input_rate_weight(0) == 3.0);
}
