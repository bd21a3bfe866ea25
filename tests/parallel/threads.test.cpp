// The tests that run threads: evaluation and training give the same results with 1 and 2 threads,
// for each estimator. They are a file of their own so that the ThreadSanitizer build compiles
// only what it runs (scripts/run-sanitizers.sh).
#include <doctest/doctest.h>

#include <cmath>
#include <string>
#include <vector>

#include "hlmpc/hlmpc.hpp"
#include "hlmpc/io/policy_file.hpp"
#include "policy_fixtures.hpp"
#include "programs/solvers.hpp"  // the programs library's solvers, compiled once

namespace {

using Car = hlmpc::DynamicBicycle;
using Sc = hlmpc::LaneChangeScenario;
using hlmpc::Outcome;
using hlmpc_test::reactive_policy;
using hlmpc_test::small_policy;

}  // namespace

TEST_CASE("evaluation: same seed, same results, with 1 and 2 threads") {
  const auto settings = hlmpc::LaneChangeSettings::curriculum(3);
  const hlmpc::StructuredSolver<Car> solver(hlmpc::MpcProblem<Car>(
      Car{}, hlmpc::mpc_settings_for<hlmpc::LaneChangeScenario, Car>(settings)));
  hlmpc::EvaluationOptions o;
  o.trials = 6;
  o.seed = 21;
  o.threads = 1;
  const auto one =
      hlmpc::evaluate<hlmpc::LaneChangeScenario>(settings, solver, hlmpc::HumanExpert{}, o);
  o.threads = 2;
  const auto two =
      hlmpc::evaluate<hlmpc::LaneChangeScenario>(settings, solver, hlmpc::HumanExpert{}, o);
  REQUIRE(one.trials.size() == 6);
  REQUIRE(two.trials.size() == 6);
  for (int i = 0; i < 6; ++i) {
    CAPTURE(i);
    CHECK(one.trials[i].seed == two.trials[i].seed);
    CHECK(one.trials[i].outcome == two.trials[i].outcome);
    CHECK(one.trials[i].duration == two.trials[i].duration);
    CHECK(one.trials[i].steps == two.trials[i].steps);
    CHECK(one.trials[i].collision_steps == two.trials[i].collision_steps);
    CHECK(one.trials[i].converged_steps == two.trials[i].converged_steps);
    CHECK(one.trials[i].z == two.trials[i].z);
  }
  // A short evaluation's report is consistent.
  CHECK(one.count(Outcome::success) + one.count(Outcome::collision) + one.count(Outcome::timeout) ==
        6);
  const auto ci = one.ci95(Outcome::success);
  CHECK(ci(0) <= one.rate(Outcome::success));
  CHECK(ci(1) >= one.rate(Outcome::success));
  CHECK(one.steps() > 0);
  CHECK(one.solve_time_quantile(0.5) > 0);
  CHECK(one.mean_episode_time() > 0);
  // Different seeds give different scenarios (one trial shows it).
  o.seed = 22;
  o.trials = 1;
  const auto other =
      hlmpc::evaluate<hlmpc::LaneChangeScenario>(settings, solver, hlmpc::HumanExpert{}, o);
  CHECK(other.trials[0].z != one.trials[0].z);
}

TEST_CASE("curricula: stages, switching, and the optimiser state carried across") {
  const auto crl = hlmpc::crl_curriculum<Sc>({2, 1, 2});
  CHECK(crl.total_updates() == 5);
  CHECK(crl.stage_at(0) == 0);
  CHECK(crl.stage_at(1) == 0);
  CHECK(crl.stage_at(2) == 1);
  CHECK(crl.stage_at(3) == 2);
  CHECK_THROWS_AS(crl.stage_at(5), hlmpc::invalid_argument);
  CHECK(crl.stages[1].scenario.flow_speed_mean == 2.0);
  CHECK(hlmpc::rl_curriculum<Sc>().total_updates() == 300);

  hlmpc::Policy policy = small_policy(hlmpc::LayoutKind::augmented, 1);
  hlmpc::Adam adam(policy.network().parameters().size());
  hlmpc::TrainerOptions to;
  to.threads = 2;
  hlmpc::Trainer<Sc, hlmpc::StructuredSolver<Car>> trainer(
      hlmpc::StructuredSolver<Car>(
          hlmpc::MpcProblem<Car>(Car{}, hlmpc::mpc_settings_for<Sc, Car>(crl.stages[0].scenario))),
      to);
  std::vector<int> stages, rollouts;
  for (long u = 0; u < crl.total_updates(); ++u) {
    const int s = crl.stage_at(u);
    const auto rec = trainer.update(policy, adam, crl.stages[s], u, s);
    stages.push_back(rec.stage);
    rollouts.push_back(rec.rollouts);
    CHECK(std::isfinite(rec.reward));
    CHECK(rec.learning_rate == doctest::Approx(3e-4));
  }
  CHECK(stages == std::vector<int>{0, 0, 1, 2, 2});
  CHECK(rollouts == std::vector<int>{1, 1, 14, 14, 14});  // R_DV needs only the nominal rollout
  CHECK(adam.steps == 5);
}

