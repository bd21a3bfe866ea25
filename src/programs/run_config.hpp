// The programs' run configuration: every choice a closed-loop program, the Python module, the
// evaluation, the training and the search take, as enums with one name table each
// (hlmpc/core/name_table.hpp). Names are parsed once, at the edge (the command line, the Python
// module, a policy file); past it, nothing compares a configuration string.
#pragma once

#include <cmath>
#include <limits>
#include <optional>
#include <string>
#include <string_view>
#include <type_traits>

#include "hlmpc/core/name_table.hpp"
#include "hlmpc/mpc/actuation.hpp"
#include "hlmpc/plant/plant.hpp"
#include "hlmpc/scenario/reactive_flow.hpp"

namespace programs {

/// The methods of the paper's Table I.
enum class Method { he, crl, rl, se3_crl };

constexpr hlmpc::NameTable<Method, 4> name_table(std::type_identity<Method>) {
  return {{{{Method::he, "mpc-he"},
            {Method::crl, "mpc-crl"},
            {Method::rl, "mpc-rl"},
            {Method::se3_crl, "mpc-se3-crl"}}}};
}

/// The scenario family: spec §4 (the paper's) or spec §4b (the reference implementation's).
enum class ScenarioKind { paper, reference };

constexpr hlmpc::NameTable<ScenarioKind, 2> name_table(std::type_identity<ScenarioKind>) {
  return {{{{ScenarioKind::paper, "paper"}, {ScenarioKind::reference, "reference"}}}};
}

/// Who moves the traffic: hlmpc's own numerical world, or SUMO (co-simulation).
enum class Simulator { numeric, sumo };

constexpr hlmpc::NameTable<Simulator, 2> name_table(std::type_identity<Simulator>) {
  return {{{{Simulator::numeric, "numeric"}, {Simulator::sumo, "sumo"}}}};
}

/// The road's shape in SUMO: straight, or a curved ring-road section.
enum class Road { straight, ring };

constexpr hlmpc::NameTable<Road, 2> name_table(std::type_identity<Road>) {
  return {{{{Road::straight, "straight"}, {Road::ring, "ring"}}}};
}

/// The real-time MPC solver of the closed loop (docs/mpc.md).
enum class SolverKind { active_set, structured };

constexpr hlmpc::NameTable<SolverKind, 2> name_table(std::type_identity<SolverKind>) {
  return {{{{SolverKind::active_set, "active-set"}, {SolverKind::structured, "structured"}}}};
}

/// The MPC's goal over the horizon: `fixed` (spelled "static", the paper's: the gap's centre
/// now, at every stage) or `moving` (moving on at the gap's current speed).
enum class Goal { fixed, moving };

constexpr hlmpc::NameTable<Goal, 2> name_table(std::type_identity<Goal>) {
  return {{{{Goal::fixed, "static"}, {Goal::moving, "moving"}}}};
}

/// The learner's preset (hlmpc/learning/presets.hpp): the best measured, or spec §5 exactly.
enum class LearnerPresetName { hlmpc, paper };

constexpr hlmpc::NameTable<LearnerPresetName, 2> name_table(std::type_identity<LearnerPresetName>) {
  return {{{{LearnerPresetName::hlmpc, "hlmpc"}, {LearnerPresetName::paper, "paper"}}}};
}

/// The learner's output map (docs/learning.md): the paper's affine absolute map, or hlmpc's
/// relative one (from the gap and the ego lane, log weights).
enum class OutputMapKind { paper, relative };

constexpr hlmpc::NameTable<OutputMapKind, 2> name_table(std::type_identity<OutputMapKind>) {
  return {{{{OutputMapKind::paper, "paper"}, {OutputMapKind::relative, "relative"}}}};
}

/// A re-deciding policy's speed reference: absolute (6 + 3 y m/s), or from the gap's speed at
/// the decision (v^c + 3 y).
enum class SpeedReference { absolute, gap };

constexpr hlmpc::NameTable<SpeedReference, 2> name_table(std::type_identity<SpeedReference>) {
  return {{{{SpeedReference::absolute, "absolute"}, {SpeedReference::gap, "gap"}}}};
}

/// A switch spelled on or off on the command line.
enum class Switch { off, on };

constexpr hlmpc::NameTable<Switch, 2> name_table(std::type_identity<Switch>) {
  return {{{{Switch::on, "on"}, {Switch::off, "off"}}}};
}

/// Which drivers the reacting traffic draws: the default mix, or one type alone.
enum class DriverMix { mix, yielding, ignoring, closing };

constexpr hlmpc::NameTable<DriverMix, 4> name_table(std::type_identity<DriverMix>) {
  return {{{{DriverMix::mix, "mix"},
            {DriverMix::yielding, "yielding"},
            {DriverMix::ignoring, "ignoring"},
            {DriverMix::closing, "closing"}}}};
}

/// The reacting traffic's settings for a driver mix.
inline hlmpc::ReactiveFlowSettings reactive_flow_for(DriverMix drivers) {
  switch (drivers) {
    case DriverMix::yielding:
      return hlmpc::ReactiveFlowSettings::only(hlmpc::DriverType::yielding);
    case DriverMix::ignoring:
      return hlmpc::ReactiveFlowSettings::only(hlmpc::DriverType::ignoring);
    case DriverMix::closing:
      return hlmpc::ReactiveFlowSettings::only(hlmpc::DriverType::closing);
    case DriverMix::mix:
      break;
  }
  return {};
}

/// The name that stands for "the one the policy was trained with" in --mpc, --goal and
/// --decision-period.
inline constexpr std::string_view from_policy_name = "policy";

/// A choice of E that may be left to the policy file: the value of E named `text`, or nullopt
/// for "policy". Throws hlmpc::invalid_argument naming `field` and listing the names otherwise.
template <hlmpc::NamedEnum E>
std::optional<E> choice_or_policy(std::string_view text, std::string_view field) {
  if (text == from_policy_name) return std::nullopt;
  E value{};
  if (hlmpc::names_of<E>().find(text, value)) return value;
  throw hlmpc::invalid_argument(std::string(field) + " = \"" + std::string(text) + "\": expected " +
                                hlmpc::names_of<E>().allowed(from_policy_name));
}

/// The name of a choice that may be left to the policy ("policy" for nullopt).
template <hlmpc::NamedEnum E>
std::string_view name_or_policy(const std::optional<E>& choice) {
  return choice ? hlmpc::name_of(*choice) : from_policy_name;
}

/// Seconds between decisions: a positive number, or infinity for a decision held from t = 0
/// ("once", the paper's protocol).
struct DecisionPeriod {
  double seconds = std::numeric_limits<double>::infinity();

