/// @file
/// Traffic that reacts to the ego: the target lane's cars as car-following drivers (the improved
/// intelligent driver model, IIDM, of Treiber and Kesting, with the ACC model's heuristic for
/// cut-ins), each of a type drawn per trial that
/// decides what it does when the ego shows that it wants to merge in front of it
/// (docs/traffic.md).
#pragma once

#include <algorithm>
#include <array>
#include <cmath>
#include <cstddef>
#include <limits>
#include <string>
#include <type_traits>
#include <vector>

#include "hlmpc/core/exceptions.hpp"
#include "hlmpc/core/name_table.hpp"
#include "hlmpc/scenario/geometry.hpp"

namespace hlmpc {

/// How the numerical world's traffic moves.
enum class TrafficModel {
  paper,    ///< spec §4: the flow holds its speed process whatever the ego does
  reactive  ///< the target lane's drivers follow their leaders and react to the ego
};

/// The traffic models' names: "paper" and "reactive".
constexpr NameTable<TrafficModel, 2> name_table(std::type_identity<TrafficModel>) {
  return {{{{TrafficModel::paper, "paper"}, {TrafficModel::reactive, "reactive"}}}};
}

/// What a driver does when the ego shows, ahead of it, that it wants to merge into its lane.
enum class DriverType {
  yielding,  ///< opens a gap: takes the ego as its leader from the moment it shows its intention
  ignoring,  ///< reacts to the ego only once it is in the lane (highway-env's IDMVehicle)
  closing    ///< closes the gap: a shorter headway and more speed toward its own leader
};

/// The driver types' names: "yielding", "ignoring" and "closing".
constexpr NameTable<DriverType, 3> name_table(std::type_identity<DriverType>) {
  return {{{{DriverType::yielding, "yielding"},
            {DriverType::ignoring, "ignoring"},
            {DriverType::closing, "closing"}}}};
}

/// One driver's car-following parameters (IDM's; the desired speed is the flow's speed
/// process, shared by the lane).
struct DriverParams {
  double acceleration = 3.0;  ///< a: the comfortable acceleration [m/s^2]
  double deceleration = 5.0;  ///< b: the comfortable deceleration [m/s^2]
  double time_headway = 1.5;  ///< T [s]
  double jam_distance = 5.0;  ///< s0: the bumper gap at standstill [m]
  double exponent = 4.0;      ///< delta

  /// Throws hlmpc::invalid_argument naming `<name>.<field>`.
  void validate(const std::string& name) const {
    const auto require_positive = [&](double v, const char* field) {
      detail::require(std::isfinite(v) && v > 0, (name + "." + field).c_str(), v,
                      "must be positive");
    };
    require_positive(acceleration, "acceleration");
    require_positive(deceleration, "deceleration");
    require_positive(time_headway, "time_headway");
    require_positive(jam_distance, "jam_distance");
    require_positive(exponent, "exponent");
  }
};

/// The reacting flow's settings: the drivers' types, their shares and parameters, and how the
/// ego shows its intention. The defaults and their sources are in docs/traffic.md.
struct ReactiveFlowSettings {
  /// Shares of yielding, ignoring and closing drivers (drawn per car and trial; they need not
  /// add up to 1, they are normalised).
  std::array<double, 3> mix{1.0, 1.0, 1.0};
  /// Yielding drivers: SUMO's default driver (Krauss tau 1 s, minGap 2.5 m, accel 2.6 m/s^2,
  /// decel 4.5 m/s^2) with LC2013's lcCooperative 1.
  DriverParams yielding{2.6, 4.5, 1.0, 2.5, 4.0};
  /// Ignoring drivers: highway-env's IDMVehicle (comfortable 3 / -5 m/s^2, T 1.5 s, a bumper gap
  /// of 5 m at standstill, delta 4).
  DriverParams ignoring{3.0, 5.0, 1.5, 5.0, 4.0};
  /// Closing drivers: half highway-env's headway and gap, and while the ego shows its
  /// intention they want `closing_speed_gain` more than the flow's speed.
  DriverParams closing{3.0, 5.0, 0.75, 2.5, 4.0};
  double closing_speed_gain = 2.0;  ///< [m/s]
  /// The ego shows its intention once its centre is this far from its own lane's centre
  /// towards the target lane [m] (its lateral motion is what the others see).
  double intention_offset = 0.5;
  /// A driver reacts to an intention only while the ego's rear is ahead of its front bumper
  /// and at most this far [m].
  double intention_range = 30.0;
  /// The ego is in a lane, and the leader of the car behind it, once its body overlaps the lane
  /// by this much [m].
  double lane_overlap = 0.2;
  /// The strongest braking any driver applies, to avoid a collision [m/s^2] (SUMO's
  /// emergencyDecel).
  double emergency_deceleration = 9.0;