TEST_CASE("training is deterministic: same seed, same policy bytes, with 1 and 2 threads") {
  const auto crl = hlmpc::crl_curriculum<Sc>({1, 1, 0});
  auto run = [&](int threads) {
    hlmpc::Policy policy = small_policy(hlmpc::LayoutKind::augmented, 11);
    hlmpc::Adam adam(policy.network().parameters().size());
    hlmpc::TrainerOptions to;
    to.threads = threads;
    to.seed = 5;
    hlmpc::Trainer<Sc, hlmpc::StructuredSolver<Car>> trainer(
        hlmpc::StructuredSolver<Car>(hlmpc::MpcProblem<Car>(
            Car{}, hlmpc::mpc_settings_for<Sc, Car>(crl.stages[0].scenario))),
        to);
    for (long u = 0; u < crl.total_updates(); ++u) {
      trainer.update(policy, adam, crl.stages[crl.stage_at(u)], u, crl.stage_at(u));
    }
    return hlmpc::policy_to_text({policy, adam, {}});
  };
  const std::string one = run(1), two = run(2);
  CHECK(one == two);
  CHECK(one != hlmpc::policy_to_text(
                   {small_policy(hlmpc::LayoutKind::augmented, 11), hlmpc::Adam(0), {}}));
}

TEST_CASE("training with the hlmpc preset is deterministic with 1 and 2 threads") {
  const auto crl = hlmpc::crl_curriculum<Sc>({1, 1, 0});
  const auto preset = hlmpc::LearnerPreset::hlmpc_default();
  const hlmpc::Normalisation n = hlmpc::Normalisation::of<Sc>(crl.stages[0].scenario, 200);
  auto run = [&](int threads) {
    hlmpc::Policy policy =
        hlmpc::Policy::create(hlmpc::LayoutKind::augmented, n, 11,
                              preset.output_map(hlmpc::LayoutKind::augmented), {16, 16});
    hlmpc::Adam adam(policy.network().parameters().size(), preset.adam);
    hlmpc::TrainerOptions to = preset.trainer;
    to.threads = threads;
    to.scenarios_per_update = 2;
    to.directions = 2;
    hlmpc::Trainer<Sc, hlmpc::ActiveSetSolver<Car>> trainer(
        hlmpc::ActiveSetSolver<Car>(hlmpc::MpcProblem<Car>(
            Car{}, hlmpc::mpc_settings_for<Sc, Car>(crl.stages[0].scenario))),
        to);
    int rollouts = 0;
    for (long u = 0; u < crl.total_updates(); ++u) {
      rollouts +=
          trainer.update(policy, adam, crl.stages[crl.stage_at(u)], u, crl.stage_at(u)).rollouts;
    }
    CHECK(rollouts == 2 * 1 + 2 * 5);  // C1: the nominal rollouts only; C2: 2 x (1 + 2 x 2)
    return hlmpc::policy_to_text({policy, adam, {}});
  };
  CHECK(run(1) == run(2));
}

namespace {

// One case per estimator, so that the sanitizer runs can give each its own shard.
void check_redeciding_training_is_deterministic(hlmpc::RedecisionEstimator estimator) {
  const auto crl = hlmpc::crl_curriculum<Sc>({0, 1, 0});
  auto run = [&](int threads) {
    hlmpc::Policy policy = reactive_policy(1.0, 11);
    const auto preset = hlmpc::LearnerPreset::hlmpc_default();
    hlmpc::Adam adam(policy.network().parameters().size(), preset.adam);
    hlmpc::TrainerOptions to = preset.trainer;
    to.threads = threads;
    to.scenarios_per_update = 4;
    to.directions = 1;
    to.redecision_estimator = estimator;
    to.parameter_std = 0.3;  // large enough to change this small network's outcomes
    // One decision perturbed per pair: large enough to change the outcome by itself.
    if (estimator == hlmpc::RedecisionEstimator::branch) to.perturbation_std = 3.0;
    hlmpc::Trainer<Sc, hlmpc::ActiveSetSolver<Car>> trainer(
        hlmpc::ActiveSetSolver<Car>(hlmpc::MpcProblem<Car>(
            Car{}, hlmpc::mpc_settings_for<Sc, Car>(crl.stages[1].scenario))),
        to);
    int rollouts = 0;
    for (long u = 0; u < crl.total_updates(); ++u) {
      const auto rec =
          trainer.update(policy, adam, crl.stages[crl.stage_at(u)], u, crl.stage_at(u));
      rollouts += rec.rollouts;
      CHECK(std::isfinite(rec.gradient_norm));
      CHECK(rec.gradient_norm > 0);  // the scenarios' outcomes differ: the ranks do too
    }
    CHECK(rollouts == 4 * 3);  // 4 scenarios x (nominal + one pair)
    return hlmpc::policy_to_text({policy, adam, {}});
  };
  const std::string one = run(1);
  CHECK(one == run(2));
  CHECK(one != hlmpc::policy_to_text({reactive_policy(1.0, 11), hlmpc::Adam(0), {}}));
}

}  // namespace

TEST_CASE("re-deciding training is deterministic with 1 and 2 threads: output estimator") {
  check_redeciding_training_is_deterministic(hlmpc::RedecisionEstimator::output);
}

TEST_CASE("re-deciding training is deterministic with 1 and 2 threads: parameter estimator") {
  check_redeciding_training_is_deterministic(hlmpc::RedecisionEstimator::parameter);
}

TEST_CASE("re-deciding training is deterministic with 1 and 2 threads: branch estimator") {
  check_redeciding_training_is_deterministic(hlmpc::RedecisionEstimator::branch);
}
