/// @file
/// The closed-loop episode: one warm-started MPC solve per step, the plant and the traffic
/// stepped, contacts checked, the outcome classified.
#pragma once

#include <cmath>
#include <concepts>
#include <limits>
#include <string_view>
#include <vector>

#include "hlmpc/closed_loop/controller.hpp"
#include "hlmpc/closed_loop/decision.hpp"
#include "hlmpc/core/exceptions.hpp"
#include "hlmpc/mpc/tracking.hpp"
#include "hlmpc/plant/plant.hpp"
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

/// A scenario that moves the ego itself: `move_ego(x, step_in_world)` returns the ego's next
/// state in the scenario's frame, where `step_in_world(state)` steps the car (the plant) from a
/// state in the world frame. The runner uses it where a scenario has it: a scenario on a curved
/// road integrates the car in its world frame, and one backed by an external simulator places
/// the ego there.
template <class Sc, class M>
concept StepsEgo = VehicleModel<M> &&
    requires(Sc& s, const State<M>& x, State<M> (*step_in_world)(const State<M>&)) {
  { s.move_ego(x, step_in_world) } -> std::convertible_to<State<M>>;
};

/// A scenario whose traffic reacts to the ego: `observe_ego(body, speed)` tells it the ego's
/// body and longitudinal speed at the start of each step, before `advance`.
template <class Sc>
concept ReactsToEgo = requires(Sc& s, const OrientedBox& ego, double speed) {
  s.observe_ego(ego, speed);
};

/// Options of one episode.
struct EpisodeOptions {
  double car_length = 4.0;  ///< ego body [m]
  double car_width = 2.0;   ///< [m]
  bool record = false;      ///< keep the per-step log (plans and traffic: memory and time)
  /// Seconds between decisions of a re-deciding episode (run_episode with a decision function):
  /// a decision at t = 0, then at the first step at or after each further period. Infinite
  /// (the default): once per episode, the paper's protocol. A period below the MPC step
  /// decides at every step.
  double decision_period = std::numeric_limits<double>::infinity();
  /// The MPC's goal over the horizon: false (the paper), the goal read at this step at every
  /// stage; true, the goal moving on at its current velocity (a constant-velocity prediction
  /// of the gap, MpcInstance::goal_velocity).
  bool moving_goal = false;
  /// The car that executes the MPC's commands (docs/plant.md); the ideal plant is the MPC's own
  /// model, stepped with each command at once (the paper's world).
  PlantSettings plant = PlantSettings::ideal();
  /// Whether the MPC solves from the state the car will be in when this step's command starts to
  /// act: the measured state predicted over the plant's dead time (the longer of the two
  /// channels', in whole control steps) with the MPC's own model and the commands still in
  /// flight, the MPC's time and goal moved on as far (docs/plant.md). false: from the measured
  /// state, as the paper. Changes nothing where the plant has no dead time.
  bool predict_dead_time = false;
  /// After a merge, the closed loop runs this much longer [s], for what the lane change costs
  /// the others (Episode::new_follower_braking); the outcome, the duration and every per-step
  /// record are those up to the merge. 0: the episode ends at the merge (the paper).
  double follow_up = 0.0;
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
  int decisions = 0;        ///< decisions taken (1 when the episode decides once)
  double collision_speed_sq = 0.0;        ///< sum of v_x^2 over those steps (for R_LC) [m^2/s^2]
  Contact first_contact = Contact::none;  ///< the first thing touched
  double first_contact_time = NAN;        ///< when [s]
  State<M> final_state;                   ///< ego state at the end
  std::vector<double> solve_times;        ///< per step [s]
  std::vector<Status> statuses;           ///< per step
  std::vector<Input<M>> inputs;           ///< the applied input, per step (the comfort metrics)
  /// The car's lateral acceleration over each step, `dv_y/dt + v_x omega` at the step's end
  /// (`v_x dphi/dt` for models without lateral velocity states) [m/s^2].
  std::vector<double> lateral_accelerations;
  /// The car's longitudinal acceleration over each step, `dv_x/dt` [m/s^2].
  std::vector<double> longitudinal_accelerations;
  /// The strongest braking of the new follower (the car behind the ego in the target lane when
  /// the ego entered it) from that moment to the end of the follow-up [m/s^2], where the
  /// scenario's traffic reports it (reacting traffic); NaN otherwise or without an entry.
  double new_follower_braking = NAN;
  std::vector<StepRecord<M>> log;  ///< per step, when EpisodeOptions::record
};