  /// The parameters of a type.
  const DriverParams& of(DriverType t) const {
    return t == DriverType::yielding ? yielding : t == DriverType::ignoring ? ignoring : closing;
  }

  /// Only drivers of type `t`.
  static ReactiveFlowSettings only(DriverType t) {
    ReactiveFlowSettings s;
    s.mix = {0.0, 0.0, 0.0};
    s.mix[static_cast<std::size_t>(t)] = 1.0;
    return s;
  }

  /// Throws hlmpc::invalid_argument naming the first bad field.
  void validate() const {
    double total = 0;
    for (std::size_t i = 0; i < mix.size(); ++i) {
      detail::require(std::isfinite(mix[i]) && mix[i] >= 0,
                      ("traffic.mix." + std::string(name_of(static_cast<DriverType>(i)))).c_str(),
                      mix[i], "must be finite and non-negative");
      total += mix[i];
    }
    detail::require(total > 0, "traffic.mix", total, "needs a positive share");
    yielding.validate("traffic.yielding");
    ignoring.validate("traffic.ignoring");
    closing.validate("traffic.closing");
    detail::require(std::isfinite(closing_speed_gain) && closing_speed_gain >= 0,
                    "traffic.closing_speed_gain", closing_speed_gain,
                    "must be finite and non-negative");
    detail::require(std::isfinite(intention_offset) && intention_offset > 0,
                    "traffic.intention_offset", intention_offset, "must be positive");
    detail::require(std::isfinite(intention_range) && intention_range > 0,
                    "traffic.intention_range", intention_range, "must be positive");
    detail::require(std::isfinite(lane_overlap) && lane_overlap >= 0, "traffic.lane_overlap",
                    lane_overlap, "must be finite and non-negative");
    detail::require(std::isfinite(emergency_deceleration) && emergency_deceleration > 0,
                    "traffic.emergency_deceleration", emergency_deceleration, "must be positive");
  }
};

/// The IIDM's desired gap s* [m] for a driver at `speed` closing on its leader at `closing`.
inline double desired_gap(const DriverParams& p, double speed, double closing) {
  return p.jam_distance +
         std::max(0.0, speed * p.time_headway +
                           speed * closing / (2.0 * std::sqrt(p.acceleration * p.deceleration)));
}

/// The IIDM's acceleration [m/s^2] of a driver at `speed` wanting `desired_speed`, with a
/// leader `gap` ahead (bumper to bumper; infinity: none) closing at `closing` (own speed minus
/// the leader's). At its desired speed and at least its desired gap a driver keeps its speed;
/// above its desired speed it slows at most at its comfortable deceleration (Treiber and
/// Kesting, Traffic Flow Dynamics, 11.3.7).
inline double iidm_acceleration(const DriverParams& p, double speed, double desired_speed,
                                double gap, double closing) {
  const bool faster = speed > desired_speed;
  double free = 0.0;
  if (desired_speed <= 0) {
    free = faster ? -p.deceleration : 0.0;
  } else if (faster) {
    free = -p.deceleration *
           (1.0 - std::pow(desired_speed / speed, p.acceleration * p.exponent / p.deceleration));
  } else {
    free = p.acceleration * (1.0 - std::pow(speed / desired_speed, p.exponent));
  }
  if (!std::isfinite(gap)) return free;
  const double z = desired_gap(p, speed, closing) / std::max(gap, 1e-3);
  if (faster) return z >= 1.0 ? free + p.acceleration * (1.0 - z * z) : free;
  if (z >= 1.0) return p.acceleration * (1.0 - z * z);
  if (free <= 0.0) return free;
  return free * (1.0 - std::pow(z, 2.0 * p.acceleration / free));
}

/// The acceleration [m/s^2] of Kesting, Treiber and Helbing's ACC model (2010): the IIDM,
/// blended with the constant-acceleration heuristic where the IIDM brakes harder than the
/// situation needs (a car cutting in close ahead at the same speed is no emergency), with the
/// coolness factor 0.99. The leader's acceleration is taken as zero: the drivers see speeds.
inline double driver_acceleration(const DriverParams& p, double speed, double desired_speed,
                                  double gap, double closing) {
  const double iidm = iidm_acceleration(p, speed, desired_speed, gap, closing);
  if (!std::isfinite(gap)) return iidm;
  const double approach = std::max(closing, 0.0);
  const double heuristic = -approach * approach / (2.0 * std::max(gap, 1e-3));
  if (iidm >= heuristic) return iidm;
  constexpr double coolness = 0.99;
  return (1.0 - coolness) * iidm +
         coolness * (heuristic + p.deceleration * std::tanh((iidm - heuristic) / p.deceleration));
}

/// One lane of reacting cars, rearmost first, each with its type: positions (centres) and
/// speeds, advanced by the ACC model (driver_acceleration) on their leaders. The ego, when given,
/// is a leader of the car behind it once it is in the lane, and of a yielding driver behind it from
/// its intention on.
class ReactiveLane {
 public:
  /// What the lane knows of the ego at a step.
  struct Ego {
    double rear = 0.0;     ///< its rear bumper [m]
    double front = 0.0;    ///< its front bumper [m]
    double speed = 0.0;    ///< [m/s]
    bool in_lane = false;  ///< its body overlaps the lane
    bool intends = false;  ///< it shows its intention to enter the lane
  };

