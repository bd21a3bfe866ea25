/// @file
/// The plant of the closed loop: the car that executes the MPC's commands. The ideal plant (the
/// paper's world) is the MPC's own model stepped with every command at once. A passenger car's
/// plant passes each command through its actuator (dead time, lag, rate and value limits) and,
/// on the dynamic bicycle, drives on tyres that saturate at the road's friction (docs/plant.md).
#pragma once

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>
#include <type_traits>

#include "hlmpc/core/concepts.hpp"
#include "hlmpc/core/exceptions.hpp"
#include "hlmpc/core/name_table.hpp"
#include "hlmpc/plant/actuator.hpp"
#include "hlmpc/plant/tyres.hpp"

namespace hlmpc {

/// The plants the programs offer by name.
enum class PlantKind {
  ideal,         ///< every command executed at once, linear tyres (the paper's world)
  passenger_car  ///< PlantSettings::passenger_car()
};

/// The plants' names: "ideal" and "passenger-car".
constexpr NameTable<PlantKind, 2> name_table(std::type_identity<PlantKind>) {
  return {{{{PlantKind::ideal, "ideal"}, {PlantKind::passenger_car, "passenger-car"}}}};
}

/// The plant's actuators and road, for a model with inputs `[a, delta]`.
struct PlantSettings {
  ActuatorChannel acceleration;  ///< the longitudinal acceleration's actuator [m/s^2]
  ActuatorChannel steering;      ///< the road-wheel steering angle's actuator [rad]
  /// The road's friction coefficient mu: the tyres' combined force is at most mu F_z
  /// (infinity: linear tyres that never saturate; the dynamic bicycle only).
  double friction = std::numeric_limits<double>::infinity();
  /// Sub-steps per control step while an actuator or the tyres act (the dead times are rounded
  /// to whole sub-steps).
  int substeps = 10;

  /// The paper's plant: every command executed at once, linear tyres.
  static PlantSettings ideal() { return {}; }

  /// A passenger car on dry asphalt (docs/plant.md gives each number's source):
  /// - steering: dead time 0.1 s and lag 0.1 s (Autoware's simple_planning_simulator defaults),
  ///   road-wheel rate 0.4 rad/s (CommonRoad's vehicle models 1-3), angle +-0.6 rad (Autoware);
  /// - acceleration: dead time 0.1 s and lag 0.1 s (Autoware's README example), jerk 10 m/s^3
  ///   (the brake from 0 to -6 m/s^2 in 0.6 s; UN R157's careful driver brakes at about 12),
  ///   from -9 m/s^2 (SUMO's emergency deceleration) to +3 m/s^2;
  /// - friction 0.9 (dry asphalt holds 0.9-1.0).
  static PlantSettings passenger_car() {
    PlantSettings s;
    s.steering = {0.1, 0.1, 0.4, -0.6, 0.6};
    s.acceleration = {0.1, 0.1, 10.0, -9.0, 3.0};
    s.friction = 0.9;
    return s;
  }

  /// The settings of a named plant.
  static PlantSettings of(PlantKind kind) {
    return kind == PlantKind::passenger_car ? passenger_car() : ideal();
  }

  /// Whether the plant is the model itself, stepped with each command at once.
  bool ideal_plant() const {
    return acceleration.transparent() && steering.transparent() && std::isinf(friction);
  }