/// A decision function of a re-deciding episode: called with the observation of Eq. 8 of the
/// current scene (the ego's measured pose, the gap, the nearest front vehicle) and the episode
/// time, it returns the tracking term to hold until the next decision.
template <class F, class M>
concept DecisionFunction = VehicleModel<M> && requires(F& f, const Observation& o, double t) {
  { f(o, t) } -> std::convertible_to<TrackingTerm<M>>;
};

/// One closed-loop episode of `scenario` (from its current state, normally time 0), advanced a
/// step at a time: what run_episode does, for callers that take the decisions themselves (a
/// step-wise environment for RL). At every step the MPC is solved from the measured state with
/// the goal from the scenario and the tracking term of the last decision, the controller's
/// input is applied to the plant (EpisodeOptions::plant; the ideal plant is the problem's own
/// model), the traffic advances, and the ego
/// body is checked. It ends on `merged` or at the time limit; a contact does not end it but
/// makes the outcome a collision. The controller's warm start survives a decision.
///
///     EpisodeStepper run(scenario, controller, options);
///     while (!run.done()) {
///       if (run.decision_due()) run.decide(tracking_for(run.observation(), run.time()));
///       run.step();
///     }
///     Episode<M> ep = run.take();
template <Scenario Sc, Solver S>
class EpisodeStepper {
 public:
  using Model = typename S::Model;  ///< the vehicle model

  /// Starts the episode (resets the controller). Throws hlmpc::invalid_argument when the MPC's
  /// road bounds are not the scenario's or the decision period is not positive.
  EpisodeStepper(Sc& scenario, MpcController<S>& controller, const EpisodeOptions& options = {})
      : scenario_(scenario),
        controller_(controller),
        options_(options),
        plant_(controller.problem().model(), options.plant, controller.problem().settings().dt) {
    validate_decision_period(options.decision_period);
    const MpcSettings<Model>& set = controller.problem().settings();
    const Eigen::Vector2d bounds = scenario.lateral_bounds();
    detail::require(set.lateral_min == bounds(0), "MpcSettings::lateral_min", set.lateral_min,
                    "must equal the scenario's lateral bound");
    detail::require(set.lateral_max == bounds(1), "MpcSettings::lateral_max", set.lateral_max,
                    "must equal the scenario's lateral bound");
    controller_.reset();
    if (options.predict_dead_time) {
      const double dead_time =
          std::max(options.plant.acceleration.dead_time, options.plant.steering.dead_time);
      in_flight_.assign(static_cast<std::size_t>(std::lround(dead_time / set.dt)),
                        Input<Model>::Zero());
    }
    max_steps_ = static_cast<int>(std::ceil(scenario.time_limit() / set.dt - 1e-9));
    ep_.solve_times.reserve(max_steps_);
    ep_.lateral_accelerations.reserve(max_steps_);
    ep_.longitudinal_accelerations.reserve(max_steps_);
    ep_.statuses.reserve(max_steps_);
    in_.x0 = state_at<Model>(scenario.ego_start());
    contact_ = check(in_.x0, 0.0);
    if (max_steps_ <= 0) finish();
  }

  /// Whether the episode has ended (merged, time limit, or a non-finite plant state).
  bool done() const { return done_; }
  /// The episode time [s].
  double time() const { return scenario_.time(); }
  /// The observation of Eq. 8 of the current scene.
  Observation observation() const { return observe(scenario_, pose_of<Model>(in_.x0)); }
  /// Whether a decision is due: at t = 0 and at the first step at or after each further
  /// decision period (the tolerance keeps a period that is a multiple of dt from slipping a
  /// step by rounding).
  bool decision_due() const { return !done_ && scenario_.time() >= next_decision_ - 1e-9; }
  /// Takes a decision now: `tracking` holds until the next one.
  void decide(const TrackingTerm<Model>& tracking) {
    in_.tracking = tracking;
    next_decision_ = scenario_.time() + options_.decision_period;
    ++ep_.decisions;
  }