  ReactiveLane() = default;
  /// A lane of cars of `length` at `positions` (rearmost first, increasing) and `speeds`.
  ReactiveLane(const ReactiveFlowSettings& settings, double length, std::vector<double> positions,
               std::vector<double> speeds, std::vector<DriverType> types)
      : s_(settings),
        length_(length),
        x_(std::move(positions)),
        v_(std::move(speeds)),
        types_(std::move(types)) {}

  /// The number of cars.
  std::size_t size() const { return x_.size(); }
  /// The centre of car i (rearmost first) [m].
  double position(std::size_t i) const { return x_[i]; }
  /// The speed of car i [m/s].
  double speed(std::size_t i) const { return v_[i]; }
  /// The driver type of car i.
  DriverType type(std::size_t i) const { return types_[i]; }

  /// The car that followed the ego (the ego was its leader) in the last advance(); size() when
  /// none did.
  std::size_t ego_follower() const { return ego_follower_; }
  /// That car's acceleration in the last advance() [m/s^2].
  double ego_follower_acceleration() const { return ego_follower_acceleration_; }

  /// The first car whose front is behind `rear` (the would-be follower of a car whose rear is
  /// there), or size() when there is none.
  std::size_t first_behind(double rear) const {
    std::size_t found = x_.size();
    for (std::size_t i = 0; i < x_.size(); ++i) {
      if (front(i) <= rear) found = i;
    }
    return found;
  }

  /// One step of dt: every car's acceleration from its leader (the car ahead, or the ego where
  /// the rules make the ego its leader) and the lane's desired speed `flow_speed`; the frontmost
  /// car has a free road. Speeds never go negative, and no car drives into its leader.
  void advance(double dt, double flow_speed, const Ego* ego) {
    const std::size_t n = x_.size();
    next_x_.resize(n);
    next_v_.resize(n);
    const std::size_t behind_ego = ego ? first_behind(ego->rear) : n;
    ego_follower_ = n;
    for (std::size_t i = 0; i < n; ++i) {
      const DriverParams& p = s_.of(types_[i]);
      double leader_rear =
          i + 1 < n ? x_[i + 1] - 0.5 * length_ : std::numeric_limits<double>::infinity();
      double leader_speed = i + 1 < n ? v_[i + 1] : flow_speed;
      double desired = flow_speed;
      if (i == behind_ego && ego->rear < leader_rear) {
        const bool intends = ego->intends && ego->rear - front(i) <= s_.intention_range;
        if (ego->in_lane || (intends && types_[i] == DriverType::yielding)) {
          leader_rear = ego->rear;
          leader_speed = ego->speed;
          ego_follower_ = i;
        } else if (intends && types_[i] == DriverType::closing) {
          desired = flow_speed + s_.closing_speed_gain;
        }
      }
      const double gap = leader_rear - front(i);
      double a = driver_acceleration(p, v_[i], desired, gap, v_[i] - leader_speed);
      a = std::max(a, -s_.emergency_deceleration);
      double v = std::max(0.0, v_[i] + a * dt);
      // No car drives into its leader within the step (a driver's last resort).
      if (std::isfinite(gap)) {
        const double reach = std::max(0.0, gap - 0.1 + leader_speed * dt);
        v = std::min(v, std::max(0.0, 2.0 * reach / dt - v_[i]));
      }
      next_v_[i] = v;
      if (i == ego_follower_) ego_follower_acceleration_ = (v - v_[i]) / dt;
      next_x_[i] = x_[i] + 0.5 * (v_[i] + v) * dt;
    }
    x_.swap(next_x_);
    v_.swap(next_v_);
  }

 private:
  double front(std::size_t i) const { return x_[i] + 0.5 * length_; }

  ReactiveFlowSettings s_;
  double length_ = 4.0;
  std::vector<double> x_, v_, next_x_, next_v_;
  std::vector<DriverType> types_;
  std::size_t ego_follower_ = 0;
  double ego_follower_acceleration_ = 0.0;
};

}  // namespace hlmpc
