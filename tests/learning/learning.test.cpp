// The learning components: MLP gradients, Adam, the finite-difference estimator, the policy's
// chain rule, policy files, and training progress (its determinism: parallel/threads.test.cpp).
#include <doctest/doctest.h>

#include <filesystem>
#include <fstream>
#include <sstream>

#include "hlmpc/hlmpc.hpp"
#include "hlmpc/io/policy_file.hpp"
#include "policy_fixtures.hpp"
#include "programs/solvers.hpp"  // the programs library's solvers, compiled once

namespace {

using Car = hlmpc::DynamicBicycle;

Eigen::VectorXd random_vector(Eigen::Index n, hlmpc::Random& r, double scale = 1.0) {
  Eigen::VectorXd v(n);
  for (Eigen::Index i = 0; i < n; ++i) v(i) = scale * r.normal();
  return v;
}

using hlmpc_test::small_policy;

std::string read_text(const std::filesystem::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

}  // namespace

TEST_CASE("MLP: the vector-Jacobian product matches central differences") {
  hlmpc::Mlp net({3, 5, 4, 6}, 0.01);
  net.initialise(3);
  hlmpc::Random r(5);
  for (int trial = 0; trial < 5; ++trial) {
    const Eigen::VectorXd x = random_vector(3, r, 2.0), dout = random_vector(6, r);
    hlmpc::Mlp::Tape tape;
    net.forward(x, tape);
    const Eigen::VectorXd g = net.vjp(tape, dout);
    Eigen::VectorXd fd(g.size());
    for (Eigen::Index i = 0; i < g.size(); ++i) {
      hlmpc::Mlp plus = net, minus = net;
      plus.parameters()(i) += 1e-6;
      minus.parameters()(i) -= 1e-6;
      const Eigen::VectorXd diff = plus.forward(x) - minus.forward(x);
      fd(i) = dout.dot(diff) / 2e-6;
    }
    CHECK((g - fd).cwiseAbs().maxCoeff() < 1e-6 * (1 + g.cwiseAbs().maxCoeff()));
  }
  CHECK(net.parameters().size() == 5 * 4 + 4 * 6 + 6 * 5);
  CHECK(net.weight(1).rows() == 4);
  CHECK(net.bias(2).size() == 6);
  // The default architecture of spec §5.
  const hlmpc::Mlp paper;
  CHECK(paper.parameters().size() == 128 * 11 + 3 * 128 * 129 + 13 * 129);
}

TEST_CASE("MLP: seeded initialisation in PyTorch's bounds, and input checks") {
  hlmpc::Mlp a({10, 128, 13}), b({10, 128, 13});
  a.initialise(1);
  b.initialise(1);
  CHECK(a.parameters() == b.parameters());
  CHECK(a.weight(0).cwiseAbs().maxCoeff() <= 1 / std::sqrt(10.0));
  CHECK(a.weight(1).cwiseAbs().maxCoeff() <= 1 / std::sqrt(128.0));
  b.initialise(2);
  CHECK(a.parameters() != b.parameters());
  CHECK_THROWS_AS(a.forward(Eigen::VectorXd::Zero(3)), hlmpc::invalid_argument);
}

TEST_CASE("Adam ascends a concave quadratic to its maximum") {
  hlmpc::AdamSettings s;
  s.learning_rate = 0.05;
  s.decay = 1.0;
  hlmpc::Adam adam(2, s);
  Eigen::VectorXd x(2);
  x << -2, 4;
  const Eigen::Vector2d target(3, -1);
  for (int k = 0; k < 2000; ++k) adam.ascend(x, -2 * (x - target));  // grad of -(x - t)^2
  CHECK((x - target).norm() < 1e-2);
  CHECK(adam.steps == 2000);
}

TEST_CASE("Adam: first step is the learning rate, decay every 32 updates, clipping at 10") {
  hlmpc::Adam adam(3);
  Eigen::VectorXd x = Eigen::VectorXd::Zero(3);
  Eigen::VectorXd g(3);
  g << 100, -0.001, 0;
  const double norm = adam.ascend(x, g);
  CHECK(norm == doctest::Approx(100.0));
  CHECK(x(0) == doctest::Approx(3e-4));  // |m_hat / sqrt(v_hat)| = 1
  CHECK(x(1) == doctest::Approx(-3e-4));
  CHECK(x(2) == 0.0);
  adam.steps = 31;
  CHECK(adam.learning_rate() == doctest::Approx(3e-4));
  adam.steps = 32;
  CHECK(adam.learning_rate() == doctest::Approx(3e-4 * 0.96));
  adam.steps = 64;
  CHECK(adam.learning_rate() == doctest::Approx(3e-4 * 0.96 * 0.96));
  Eigen::VectorXd bad = g;
  bad(1) = NAN;
  CHECK_THROWS_AS(adam.ascend(x, bad), hlmpc::invalid_argument);
}

TEST_CASE("the finite-difference estimator recovers a known gradient") {
  hlmpc::Random r(9);
  const Eigen::VectorXd a = random_vector(13, r), z = random_vector(13, r);
  Eigen::MatrixXd b = Eigen::MatrixXd::Random(13, 13);
  b = (b + b.transpose()).eval();
  const Eigen::VectorXd eps = hlmpc::perturbation_sizes(13, r);
  auto linear = [&](const Eigen::VectorXd& v) { return a.dot(v); };
  auto quadratic = [&](const Eigen::VectorXd& v) { return a.dot(v) + 0.5 * v.dot(b * v); };
  for (bool central : {false, true}) {
    CAPTURE(central);
    const auto points = hlmpc::finite_difference_points(z, eps, central);
    CHECK(points.size() == (central ? 27u : 14u));
    std::vector<double> rl, rq;
    for (const auto& p : points) {
      rl.push_back(linear(p));
      rq.push_back(quadratic(p));
    }
    CHECK((hlmpc::finite_difference_gradient(eps, rl, central) - a).norm() < 1e-9);
    const Eigen::VectorXd exact = a + b * z;
    const Eigen::VectorXd gq = hlmpc::finite_difference_gradient(eps, rq, central);
    if (central) {
      CHECK((gq - exact).norm() < 1e-9);  // exact for quadratics
    } else {
      // Forward differences are off by 0.5 * B_jj * eps_j.
      const Eigen::VectorXd bias = 0.5 * b.diagonal().cwiseProduct(eps);
      CHECK((gq - exact - bias).norm() < 1e-9);
    }
  }
}

TEST_CASE("policy gradient: the chain rule through the output map and the network") {
  for (auto layout : {hlmpc::LayoutKind::augmented, hlmpc::LayoutKind::se3}) {
    const hlmpc::Policy p = small_policy(layout, 4);
    hlmpc::LaneChangeScenario sc(hlmpc::LaneChangeSettings::curriculum(3), 8);
    const hlmpc::Observation o = hlmpc::observe(sc, sc.ego_start());
    hlmpc::Random r(2);
    const Eigen::VectorXd c = random_vector(hlmpc::decision_size(layout), r);
    hlmpc::Mlp::Tape tape;
    p.decide(o, tape);
    const Eigen::VectorXd g = p.gradient(tape, c);  // d(c . z)/d theta
    for (Eigen::Index i = 0; i < g.size(); i += 7) {
      hlmpc::Policy plus = p, minus = p;
      plus.network().parameters()(i) += 1e-6;
      minus.network().parameters()(i) -= 1e-6;
      const double fd = c.dot(plus.decide(o) - minus.decide(o)) / 2e-6;
      CHECK(std::abs(g(i) - fd) < 1e-7 + 1e-5 * std::abs(fd));
    }
  }
}

TEST_CASE("rewards: R_DV terms and R_LC") {
  hlmpc::Observation o = hlmpc::Observation::Zero();
  o(4) = 50;  // chance p_x
  Eigen::VectorXd z(13);
  z << 53, 5, 2, 0, 0, 0, 1, -2, 1, 1, -0.5, 1, 16;
  const hlmpc::RewardContext c{z, hlmpc::LayoutKind::augmented, o, {-4, 4}, nullptr};
  // -1*3 - 2*1 - 1*16 - 5*1 - 5*(2 - pi/2) - (2 + 0.5)
  const double expected = -3 - 2 - 16 - 5 - 5 * (2 - std::numbers::pi / 2) - 2.5;
  CHECK(hlmpc::decision_reward(c) == doctest::Approx(expected));
  const hlmpc::RewardContext::EpisodeSummary merged{hlmpc::Outcome::collision, true, 12.5, 6};
  const hlmpc::RewardContext lc{z, hlmpc::LayoutKind::augmented, o, {-4, 4}, &merged};
  CHECK(hlmpc::lane_change_reward(lc, 2.0) == doctest::Approx(100 - 25));
  CHECK_THROWS_AS(hlmpc::lane_change_reward(c, 2.0), hlmpc::invalid_argument);
  CHECK_FALSE(hlmpc::decision_vector_reward().needs_episode);
  CHECK(hlmpc::lane_change_reward_with(1.0).needs_episode);
}

TEST_CASE("policy files: round trip, and corrupted files rejected with a clear error") {
  namespace fs = std::filesystem;
  const fs::path dir = fs::temp_directory_path() / "hlmpc_policy_test";
  fs::create_directories(dir);
  hlmpc::Policy p = small_policy(hlmpc::LayoutKind::se3, 7);
  hlmpc::Adam adam(p.network().parameters().size());
  adam.ascend(p.network().parameters(), Eigen::VectorXd::Ones(p.network().parameters().size()));
  hlmpc::PolicyFile f{p, adam, {{"updates_done", 1}}};
  hlmpc::save_policy(dir / "p.json", f);
  const hlmpc::PolicyFile back = hlmpc::load_policy(dir / "p.json");
  CHECK(hlmpc::policy_to_text(back) == read_text(dir / "p.json"));
  CHECK(back.policy.layout() == hlmpc::LayoutKind::se3);
  CHECK(back.policy.network().parameters() == p.network().parameters());
  CHECK(back.optimiser.m == adam.m);
  CHECK(back.optimiser.steps == 1);
  hlmpc::LaneChangeScenario sc(hlmpc::LaneChangeSettings::curriculum(3), 1);
  const auto o = hlmpc::observe(sc, sc.ego_start());
  CHECK(back.policy.decide(o) == p.decide(o));

  const std::string text = read_text(dir / "p.json");
  auto rejects = [&](std::string bad, const char* what) {
    CAPTURE(what);
    CHECK_THROWS_WITH_AS(hlmpc::parse_policy(bad, "bad.json"), doctest::Contains(what),
                         hlmpc::invalid_argument);
  };
  {  // a changed digit in the parameters
    std::string bad = text;
    const auto at = bad.find("\"parameters\":[") + 20;
    bad[at] = bad[at] == '1' ? '2' : '1';
    rejects(bad, "checksum");
  }
  rejects(text.substr(0, text.size() / 2), "JSON");
  rejects("[]", "document");
  rejects("{\"format\":\"other\"}", "format");
  {  // consistent checksum but a wrong version / layout / size: rebuild the checksum
    auto rebuild = [](nlohmann::json j) {
      j.erase("checksum");
      j["checksum"] = hlmpc::detail::fnv1a_hex(j.dump());
      return j.dump();
    };
    nlohmann::json j = nlohmann::json::parse(text);
    j["version"] = 4;
    rejects(rebuild(j), "version");
    j = nlohmann::json::parse(text);
    j["layout"] = "polar";
    rejects(rebuild(j), "layout");
    j = nlohmann::json::parse(text);
    j["parameters"].erase(0);
    rejects(rebuild(j), "parameters");
    j = nlohmann::json::parse(text);
    j["normalisation"]["scale"][3] = 0.0;
    rejects(rebuild(j), "normalisation.scale[3]");
    j = nlohmann::json::parse(text);
    j["optimiser"].erase("m");
    rejects(rebuild(j), "optimiser.m");
    j = nlohmann::json::parse(text);
    j["architecture"]["sizes"][1] = -3;
    rejects(rebuild(j), "architecture.sizes[1]");
  }
  CHECK_THROWS_AS(hlmpc::load_policy(dir / "missing.json"), std::runtime_error);
  fs::remove_all(dir);
}

TEST_CASE("a short curriculum-1 run improves R_DV") {
  using Sc = hlmpc::LaneChangeScenario;
  const auto settings = hlmpc::LaneChangeSettings::curriculum(1);
  hlmpc::Policy policy = small_policy(hlmpc::LayoutKind::augmented, 2);
  hlmpc::AdamSettings as;
  as.learning_rate = 3e-3;  // a small network learns faster with a larger step
  hlmpc::Adam adam(policy.network().parameters().size(), as);
  hlmpc::TrainerOptions to;
  to.nominal_rollout_always = false;  // R_DV needs no rollout
  hlmpc::Trainer<Sc, hlmpc::StructuredSolver<Car>> trainer(
      hlmpc::StructuredSolver<Car>(
          hlmpc::MpcProblem<Car>(Car{}, hlmpc::mpc_settings_for<Sc, Car>(settings))),
      to);
  const hlmpc::TrainingStage<Sc> stage{"C1", settings, hlmpc::decision_vector_reward(), 200};
  auto mean_reward = [&] {
    double sum = 0;
    for (int i = 0; i < 100; ++i) {
      Sc sc(settings, 100000 + i);
      const auto o = hlmpc::observe(sc, sc.ego_start());
      const Eigen::VectorXd z = policy.decide(o);
      sum += hlmpc::decision_reward({z, policy.layout(), o, {-4, 4}, nullptr});
    }
    return sum / 100;
  };
  const double before = mean_reward();
  for (long u = 0; u < 300; ++u) trainer.update(policy, adam, stage, u);
  const double after = mean_reward();
  MESSAGE("R_DV on 100 held-out scenarios: " << before << " -> " << after);
  CHECK(after > before + 0.5 * std::abs(before));
}

TEST_CASE("the antithetic estimator recovers a linear gradient, and ranks are centred") {
  hlmpc::Random r(4);
  const Eigen::VectorXd a = random_vector(13, r), x = random_vector(13, r);
  // 13 independent directions span the space, so a linear reward is recovered through the
  // directions' sample covariance: g = D D' a / K.
  const Eigen::MatrixXd d = hlmpc::random_directions(13, 40, r);
  const auto points = hlmpc::antithetic_points(x, d, 0.3);
  REQUIRE(points.size() == 81u);
  CHECK((points[1] - x - 0.3 * d.col(0)).norm() < 1e-12);
  CHECK((points[41] - x + 0.3 * d.col(0)).norm() < 1e-12);
  std::vector<double> rewards;
  for (const auto& p : points) rewards.push_back(a.dot(p));
  const Eigen::VectorXd g = hlmpc::antithetic_gradient(d, 0.3, rewards);
  CHECK((g - d * d.transpose() * a / 40.0).norm() < 1e-9);
  // A curvature does not bias it: the antithetic pair cancels the even part.
  std::vector<double> with_curvature;
  for (const auto& p : points) with_curvature.push_back(a.dot(p) + 5 * p.squaredNorm());
  const Eigen::VectorXd gc = hlmpc::antithetic_gradient(d, 0.3, with_curvature);
  CHECK((gc - d * d.transpose() * (a + 10 * x) / 40.0).norm() < 1e-8);
  CHECK_THROWS_AS(hlmpc::antithetic_gradient(d, 0.3, {1.0, 2.0}), hlmpc::invalid_argument);
  CHECK_THROWS_AS(hlmpc::antithetic_points(x, d, 0.0), hlmpc::invalid_argument);

  const auto ranks = hlmpc::centred_ranks({100, -3000, 100, 0, -5});
  CHECK(ranks == std::vector<double>{0.375, -0.5, 0.375, 0.0, -0.25});
  CHECK(hlmpc::centred_ranks({7}) == std::vector<double>{0.0});
}

TEST_CASE("the relative output map: anchored to the scene, log-scale weights, exact derivative") {
  const hlmpc::OutputMap m = hlmpc::OutputMap::relative(hlmpc::LayoutKind::augmented);
  CHECK_FALSE(m.affine());
  CHECK(hlmpc::OutputMap::paper(hlmpc::LayoutKind::augmented).affine());
  hlmpc::LaneChangeScenario sc(hlmpc::LaneChangeSettings::curriculum(3), 12);
  const hlmpc::Observation o = hlmpc::observe(sc, sc.ego_start());
  const Eigen::VectorXd zero = Eigen::VectorXd::Zero(13);
  const Eigen::VectorXd z = m.apply(zero, o);
  CHECK(z(0) == doctest::Approx(o(4) + 5));  // 5 m ahead of the gap's centre
  CHECK(z(1) == doctest::Approx(o(1)));      // in the ego's lane
  CHECK(z(7) == doctest::Approx(std::exp(2.0)));
  hlmpc::Random r(3);
  const Eigen::VectorXd y = random_vector(13, r);
  const Eigen::VectorXd d = m.derivative(y);
  for (int i = 0; i < 13; ++i) {
    Eigen::VectorXd plus = y, minus = y;
    plus(i) += 1e-6;
    minus(i) -= 1e-6;
    const double fd = (m.apply(plus, o)(i) - m.apply(minus, o)(i)) / 2e-6;
    CHECK(d(i) == doctest::Approx(fd).epsilon(1e-6));
  }
  // Far past the clamp the weight stops growing (no overflow) and its derivative is 0.
  Eigen::VectorXd huge = zero;
  huge(7) = 1e6;
  CHECK(std::isfinite(m.apply(huge, o)(7)));
  CHECK(m.derivative(huge)(7) == 0.0);
  hlmpc::OutputMap bad = m;
  bad.anchor[3] = 10;
  CHECK_THROWS_WITH_AS(bad.validate(13), doctest::Contains("output_map.anchor[3] = 10"),
                       hlmpc::invalid_argument);
  bad = m;
  bad.anchor[7] = 4;
  CHECK_THROWS_WITH_AS(bad.validate(13), doctest::Contains("cannot be anchored"),
                       hlmpc::invalid_argument);
}

TEST_CASE("policy files keep the relative output map, and version-1 files still load") {
  namespace fs = std::filesystem;
  const hlmpc::Normalisation n = hlmpc::Normalisation::of<hlmpc::LaneChangeScenario>(
      hlmpc::LaneChangeSettings::curriculum(3), 200);
  const hlmpc::Policy p =
      hlmpc::Policy::create(hlmpc::LayoutKind::augmented, n, 3,
                            hlmpc::OutputMap::relative(hlmpc::LayoutKind::augmented), {8});
  const std::string text = hlmpc::policy_to_text(
      {p, hlmpc::Adam(p.network().parameters().size()), nlohmann::json::object()});
  const hlmpc::PolicyFile back = hlmpc::parse_policy(text);
  CHECK(back.policy.output_map().anchor == p.output_map().anchor);
  CHECK(back.policy.output_map().exponential == p.output_map().exponential);
  hlmpc::LaneChangeScenario sc(hlmpc::LaneChangeSettings::curriculum(3), 5);
  const hlmpc::Observation o = hlmpc::observe(sc, sc.ego_start());
  CHECK(back.policy.decide(o) == p.decide(o));
  // A version-1 file (affine map, no anchor or exponential keys) reads as the paper's map.
  const hlmpc::Policy affine = hlmpc::Policy::create(hlmpc::LayoutKind::augmented, n, 3, {8});
  auto j = nlohmann::json::parse(hlmpc::policy_to_text(
      {affine, hlmpc::Adam(affine.network().parameters().size()), nlohmann::json::object()}));
  j.erase("checksum");
  j["version"] = 1;
  j["output_map"].erase("anchor");
  j["output_map"].erase("exponential");
  j["checksum"] = hlmpc::detail::fnv1a_hex(j.dump());
  const hlmpc::PolicyFile v1 = hlmpc::parse_policy(j.dump());
  CHECK(v1.policy.output_map().affine());
  CHECK(v1.policy.decide(o) == affine.decide(o));
  // An anchor past int's range is rejected, not truncated into a valid feature.
  auto wide = nlohmann::json::parse(text);
  wide.erase("checksum");
  wide["output_map"]["anchor"][0] = 4294967300LL;
  wide["checksum"] = hlmpc::detail::fnv1a_hex(wide.dump());
  CHECK_THROWS_WITH_AS(hlmpc::parse_policy(wide.dump()), doctest::Contains("output_map.anchor[0]"),
                       hlmpc::invalid_argument);
  // A version-2 file without them is incomplete.
  j["version"] = 2;
  j.erase("checksum");
  j["checksum"] = hlmpc::detail::fnv1a_hex(j.dump());
  CHECK_THROWS_WITH_AS(hlmpc::parse_policy(j.dump()), doctest::Contains("output_map.anchor"),
                       hlmpc::invalid_argument);
}

TEST_CASE("policy gradient through the relative output map and the output-space gradient") {
  const hlmpc::Normalisation n = hlmpc::Normalisation::of<hlmpc::LaneChangeScenario>(
      hlmpc::LaneChangeSettings::curriculum(3), 200);
  const hlmpc::Policy p =
      hlmpc::Policy::create(hlmpc::LayoutKind::augmented, n, 6,
                            hlmpc::OutputMap::relative(hlmpc::LayoutKind::augmented), {16, 16});
  hlmpc::LaneChangeScenario sc(hlmpc::LaneChangeSettings::curriculum(3), 8);
  const hlmpc::Observation o = hlmpc::observe(sc, sc.ego_start());
  hlmpc::Random r(2);
  const Eigen::VectorXd c = random_vector(13, r);
  hlmpc::Mlp::Tape tape;
  p.decide(o, tape);
  const Eigen::VectorXd g = p.gradient(tape, c);          // d(c . z)/d theta
  const Eigen::VectorXd gy = p.output_gradient(tape, c);  // d(c . y)/d theta
  for (Eigen::Index i = 0; i < g.size(); i += 11) {
    hlmpc::Policy plus = p, minus = p;
    plus.network().parameters()(i) += 1e-6;
    minus.network().parameters()(i) -= 1e-6;
    const double fd = c.dot(plus.decide(o) - minus.decide(o)) / 2e-6;
    CHECK(std::abs(g(i) - fd) < 1e-6 + 1e-5 * std::abs(fd));
    const double fdy =
        c.dot(plus.network().forward(n.apply(o)) - minus.network().forward(n.apply(o))) / 2e-6;
    CHECK(std::abs(gy(i) - fdy) < 1e-7 + 1e-5 * std::abs(fdy));
  }
}

TEST_CASE("the presets: paper is spec §5 exactly, hlmpc is the stronger default") {
  const auto paper = hlmpc::LearnerPreset::named("paper");
  CHECK(paper.trainer.estimator == hlmpc::GradientEstimator::coordinate);
  CHECK(paper.trainer.space == hlmpc::PerturbationSpace::decision);
  CHECK(paper.trainer.scenarios_per_update == 1);
  CHECK(paper.trainer.perturbation_std == 1.0);
  CHECK_FALSE(paper.trainer.rank_shaping);
  CHECK(paper.adam.learning_rate == 3e-4);
  CHECK(paper.adam.decay_every == 32);
  CHECK(paper.crl_updates == std::vector<int>{100, 100, 100});
  CHECK(paper.rl_updates == 300);
  CHECK(paper.output_map(hlmpc::LayoutKind::augmented).affine());
  CHECK_FALSE(paper.trainer.episode.moving_goal);  // spec §2's goal
  const auto ours = hlmpc::LearnerPreset::named("hlmpc");
  CHECK(ours.trainer.estimator == hlmpc::GradientEstimator::antithetic);
  CHECK(ours.trainer.episode.moving_goal);
  CHECK_FALSE(hlmpc::TrainerOptions::hlmpc_default().episode.moving_goal);  // the library's stays
  CHECK_FALSE(ours.output_map(hlmpc::LayoutKind::se3).affine());
  CHECK_THROWS_WITH_AS(hlmpc::LearnerPreset::named("fast"), doctest::Contains("\"fast\""),
                       hlmpc::invalid_argument);
  hlmpc::TrainerOptions bad = ours.trainer;
  bad.directions = 0;
  CHECK_THROWS_WITH_AS(bad.validate(), doctest::Contains("directions = 0"),
                       hlmpc::invalid_argument);
  bad = ours.trainer;
  bad.central_differences = true;
  CHECK_THROWS_AS(bad.validate(), hlmpc::invalid_argument);
}

TEST_CASE(
    "decision search: finds a successful z for an easy scenario, none for an impossible one") {
  using Sc = hlmpc::LaneChangeScenario;
  auto settings = hlmpc::LaneChangeSettings::curriculum(1);  // a static gap
  const hlmpc::MpcProblem<Car> problem(Car{}, hlmpc::mpc_settings_for<Sc, Car>(settings));
  hlmpc::ActiveSetSolver<Car> solver(problem);
  hlmpc::MpcController<hlmpc::ActiveSetSolver<Car>> controller(solver);
  const auto map = hlmpc::OutputMap::relative(hlmpc::LayoutKind::augmented);
  hlmpc::DecisionSearchOptions options;
  options.population = 8;
  options.budget = 48;
  const auto easy =
      hlmpc::search_decision<hlmpc::AugmentedLayout, Sc>(settings, 3, controller, map, options, 1);
  CHECK(easy.found);
  CHECK(easy.best_outcome == hlmpc::Outcome::success);
  CHECK(easy.episodes <= options.budget);
  // Replaying the z found succeeds again: the search reports what it saw.
  Sc replay(settings, 3);
  const auto ep = hlmpc::run_episode(
      replay, controller, hlmpc::AugmentedLayout::tracking<Car>(easy.z, problem.settings()));
  CHECK(ep.outcome == hlmpc::Outcome::success);
  // A gap shorter than the car: no z can merge without a contact.
  settings.gap_length = 3.0;
  options.budget = 12;
  const auto impossible =
      hlmpc::search_decision<hlmpc::AugmentedLayout, Sc>(settings, 3, controller, map, options, 1);
  CHECK_FALSE(impossible.found);
  CHECK(impossible.episodes == 12);
  CHECK(impossible.best_outcome != hlmpc::Outcome::success);
  options.budget = 0;
  auto search = [&] {
    return hlmpc::search_decision<hlmpc::AugmentedLayout, Sc>(settings, 3, controller, map, options,
                                                              1);
  };
  CHECK_THROWS_WITH_AS(search(), doctest::Contains("budget = 0"), hlmpc::invalid_argument);
}

TEST_CASE("policy files without the optimiser state: smaller, same decisions, clear load errors") {
  namespace fs = std::filesystem;
  const hlmpc::Normalisation n = hlmpc::Normalisation::of<hlmpc::LaneChangeScenario>(
      hlmpc::LaneChangeSettings::curriculum(3), 200);
  const hlmpc::Policy p =
      hlmpc::Policy::create(hlmpc::LayoutKind::augmented, n, 4,
                            hlmpc::OutputMap::relative(hlmpc::LayoutKind::augmented), {16, 16});
  hlmpc::Adam adam(p.network().parameters().size());
  adam.steps = 7;
  adam.m.setRandom();  // full-precision numbers, like a trained state
  adam.v = adam.m.cwiseAbs();
  const hlmpc::PolicyFile full{p, adam, nlohmann::json{{"seed", 1}}};
  hlmpc::PolicyFile bare = full;
  bare.has_optimiser = false;
  const std::string with = hlmpc::policy_to_text(full), without = hlmpc::policy_to_text(bare);
  CHECK(without.size() < with.size() / 2);
  CHECK(nlohmann::json::parse(without).count("optimiser") == 0);
  const hlmpc::PolicyFile back = hlmpc::parse_policy(without);
  CHECK_FALSE(back.has_optimiser);
  CHECK(back.optimiser.steps == 0);
  CHECK((back.optimiser.m.array() == 0).all());
  CHECK(back.training == full.training);
  CHECK(back.policy.network().parameters() == p.network().parameters());
  hlmpc::LaneChangeScenario sc(hlmpc::LaneChangeSettings::curriculum(3), 9);
  const hlmpc::Observation o = hlmpc::observe(sc, sc.ego_start());
  CHECK(back.policy.decide(o) == p.decide(o));
  const hlmpc::PolicyFile kept = hlmpc::parse_policy(with);
  CHECK(kept.has_optimiser);
  CHECK(kept.optimiser.steps == 7);

  // Paths that are not a policy file say what they are.
  const fs::path dir = fs::temp_directory_path() / "hlmpc_policy_paths_test";
  fs::create_directories(dir);
  std::ofstream(dir / "empty.json").close();
  CHECK_THROWS_WITH_AS(hlmpc::load_policy(dir), doctest::Contains("is a directory"),
                       std::runtime_error);
  CHECK_THROWS_WITH_AS(hlmpc::load_policy(dir / "empty.json"), doctest::Contains("is empty"),
                       std::runtime_error);
  CHECK_THROWS_WITH_AS(hlmpc::load_policy(dir / "missing.json"),
                       doctest::Contains("does not exist"), std::runtime_error);
  hlmpc::save_policy_without_optimiser(dir / "bare.json", full);
  CHECK_FALSE(hlmpc::load_policy(dir / "bare.json").has_optimiser);
  fs::remove_all(dir);
}
