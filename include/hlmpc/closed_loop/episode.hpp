/// @file
/// The closed-loop episode: one warm-started MPC solve per step, the plant and the traffic
/// stepped, contacts checked, the outcome classified.
#pragma once

#include <cmath>
#include <string_view>
#include <vector>

#include "hlmpc/closed_loop/controller.hpp"
#include "hlmpc/core/exceptions.hpp"
#include "hlmpc/mpc/tracking.hpp"
#include "hlmpc/scenario/scenario_concept.hpp"

namespace hlmpc {

/// How an episode ended (mutually exclusive).
enum class Outcome {
  success,    ///< merged with no contact at any time
  collision,  ///< touched a car, the dead end or a road edge at some step
  timeout     ///< neither within the time limit
};

/// Name of an outcome ("success", "collision", "timeout").
constexpr std::string_view to_string(Outcome o) {
  switch (o) {
    case Outcome::success:
      return "success";
    case Outcome::collision:
      return "collision";
    case Outcome::timeout:
      return "timeout";
  }
  return "unknown";
}

/// The pose of a model's state under the runner's convention: states 0..3 are
/// `(p_x, p_y, phi, v_x)` (true of DynamicBicycle and KinematicBicycle).
template <VehicleModel M>
Pose pose_of(const State<M>& x) {
  static_assert(M::nx >= 4, "the closed-loop runner needs states (p_x, p_y, phi, v_x, ...)");
  return {x(0), x(1), x(2), x(3)};
}

/// A model state at `pose`, the remaining states zero.
template <VehicleModel M>
State<M> state_at(const Pose& pose) {
  static_assert(M::nx >= 4, "the closed-loop runner needs states (p_x, p_y, phi, v_x, ...)");
  State<M> x = State<M>::Zero();
  x.template head<4>() << pose.x, pose.y, pose.heading, pose.speed;
  return x;
}

/// MPC settings whose road bounds are those of scenario type Sc with `scenario` settings (read
/// from a scenario sampled with seed 0), the rest taken from `base`.
template <Scenario Sc, VehicleModel M>
MpcSettings<M> mpc_settings_for(const typename Sc::Settings& scenario, MpcSettings<M> base = {}) {
  const Eigen::Vector2d bounds = Sc(scenario, 0).lateral_bounds();
  base.lateral_min = bounds(0);
  base.lateral_max = bounds(1);
  return base;
}

/// A scenario that moves the ego itself: `step_ego(model, x, u, dt)` returns the ego's next state
/// in the scenario's frame. The runner uses it instead of `model.step` where a scenario has it:
/// a scenario on a curved road integrates the model in its world frame, and one backed by an
/// external simulator places the ego there.
template <class Sc, class M>
concept StepsEgo = VehicleModel<M> &&
    requires(Sc& s, const M& model, const State<M>& x, const Input<M>& u, double dt) {
  { s.step_ego(model, x, u, dt) } -> std::convertible_to<State<M>>;
};

/// Options of one episode.
struct EpisodeOptions {
  double car_length = 4.0;  ///< ego body [m]
  double car_width = 2.0;   ///< [m]
  bool record = false;      ///< keep the per-step log (plans and traffic: memory and time)
};

/// One step of a recorded episode: the state at `time`, what was applied from it, and the scene.
template <VehicleModel M>
struct StepRecord {
  double time = 0.0;                ///< [s]
  State<M> x;                       ///< ego state at `time`
  ControlStep<M> control;           ///< the input applied from `time` on, and the solve
  StateTrajectory<M> plan;          ///< the solver's planned states (empty if none)
  Pose chance;                      ///< the gap at `time`
  std::vector<Obstacle> traffic;    ///< the scene at `time`
  Contact contact = Contact::none;  ///< what the ego touched at `time`
};

/// Result of one closed-loop episode.
template <VehicleModel M>
struct Episode {
  Outcome outcome = Outcome::timeout;  ///< how it ended
  bool merged = false;      ///< the merge condition held at the end (possibly after a contact)
  double duration = 0.0;    ///< episode time at the end [s]
  int steps = 0;            ///< control steps taken
  int fallback_steps = 0;   ///< steps whose input did not come from this solve
  int collision_steps = 0;  ///< steps at whose end the ego touched something
  double collision_speed_sq = 0.0;        ///< sum of v_x^2 over those steps (for R_LC) [m^2/s^2]
  Contact first_contact = Contact::none;  ///< the first thing touched
  double first_contact_time = NAN;        ///< when [s]
  State<M> final_state;                   ///< ego state at the end
  std::vector<double> solve_times;        ///< per step [s]
  std::vector<Status> statuses;           ///< per step
  std::vector<StepRecord<M>> log;         ///< per step, when EpisodeOptions::record
};

/// Runs one episode of `scenario` (from its current state, normally time 0) with a fixed
/// tracking term: at every step the MPC is solved from the measured state with the goal from
/// the scenario, the controller's input is applied to the plant (the problem's own model), the
/// traffic advances, and the ego body is checked. The episode ends on `merged` or at the time
/// limit; a contact does not end it but makes the outcome a collision. Throws
/// hlmpc::invalid_argument when the MPC's road bounds are not the scenario's.
template <Scenario Sc, Solver S>
Episode<typename S::Model> run_episode(Sc& scenario, MpcController<S>& controller,
                                       const TrackingTerm<typename S::Model>& tracking,
                                       const EpisodeOptions& options = {}) {
  using M = typename S::Model;
  const MpcProblem<M>& problem = controller.problem();
  const MpcSettings<M>& set = problem.settings();
  const Eigen::Vector2d bounds = scenario.lateral_bounds();
  detail::require(set.lateral_min == bounds(0), "MpcSettings::lateral_min", set.lateral_min,
                  "must equal the scenario's lateral bound");
  detail::require(set.lateral_max == bounds(1), "MpcSettings::lateral_max", set.lateral_max,
                  "must equal the scenario's lateral bound");
  auto body = [&](const State<M>& x) {
    return OrientedBox{x(0), x(1), x(2), options.car_length, options.car_width};
  };

  controller.reset();
  Episode<M> ep;
  const int max_steps = static_cast<int>(std::ceil(scenario.time_limit() / set.dt - 1e-9));
  ep.solve_times.reserve(max_steps);
  ep.statuses.reserve(max_steps);
  MpcInstance<M> in;
  in.x0 = state_at<M>(scenario.ego_start());
  in.tracking = tracking;
  bool contact_seen = false;
  auto check = [&](const State<M>& x, double t) {
    const Contact c = scenario.contact(body(x));
    if (c != Contact::none && !contact_seen) {
      contact_seen = true;
      ep.first_contact = c;
      ep.first_contact_time = t;
    }
    return c;
  };
  Contact contact = check(in.x0, 0.0);
  bool merged = false;
  for (int k = 0; k < max_steps && !merged; ++k) {
    in.t = scenario.time();
    const Pose g = scenario.goal();
    in.x_goal = state_at<M>(g);
    ControlStep<M> step = controller.control(in);
    ep.solve_times.push_back(step.solve_time);
    ep.statuses.push_back(step.status);
    ep.fallback_steps += step.source != InputSource::mpc;
    if (options.record) {
      StepRecord<M> rec;
      rec.time = in.t;
      rec.x = in.x0;
      rec.control = step;
      if (step.source == InputSource::mpc) rec.plan = controller.planned_states();
      rec.chance = scenario.chance();
      rec.traffic.assign(scenario.obstacles().begin(), scenario.obstacles().end());
      rec.contact = contact;
      ep.log.push_back(std::move(rec));
    }
    State<M> next;
    if constexpr (StepsEgo<Sc, M>) {
      next = scenario.step_ego(problem.model(), in.x0, step.u, set.dt);
    } else {
      next = problem.model().step(in.x0, step.u, set.dt);
    }
    if (!next.allFinite()) {
      // The plant itself produced a non-finite state: stop here rather than pass NaN on.
      ep.steps = k + 1;
      ep.duration = scenario.time();
      ep.final_state = in.x0;
      ep.outcome = contact_seen ? Outcome::collision : Outcome::timeout;
      return ep;
    }
    in.u_prev = step.u;
    in.x0 = next;
    scenario.advance(set.dt);
    contact = check(in.x0, scenario.time());
    if (contact != Contact::none) {
      ++ep.collision_steps;
      ep.collision_speed_sq += in.x0(3) * in.x0(3);
    }
    merged = scenario.merged(body(in.x0));
    ep.steps = k + 1;
  }
  ep.duration = scenario.time();
  ep.final_state = in.x0;
  ep.merged = merged;
  ep.outcome = contact_seen ? Outcome::collision : merged ? Outcome::success : Outcome::timeout;
  return ep;
}

}  // namespace hlmpc
