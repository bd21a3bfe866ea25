// Re-deciding during the episode: the decision schedule, the runner's decisions, the
// time-to-go tracking time, the ego observation frame, policy files of version 3, and the
// decision environment (the re-deciding trainer's determinism: parallel/threads.test.cpp).
#include <doctest/doctest.h>

#include <cmath>
#include <vector>

#include "hlmpc/hlmpc.hpp"
#include "hlmpc/io/policy_file.hpp"
#include "policy_fixtures.hpp"
#include "programs/solvers.hpp"  // the programs library's solvers, compiled once

namespace {

using Car = hlmpc::DynamicBicycle;
using Sc = hlmpc::LaneChangeScenario;

hlmpc::MpcProblem<Car> problem_for(const hlmpc::LaneChangeSettings& s) {
  return hlmpc::MpcProblem<Car>(Car{}, hlmpc::mpc_settings_for<Sc, Car>(s));
}

using hlmpc_test::reactive_policy;

}  // namespace

TEST_CASE("the runner decides at t = 0 and every period; once equals a fixed tracking term") {
  const auto settings = hlmpc::LaneChangeSettings::curriculum(3);
  const auto problem = problem_for(settings);
  hlmpc::ActiveSetSolver<Car> solver(problem);
  hlmpc::MpcController<hlmpc::ActiveSetSolver<Car>> controller(solver);
  const hlmpc::HumanExpert expert;
  Sc first(settings, 21);
  const Eigen::VectorXd z = expert.decide(hlmpc::observe(first, first.ego_start()));
  const auto fixed = hlmpc::AugmentedLayout::tracking<Car>(z, problem.settings());
  const auto a = hlmpc::run_episode(first, controller, fixed);
  CHECK(a.decisions == 1);

  // The same z from a decision function that is asked once: the same episode, bit for bit.
  Sc second(settings, 21);
  std::vector<double> times;
  auto decide = [&](const hlmpc::Observation& o, double t) {
    times.push_back(t);
    return hlmpc::decision_tracking<hlmpc::AugmentedLayout, Car>(expert.decide(o),
                                                                 problem.settings(), t);
  };
  const auto b = hlmpc::run_episode(second, controller, decide);
  CHECK(times == std::vector<double>{0.0});
  CHECK(b.outcome == a.outcome);
  CHECK(b.steps == a.steps);
  CHECK(b.final_state == a.final_state);

  // Every 0.5 s: a decision at 0, 0.5, 1.0, ... while the episode runs, from the current scene.
  Sc third(settings, 21);
  times.clear();
  std::vector<double> ego_x;
  auto every = [&](const hlmpc::Observation& o, double t) {
    times.push_back(t);
    ego_x.push_back(o(0));
    return fixed;
  };
  hlmpc::EpisodeOptions options;
  options.decision_period = 0.5;
  const auto c = hlmpc::run_episode(third, controller, every, options);
  CHECK(c.decisions == static_cast<int>(times.size()));
  CHECK(c.decisions == static_cast<int>(std::ceil(c.steps / 5.0)));
  for (std::size_t i = 0; i < times.size(); ++i) CHECK(times[i] == doctest::Approx(0.5 * i));
  REQUIRE(ego_x.size() >= 2);
  CHECK(ego_x[1] > ego_x[0]);  // the observation follows the ego
  // A fixed tracking term held by re-deciding to itself: the same episode as deciding once.
  CHECK(c.final_state == a.final_state);
}

TEST_CASE("bad decision periods are refused with a message") {
  const auto settings = hlmpc::LaneChangeSettings::curriculum(3);
  const auto problem = problem_for(settings);
  hlmpc::StructuredSolver<Car> solver(problem);
  hlmpc::MpcController<hlmpc::StructuredSolver<Car>> controller(solver);
  for (double bad : {0.0, -1.0, std::nan("")}) {
    Sc sc(settings, 1);
    hlmpc::EpisodeOptions options;
    options.decision_period = bad;
    auto decide = [](const hlmpc::Observation&, double) { return hlmpc::TrackingTerm<Car>{}; };
    CHECK_THROWS_WITH_AS(hlmpc::run_episode(sc, controller, decide, options),
                         doctest::Contains("decision_period"), hlmpc::invalid_argument);
    hlmpc::EvaluationOptions eo;
    eo.trials = 1;
    eo.episode.decision_period = bad;
    CHECK_THROWS_WITH_AS(hlmpc::evaluate<Sc>(settings, solver, hlmpc::HumanExpert{}, eo),
                         doctest::Contains("decision_period"), hlmpc::invalid_argument);
    hlmpc::Policy p = reactive_policy(0.5, 1);
    CHECK_THROWS_AS(p.set_schedule({bad, hlmpc::ObservationFrame::ego}), hlmpc::invalid_argument);
  }
}