  static DecisionPeriod once() { return {}; }
  bool redecides() const { return std::isfinite(seconds); }
  friend bool operator==(const DecisionPeriod&, const DecisionPeriod&) = default;

  /// "once" or a positive number of seconds; throws hlmpc::invalid_argument naming `field` and
  /// the bad text.
  static DecisionPeriod parse(const std::string& text, std::string_view field) {
    if (text == "once") return once();
    std::size_t used = 0;
    double v = NAN;
    try {
      v = std::stod(text, &used);
    } catch (const std::exception&) {
      used = 0;
    }
    if (used != text.size() || !std::isfinite(v) || v <= 0) {
      throw hlmpc::invalid_argument(std::string(field) + " " + text +
                                    ": must be \"once\" or a positive number of seconds");
    }
    return {v};
  }
};

/// The decision period named by `text` ("once", seconds), or nullopt for "policy" (the policy's
/// own).
inline std::optional<DecisionPeriod> decision_period_or_policy(const std::string& text,
                                                               std::string_view field) {
  if (text == from_policy_name) return std::nullopt;
  return DecisionPeriod::parse(text, field);
}

/// Options every closed-loop program takes, typed (the run configuration).
struct CommonOptions {
  Method method = Method::he;
  /// A learned method's policy file; empty: the shipped one.
  std::string policy;
  ScenarioKind scenario = ScenarioKind::paper;
  Simulator sim = Simulator::numeric;
  /// The road in SUMO (--sim sumo only).
  Road road = Road::straight;
  /// The scenario's setting, 1, 2 or 3.
  int curriculum = 3;
  /// MPC iteration cap per solve.
  int max_iterations = 200;
  SolverKind solver = SolverKind::active_set;
  /// Seconds between decisions; nullopt: the policy file's own period (once for MPC-HE and for
  /// policy files before version 3).
  std::optional<DecisionPeriod> decision_period;
  /// The MPC's actuation; nullopt: the one the policy was trained with (recorded in its file;
  /// paper for files that do not say), default_actuation for MPC-HE.
  std::optional<hlmpc::Actuation> mpc;
  /// The MPC's goal over the horizon; nullopt: the one the policy was trained with (static for
  /// files that do not say; default_goal for MPC-HE).
  std::optional<Goal> goal;
  /// The car that executes the MPC's commands (docs/plant.md); nullopt: the one the policy was
  /// trained in (recorded in its file; ideal for files that do not say), default_plant for
  /// MPC-HE.
  std::optional<hlmpc::PlantKind> plant;
  /// How the numerical world's target-lane traffic moves (docs/traffic.md).
  hlmpc::TrafficModel traffic = hlmpc::TrafficModel::paper;
  /// The reacting traffic's drivers (--traffic reactive only).
  DriverMix drivers = DriverMix::mix;
};

}  // namespace programs