  /// One control step. Throws hlmpc::invalid_argument before the first decision or after the end.
  void step() {
    detail::require(!done_, "step", ep_.steps, "the episode has ended");
    if (following_up_) {
      follow_up_step();
      return;
    }
    detail::require(ep_.decisions > 0, "decisions", 0, "the first step needs a decision");
    const double dt = controller_.problem().settings().dt;
    const ControlStep<Model> step = command();
    ep_.solve_times.push_back(step.solve_time);
    ep_.statuses.push_back(step.status);
    ep_.inputs.push_back(step.u);
    ep_.fallback_steps += step.source != InputSource::mpc;
    if (options_.record) {
      StepRecord<Model> rec;
      rec.time = in_.t;
      rec.x = in_.x0;
      rec.control = step;
      if (step.source == InputSource::mpc) rec.plan = controller_.planned_states();
      rec.chance = scenario_.chance();
      rec.traffic.assign(scenario_.obstacles().begin(), scenario_.obstacles().end());
      rec.contact = contact_;
      ep_.log.push_back(std::move(rec));
    }
    const State<Model> next = move(step.u);
    ++ep_.steps;
    if (!next.allFinite()) {
      // The plant itself produced a non-finite state: stop here rather than pass NaN on.
      finish();
      return;
    }
    record_motion(in_.x0, next, dt);
    if constexpr (ReactsToEgo<Sc>) scenario_.observe_ego(body(in_.x0), in_.x0(3));
    in_.u_prev = step.u;
    in_.x0 = next;
    scenario_.advance(dt);
    contact_ = check(in_.x0, scenario_.time());
    if (contact_ != Contact::none) {
      ++ep_.collision_steps;
      ep_.collision_speed_sq += in_.x0(3) * in_.x0(3);
    }
    merged_ = scenario_.merged(body(in_.x0));
    if (merged_ && options_.follow_up > 0) {
      record_end();  // the episode ends here; the closed loop goes on for the others' sake
      following_up_ = true;
      follow_up_end_ = scenario_.time() + options_.follow_up;
    } else if (merged_ || ep_.steps >= max_steps_) {
      finish();
    }
  }

  /// The episode so far (complete once done()).
  const Episode<Model>& episode() const { return ep_; }
  /// The episode, moved out (call once, when done()).
  Episode<Model> take() { return std::move(ep_); }

 private:
  OrientedBox body(const State<Model>& x) const {
    return {x(0), x(1), x(2), options_.car_length, options_.car_width};
  }

  // This step's command: the MPC solved for the scene now (from the state predicted over the
  // dead time, where the options ask for it), the command kept in flight.
  ControlStep<Model> command() {
    in_.t = scenario_.time();
    const Pose goal = scenario_.goal();
    in_.x_goal = state_at<Model>(goal);
    if (options_.moving_goal) {
      in_.goal_velocity.setZero();
      in_.goal_velocity(0) = goal.speed;  // Pose::speed is longitudinal
    }
    const State<Model> measured = in_.x0;
    if (!in_flight_.empty()) predict_over_dead_time(goal.speed);
    ControlStep<Model> step = controller_.control(in_);
    in_.x0 = measured;
    in_.t = scenario_.time();
    if (!in_flight_.empty()) {
      in_flight_[next_in_flight_] = step.u;
      next_in_flight_ = (next_in_flight_ + 1) % in_flight_.size();
    }
    return step;
  }

  // The ego's state one step on under `u`: the plant, in the scenario's world where it moves
  // the ego itself.
  State<Model> move(const Input<Model>& u) {
    if constexpr (StepsEgo<Sc, Model>) {
      return scenario_.move_ego(in_.x0,
                                [&](const State<Model>& world) { return plant_.step(world, u); });
    } else {
      return plant_.step(in_.x0, u);
    }
  }

  // A step after the merge: the closed loop goes on, nothing of it is counted in the episode.
  void follow_up_step() {
    const double dt = controller_.problem().settings().dt;
    const ControlStep<Model> step = command();
    const State<Model> next = move(step.u);
    if constexpr (ReactsToEgo<Sc>) scenario_.observe_ego(body(in_.x0), in_.x0(3));
    in_.u_prev = step.u;
    scenario_.advance(dt);
    if (!next.allFinite() || scenario_.time() >= follow_up_end_ - 1e-9) {
      done_ = true;
      report_others();
      return;
    }
    in_.x0 = next;
  }