TEST_CASE("a re-decided z counts its tracking time from the decision") {
  const auto settings = hlmpc::MpcSettings<Car>{};
  Eigen::VectorXd z = hlmpc::HumanExpert{}.decide(hlmpc::Observation::Zero());
  const auto at0 = hlmpc::decision_tracking<hlmpc::AugmentedLayout, Car>(z, settings, 0.0);
  const auto at3 = hlmpc::decision_tracking<hlmpc::AugmentedLayout, Car>(z, settings, 3.0);
  CHECK(at0.t_tra == z(12));
  CHECK(at3.t_tra == doctest::Approx(3.0 + z(12)));
  CHECK(at3.reference == at0.reference);
  CHECK(at3.weight_max == at0.weight_max);
}

TEST_CASE("the ego frame: positions from the ego, the time in place of its p_x") {
  Sc sc(hlmpc::LaneChangeSettings::curriculum(3), 4);
  const hlmpc::Observation o = hlmpc::observe(sc, sc.ego_start());
  CHECK(hlmpc::features(o, 2.0, hlmpc::ObservationFrame::absolute) == o);
  const hlmpc::Observation f = hlmpc::features(o, 2.0, hlmpc::ObservationFrame::ego);
  CHECK(f(0) == 2.0);
  CHECK(f(4) == doctest::Approx(o(4) - o(0)));
  CHECK(f(7) == doctest::Approx(o(7) - o(0)));
  CHECK(f.segment<3>(1) == o.segment<3>(1));
  const auto n = hlmpc::Normalisation::of<Sc>(hlmpc::LaneChangeSettings::curriculum(3), 200,
                                              hlmpc::ObservationFrame::ego);
  CHECK(n.mean(0) == doctest::Approx(7.5));  // a time uniform over the 15 s episode
  CHECK(n.scale(0) == doctest::Approx(15.0 / std::sqrt(12.0)));
  // The reactive map puts p_y in the road's frame, not at the ego's current p_y.
  const auto m = hlmpc::OutputMap::reactive(hlmpc::LayoutKind::augmented, -2.5);
  hlmpc::Observation shifted = o;
  shifted(1) = 1.0;
  const Eigen::VectorXd zero = Eigen::VectorXd::Zero(13);
  CHECK(m.apply(zero, shifted)(1) == -2.5);
  CHECK(m.apply(zero, shifted)(0) == doctest::Approx(o(4) + 5));
  // Its tracking time is time-to-go: the network names the episode time 2.5 s at y = 0.
  CHECK(m.apply(zero, o, 0.0)(12) == doctest::Approx(2.5));
  CHECK(m.apply(zero, o, 1.0)(12) == doctest::Approx(1.5));
  CHECK(m.derivative(zero)(12) == doctest::Approx(1.5));
  // Absolute v_x,ref by default; with speed_from_gap it moves with the gap's speed.
  CHECK(m.apply(zero, o)(3) == 6.0);
  const auto g = hlmpc::OutputMap::reactive(hlmpc::LayoutKind::augmented, -2.5, true);
  hlmpc::Observation faster = o;
  faster(6) = o(6) + 1.5;
  CHECK(g.apply(zero, o)(3) == doctest::Approx(o(6)));
  CHECK(g.apply(zero, faster)(3) == doctest::Approx(o(6) + 1.5));
  CHECK(g.derivative(zero)(3) == doctest::Approx(3.0));
  CHECK(g.apply(zero, o)(0) == m.apply(zero, o)(0));
}

