// The Python module's closed-loop worlds (environments.hpp).
#include "programs/environments.hpp"

#include <cmath>
#include <stdexcept>
#include <string>
#include <type_traits>

#include "hlmpc/closed_loop/controller.hpp"
#include "hlmpc/learning/rewards.hpp"

namespace programs {

namespace {

template <class Sc, class S>
class DecisionEnvironmentOf final : public AnyDecisionEnvironment {
 public:
  DecisionEnvironmentOf(const typename Sc::Settings& settings, const S& solver,
                        const hlmpc::DecisionEnvironmentOptions& options)
      : env_(settings, solver, options) {}
  hlmpc::TimedObservation reset(std::uint64_t seed) override { return env_.reset(seed); }
  hlmpc::DecisionStep step(const Eigen::VectorXd& z) override { return env_.step(z); }
  int decisions() const override { return env_.episode().decisions; }

 private:
  hlmpc::DecisionEnvironment<Sc, S> env_;
};

}  // namespace

hlmpc::Observation initial_observation(const CommonOptions& o, std::uint64_t seed) {
  return with_numeric_scenario(o, [&](auto* tag, const auto& settings) {
    using Sc = std::remove_pointer_t<decltype(tag)>;
    Sc sc(settings, seed);
    return hlmpc::observe(sc, sc.ego_start());
  });
}

FixedDecisionRollout roll_out_fixed_decision(const CommonOptions& o, hlmpc::LayoutKind layout,
                                             const Eigen::VectorXd& z, std::uint64_t seed,
                                             bool record) {
  if (z.size() != hlmpc::decision_size(layout)) {
    throw std::invalid_argument("z has " + std::to_string(z.size()) + " entries, the " +
                                std::string(hlmpc::to_string(layout)) + " layout needs " +
                                std::to_string(hlmpc::decision_size(layout)));
  }
  if (!z.allFinite()) throw std::invalid_argument("z has a non-finite entry");
  return with_numeric_scenario(o, [&](auto* tag, const auto& settings) {
    using Sc = std::remove_pointer_t<decltype(tag)>;
    const hlmpc::MpcProblem<Car> problem(Car{}, mpc_settings_for<Sc>(o, settings));
    Sc sc(settings, seed);
    const hlmpc::Observation obs = hlmpc::observe(sc, sc.ego_start());
    hlmpc::EpisodeOptions eo;
    eo.record = record;
    set_world(o, eo);
    FixedDecisionRollout r;
    r.episode = with_solver(o, problem, [&](auto& solver) {
      hlmpc::MpcController<std::decay_t<decltype(solver)>> controller(solver);
      const auto tracking = layout == hlmpc::LayoutKind::se3
                                ? hlmpc::Se3Layout::tracking<Car>(z, problem.settings())
                                : hlmpc::AugmentedLayout::tracking<Car>(z, problem.settings());
      return hlmpc::run_episode(sc, controller, tracking, eo);
    });
    const hlmpc::RewardContext::EpisodeSummary summary{
        r.episode.outcome, r.episode.merged, r.episode.collision_speed_sq, r.episode.duration};
    const Eigen::Vector2d bounds(problem.settings().lateral_min, problem.settings().lateral_max);
    const hlmpc::RewardContext ctx{z, layout, obs, bounds, &summary};
    r.r_dv = hlmpc::decision_reward(ctx);
    r.r_lc = o.curriculum == 1 ? std::nan("")
                               : hlmpc::lane_change_reward(ctx, o.curriculum == 2 ? 1.0 : 2.0);
    return r;
  });
}

std::unique_ptr<AnyDecisionEnvironment> make_decision_environment(
    const CommonOptions& o, const hlmpc::DecisionEnvironmentOptions& options) {
  return with_numeric_scenario(o, [&](auto* tag, const auto& settings) {
    using Sc = std::remove_pointer_t<decltype(tag)>;
    const hlmpc::MpcProblem<Car> problem(Car{}, mpc_settings_for<Sc>(o, settings));
    return with_solver(
        o, problem, [&](const auto& solver) -> std::unique_ptr<AnyDecisionEnvironment> {
          using S = std::decay_t<decltype(solver)>;
          return std::make_unique<DecisionEnvironmentOf<Sc, S>>(settings, solver, options);
        });
  });
}

}  // namespace programs