  // What the lane change cost the others, where the scenario reports it.
  void report_others() {
    if constexpr (requires { scenario_.new_follower_braking(); }) {
      ep_.new_follower_braking = scenario_.new_follower_braking();
    }
  }

  // What the car did over a step: its lateral and longitudinal accelerations.
  void record_motion(const State<Model>& x, const State<Model>& next, double dt) {
    double lateral = next(3) * (next(2) - x(2)) / dt;
    if constexpr (Model::nx >= 6) lateral = (next(4) - x(4)) / dt + next(3) * next(5);
    ep_.lateral_accelerations.push_back(lateral);
    ep_.longitudinal_accelerations.push_back((next(3) - x(3)) / dt);
  }

  // The instance as the command of this step will find the car: the commands in flight (oldest
  // first) applied to the measured state with the MPC's model, the time and the goal moved on.
  void predict_over_dead_time(double goal_speed) {
    const MpcProblem<Model>& problem = controller_.problem();
    const double dt = problem.settings().dt;
    const std::size_t n = in_flight_.size();
    for (std::size_t i = 0; i < n; ++i) {
      in_.x0 = problem.model().step(in_.x0, in_flight_[(next_in_flight_ + i) % n], dt);
    }
    const double ahead = static_cast<double>(n) * dt;
    in_.t += ahead;
    in_.x_goal(0) += goal_speed * ahead;
  }

  Contact check(const State<Model>& x, double t) {
    const Contact c = scenario_.contact(body(x));
    if (c != Contact::none && !contact_seen_) {
      contact_seen_ = true;
      ep_.first_contact = c;
      ep_.first_contact_time = t;
    }
    return c;
  }

  void finish() {
    record_end();
    done_ = true;
    report_others();
  }

  // The episode's end: its time, the ego's state and the outcome.
  void record_end() {
    ep_.duration = scenario_.time();
    ep_.final_state = in_.x0;
    ep_.merged = merged_;
    ep_.outcome = contact_seen_ ? Outcome::collision
                  : merged_     ? Outcome::success
                                : Outcome::timeout;
  }

  Sc& scenario_;
  MpcController<S>& controller_;
  EpisodeOptions options_;
  Plant<Model> plant_;
  std::vector<Input<Model>> in_flight_;  // commands issued, not yet acting (predict_dead_time)
  std::size_t next_in_flight_ = 0;       // the oldest of them
  Episode<Model> ep_;
  MpcInstance<Model> in_;
  int max_steps_ = 0;
  double next_decision_ = 0.0;
  bool contact_seen_ = false;
  bool merged_ = false;
  bool done_ = false;
  bool following_up_ = false;  // after the merge, EpisodeOptions::follow_up
  double follow_up_end_ = 0.0;
  Contact contact_ = Contact::none;
};

/// Runs one episode of `scenario` (EpisodeStepper), taking a new tracking term from `decide`
/// at t = 0 and then every `options.decision_period` seconds (EpisodeOptions). Throws
/// hlmpc::invalid_argument when the MPC's road bounds are not the scenario's or the decision
/// period is not positive.
template <Scenario Sc, Solver S, DecisionFunction<typename S::Model> F>
Episode<typename S::Model> run_episode(Sc& scenario, MpcController<S>& controller, F&& decide,
                                       const EpisodeOptions& options = {}) {
  EpisodeStepper<Sc, S> run(scenario, controller, options);
  while (!run.done()) {
    if (run.decision_due()) run.decide(decide(run.observation(), run.time()));
    run.step();
  }
  return run.take();
}

/// Runs one episode with a fixed tracking term (decided once, before the episode).
template <Scenario Sc, Solver S>
Episode<typename S::Model> run_episode(Sc& scenario, MpcController<S>& controller,
                                       const TrackingTerm<typename S::Model>& tracking,
                                       EpisodeOptions options = {}) {
  options.decision_period = decide_once;
  return run_episode(
      scenario, controller,
      [&tracking](const Observation&, double) -> const TrackingTerm<typename S::Model>& {
        return tracking;
      },
      options);
}

}  // namespace hlmpc