  /// Throws hlmpc::invalid_argument naming the first bad field.
  void validate() const {
    acceleration.validate("plant.acceleration");
    steering.validate("plant.steering");
    detail::require(!std::isnan(friction) && friction > 0, "plant.friction", friction,
                    "must be positive (infinity: linear tyres)");
    detail::require(substeps >= 1 && substeps <= 1000, "plant.substeps", substeps,
                    "must be in [1, 1000]");
  }
};

/// Whether a model's plant can drive on friction-limited tyres (plant/tyres.hpp).
template <class M>
concept HasTyres = std::is_same_v<M, DynamicBicycle>;

/// The car of the closed loop, for a model M whose states 0..3 are `(p_x, p_y, phi, v_x)` (the
/// closed-loop runner's convention): steps the state under a command, through the actuators and
/// the tyres of its settings; its brakes stop the car without reversing it (actuators for models
/// with inputs `[a, delta]` only; any other model has the ideal plant). It holds the actuators'
/// state (the commands in their dead time, the executed inputs), so one plant drives one episode at
/// a time; reset() starts the next.
///
///     Plant<DynamicBicycle> car(model, PlantSettings::passenger_car(), 0.1);
///     car.reset();
///     x = car.step(x, u_command);     // one control step of 0.1 s
template <VehicleModel M>
class Plant {
 public:
  /// A plant for `model` with control step `dt` [s]. Throws hlmpc::invalid_argument for bad
  /// settings, a bad step, or friction-limited tyres on a model without tyres.
  Plant(const M& model, const PlantSettings& settings, double dt)
      : model_(model), settings_(settings), dt_(dt) {
    settings.validate();
    detail::require(std::isfinite(dt) && dt > 0, "dt", dt, "must be positive [s]");
    if constexpr (M::nu != 2) {
      detail::require(settings.ideal_plant(), "plant", 0,
                      "actuators need a model with inputs [a, delta]; use the ideal plant");
    }
    if constexpr (!HasTyres<M>) {
      detail::require(std::isinf(settings.friction), "plant.friction", settings.friction,
                      "needs a model with tyres (the dynamic bicycle); use infinity");
    }
    reset();
  }

  /// The settings.
  const PlantSettings& settings() const { return settings_; }

  /// Starts an episode with the actuators at rest on `executed` (both zero by default).
  void reset(const Input<M>& executed = Input<M>::Zero()) {
    if constexpr (M::nu == 2) {
      const double h = dt_ / substeps();
      acceleration_.reset(settings_.acceleration, h, executed(0));
      steering_.reset(settings_.steering, h, executed(1));
    }
  }

  /// The state one control step after `x` under `command`. The ideal plant returns
  /// `model.step(x, command, dt)` itself.
  State<M> step(const State<M>& x, const Input<M>& command) {
    if constexpr (M::nu != 2) {
      return model_.step(x, command, dt_);  // the ideal plant (the constructor refused others)
    } else {
      if (settings_.ideal_plant()) {
        acceleration_.step(command(0));  // transparent: keeps the executed input for executed()
        steering_.step(command(1));
        return model_.step(x, command, dt_);
      }
      return actuated_step(x, command);
    }
  }

  /// The inputs the car executes now [a, delta] (the ideal plant's: the last command).
  Input<M> executed() const requires(M::nu == 2) {
    Input<M> u;
    u << acceleration_.value(), steering_.value();
    return u;
  }

 private:
  int substeps() const { return settings_.ideal_plant() ? 1 : settings_.substeps; }

  State<M> actuated_step(const State<M>& x, const Input<M>& command) {
    const int n = substeps();
    const double h = dt_ / n;
    State<M> next = x;
    for (int i = 0; i < n; ++i) {
      Input<M> executed;
      executed << acceleration_.step(command(0)), steering_.step(command(1));
      next = substep(next, executed, h);
      if (!next.allFinite()) break;
    }
    return next;
  }

  State<M> substep(const State<M>& x, Input<M> u, double h) const {
    // Brakes stop the car; they do not drive it backwards (a lagging brake would).
    u(0) = std::max(u(0), -std::max(x(3), 0.0) / h);
    if constexpr (HasTyres<M>) {
      if (std::isfinite(settings_.friction)) {
        // The road carries no more than mu g of longitudinal acceleration either.
        const double limit = settings_.friction * standard_gravity;
        u(0) = std::clamp(u(0), -limit, limit);
        const auto [kf, kr] =
            friction_limited_stiffness(model_.params(), x, u(0), u(1), settings_.friction);
        return model_.stable_step(x, u, h, kf, kr);
      }
    }
    return model_.step(x, u, h);
  }

  M model_;
  PlantSettings settings_;
  double dt_;
  ActuatorChannelState acceleration_, steering_;
};

}  // namespace hlmpc