TEST_CASE("policy files of version 3 keep the schedule; versions 1 and 2 decide once") {
  const hlmpc::Policy p = reactive_policy(0.5, 3);
  const std::string text = hlmpc::policy_to_text(
      {p, hlmpc::Adam(p.network().parameters().size()), nlohmann::json::object()});
  const hlmpc::PolicyFile back = hlmpc::parse_policy(text);
  CHECK(back.policy.schedule() == p.schedule());
  CHECK(back.policy.output_map().countdown == p.output_map().countdown);
  Sc sc(hlmpc::LaneChangeSettings::curriculum(3), 5);
  const hlmpc::Observation o = hlmpc::observe(sc, sc.ego_start());
  CHECK(back.policy.decide(o, 4.0) == p.decide(o, 4.0));
  CHECK(p.decide(o, 4.0) != p.decide(o, 0.0));  // the time is an input

  auto rebuild = [](nlohmann::json j) {
    j.erase("checksum");
    j["checksum"] = hlmpc::detail::fnv1a_hex(j.dump());
    return j.dump();
  };
  auto j = nlohmann::json::parse(text);
  j["version"] = 2;
  j.erase("decision");
  j["output_map"].erase("countdown");
  const hlmpc::PolicyFile v2 = hlmpc::parse_policy(rebuild(j));
  CHECK(v2.policy.schedule() == hlmpc::DecisionSchedule::once());
  j = nlohmann::json::parse(text);
  j["decision"]["period"] = -0.5;
  CHECK_THROWS_WITH_AS(hlmpc::parse_policy(rebuild(j)), doctest::Contains("decision.period"),
                       hlmpc::invalid_argument);
  j["decision"]["period"] = "often";
  CHECK_THROWS_WITH_AS(hlmpc::parse_policy(rebuild(j)), doctest::Contains("decision.period"),
                       hlmpc::invalid_argument);
  j = nlohmann::json::parse(text);
  j["decision"]["observation_frame"] = "gap";
  CHECK_THROWS_WITH_AS(hlmpc::parse_policy(rebuild(j)),
                       doctest::Contains("decision.observation_frame"), hlmpc::invalid_argument);
  j = nlohmann::json::parse(text);
  j.erase("decision");
  CHECK_THROWS_WITH_AS(hlmpc::parse_policy(rebuild(j)), doctest::Contains("decision"),
                       hlmpc::invalid_argument);
}

TEST_CASE("the decision environment: a policy's episode step by step is run_episode's") {
  const auto settings = hlmpc::LaneChangeSettings::curriculum(3);
  const auto problem = problem_for(settings);
  const hlmpc::ActiveSetSolver<Car> solver(problem);
  const hlmpc::Policy policy = reactive_policy(0.5, 7);
  hlmpc::DecisionEnvironmentOptions options;
  options.decision_period = 0.5;
  hlmpc::DecisionEnvironment<Sc, hlmpc::ActiveSetSolver<Car>> env(settings, solver, options);
  for (std::uint64_t seed : {hlmpc::trial_seed(9, 0), hlmpc::trial_seed(9, 1)}) {
    hlmpc::TimedObservation o = env.reset(seed);
    CHECK(o(10) == 0.0);
    double reward = 0;
    int decisions = 0;
    hlmpc::DecisionStep s;
    while (!(s.terminated || s.truncated)) {
      s = env.step(policy.decide(o.head<10>(), o(10)));
      reward += s.reward;
      ++decisions;
      o = s.observation;
    }
    CHECK_THROWS_WITH_AS(env.step(Eigen::VectorXd::Zero(13)), doctest::Contains("ended"),
                         hlmpc::invalid_argument);
    const auto& stepped = env.episode();

    hlmpc::ActiveSetSolver<Car> own(problem);
    hlmpc::MpcController<hlmpc::ActiveSetSolver<Car>> controller(own);
    Sc sc(settings, seed);
    hlmpc::EpisodeOptions eo;
    eo.decision_period = 0.5;
    auto decide = [&](const hlmpc::Observation& obs, double t) {
      return hlmpc::decision_tracking<hlmpc::AugmentedLayout, Car>(policy.decide(obs, t),
                                                                   problem.settings(), t);
    };
    const auto direct = hlmpc::run_episode(sc, controller, decide, eo);
    CHECK(stepped.outcome == direct.outcome);
    CHECK(s.outcome == direct.outcome);
    CHECK(stepped.steps == direct.steps);
    CHECK(stepped.decisions == direct.decisions);
    CHECK(decisions == direct.decisions);
    CHECK(stepped.final_state == direct.final_state);
    CHECK(s.terminated == direct.merged);
    const double r_lc = (direct.merged ? 100.0 : 0.0) - 2.0 * direct.collision_speed_sq;
    CHECK(reward == doctest::Approx(r_lc).epsilon(1e-12));
  }
  hlmpc::DecisionEnvironment<Sc, hlmpc::ActiveSetSolver<Car>> fresh(settings, solver, options);
  CHECK_THROWS_WITH_AS(fresh.step(Eigen::VectorXd::Zero(13)), doctest::Contains("reset"),
                       hlmpc::invalid_argument);
  fresh.reset(1);
  CHECK_THROWS_WITH_AS(fresh.step(Eigen::VectorXd::Zero(12)), doctest::Contains("z.size()"),
                       hlmpc::invalid_argument);
  options.decision_period = 0;
  CHECK_THROWS_WITH_AS(
      (hlmpc::DecisionEnvironment<Sc, hlmpc::ActiveSetSolver<Car>>(settings, solver, options)),
      doctest::Contains("decision_period"), hlmpc::invalid_argument);
}
