/// @file
/// Reading MPC instances from JSON and writing results as JSON (nlohmann-json; the schema is in
/// docs/solve_json.md).
#pragma once

#include <limits>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>

#include "hlmpc/core/exceptions.hpp"
#include "hlmpc/mpc/actuation.hpp"
#include "hlmpc/mpc/decision_layout.hpp"
#include "hlmpc/mpc/solve_result.hpp"

namespace hlmpc::io {

/// One instance read from JSON: the MPC instance plus the per-instance solver options.
template <VehicleModel M>
struct JsonInstance {
  MpcInstance<M> instance;            ///< x0, u_prev, t, x_goal and the tracking term
  MpcSettings<M> settings;            ///< the MPC's settings, with the instance's actuation
  std::optional<std::string> solver;  ///< "structured", "slsqp", ... when given
  std::optional<double> tolerance;    ///< solver tolerance when given
  std::optional<int> max_iterations;  ///< iteration cap when given
};

namespace detail {
template <int N>
Eigen::Matrix<double, N, 1> read_vector(const nlohmann::json& j, const std::string& key,
                                        const std::string& where) {
  const auto& v = j.at(key);
  if (!v.is_array() || static_cast<int>(v.size()) != N) {
    throw invalid_argument(where + key + " = " + v.dump() + ": expected an array of " +
                           std::to_string(N) + " numbers");
  }
  Eigen::Matrix<double, N, 1> out;
  for (int i = 0; i < N; ++i) {
    if (!v[i].is_number()) {
      throw invalid_argument(where + key + "[" + std::to_string(i) + "] = " + v[i].dump() +
                             ": expected a number");
    }
    out(i) = v[i].template get<double>();
  }
  return out;
}

// `base` with the instance's "mpc" ("paper" or "rate-limited") and its "input_rate_lower" /
// "input_rate_upper" (2 numbers each, null for no limit) applied, validated.
template <VehicleModel M>
MpcSettings<M> read_actuation(const nlohmann::json& j, MpcSettings<M> base,
                              const std::string& where) {
  if (j.contains("mpc")) {
    if (!j["mpc"].is_string()) {
      throw invalid_argument(where + "mpc = " + j["mpc"].dump() +
                             ": expected \"paper\" or \"rate-limited\"");
    }
    const std::string name = j["mpc"].get<std::string>();
    const Actuation a = [&] {
      try {
        return actuation_from_name(name);
      } catch (const invalid_argument& e) {
        throw invalid_argument(where + e.what());
      }
    }();
    if constexpr (M::nu == 2) {
      base = with_actuation(base, a);
    } else if (a != Actuation::paper) {
      throw invalid_argument(where + "mpc = \"" + name + "\": needs a two-input model");
    }
  }
  const auto rates = [&](const char* key, Input<M>& bound, double unlimited) {
    if (!j.contains(key)) return;
    const auto& v = j[key];
    if (!v.is_array() || static_cast<int>(v.size()) != M::nu) {
      throw invalid_argument(where + key + " = " + v.dump() + ": expected an array of " +
                             std::to_string(M::nu) + " numbers (null: no limit)");
    }
    for (int i = 0; i < M::nu; ++i) {
      if (v[i].is_null()) {
        bound(i) = unlimited;
      } else if (v[i].is_number()) {
        bound(i) = v[i].template get<double>();
      } else {
        throw invalid_argument(where + key + "[" + std::to_string(i) + "] = " + v[i].dump() +
                               ": expected a number or null");
      }
    }
  };
  rates("input_rate_lower", base.input_rate_lower, -std::numeric_limits<double>::infinity());
  rates("input_rate_upper", base.input_rate_upper, std::numeric_limits<double>::infinity());
  try {
    base.validate();
  } catch (const invalid_argument& e) {
    throw invalid_argument(where + e.what());
  }
  return base;
}
}  // namespace detail

/// Reads one instance object; `where` prefixes error messages (e.g. "instance 3: "). Throws
/// hlmpc::invalid_argument naming the bad key and value.
template <VehicleModel M>
JsonInstance<M> read_instance(const nlohmann::json& j, const MpcSettings<M>& settings,
                              const std::string& where = "") {
  if (!j.is_object())
    throw invalid_argument(where + "instance = " + j.dump() + ": expected an object");
  static const char* known[] = {"x0",
                                "u_prev",
                                "t",
                                "x_goal",
                                "z",
                                "layout",
                                "solver",
                                "tolerance",
                                "max_iterations",
                                "mpc",
                                "input_rate_lower",
                                "input_rate_upper",
                                "goal_velocity"};
  for (const auto& item : j.items()) {
    bool ok = false;
    for (const char* k : known) ok = ok || item.key() == k;
    if (!ok) throw invalid_argument(where + "unknown key \"" + item.key() + "\"");
  }
  for (const char* required : {"x0", "x_goal", "z"}) {
    if (!j.contains(required)) throw invalid_argument(where + "missing key \"" + required + "\"");
  }
  JsonInstance<M> out;
  auto& in = out.instance;
  in.x0 = detail::read_vector<M::nx>(j, "x0", where);
  in.x_goal = detail::read_vector<M::nx>(j, "x_goal", where);
  if (j.contains("u_prev")) in.u_prev = detail::read_vector<M::nu>(j, "u_prev", where);
  if (j.contains("goal_velocity")) {
    in.goal_velocity = detail::read_vector<M::nx>(j, "goal_velocity", where);
  }
  if (j.contains("t")) {
    if (!j["t"].is_number())
      throw invalid_argument(where + "t = " + j["t"].dump() + ": expected a number");
    in.t = j["t"].get<double>();
  }
  if (j.contains("layout") && !j["layout"].is_string()) {
    throw invalid_argument(where + "layout = " + j["layout"].dump() +
                           ": expected \"augmented\" or \"se3\"");
  }
  const std::string layout = j.contains("layout") ? j["layout"].get<std::string>() : "augmented";
  const auto& zj = j["z"];
  if (!zj.is_array()) throw invalid_argument(where + "z = " + zj.dump() + ": expected an array");
  Eigen::VectorXd z(static_cast<Eigen::Index>(zj.size()));
  for (std::size_t i = 0; i < zj.size(); ++i) {
    if (!zj[i].is_number()) {
      throw invalid_argument(where + "z[" + std::to_string(i) + "] = " + zj[i].dump() +
                             ": expected a number");
    }
    z(static_cast<Eigen::Index>(i)) = zj[i].get<double>();
  }
  try {
    if (layout == "augmented") {
      in.tracking = AugmentedLayout::tracking<M>(z, settings);
    } else if (layout == "se3") {
      in.tracking = Se3Layout::tracking<M>(z, settings);
    } else {
      throw invalid_argument("layout = \"" + layout + "\": expected \"augmented\" or \"se3\"");
    }
    in.validate();
  } catch (const invalid_argument& e) {
    throw invalid_argument(where + e.what());
  }
  out.settings = detail::read_actuation(j, settings, where);
  try {
    out.settings.require_reachable(in.u_prev);
  } catch (const invalid_argument& e) {
    throw invalid_argument(where + e.what());
  }
  if (j.contains("solver")) {
    if (!j["solver"].is_string())
      throw invalid_argument(where + "solver = " + j["solver"].dump() + ": expected a string");
    out.solver = j["solver"].get<std::string>();
  }
  if (j.contains("tolerance")) {
    const auto& t = j["tolerance"];
    if (!t.is_number() || !(t.get<double>() > 0)) {
      throw invalid_argument(where + "tolerance = " + t.dump() + ": expected a positive number");
    }
    out.tolerance = t.get<double>();
  }
  if (j.contains("max_iterations")) {
    const auto& m = j["max_iterations"];
    if (!m.is_number_integer() || m.get<int>() < 1) {
      throw invalid_argument(where + "max_iterations = " + m.dump() + ": expected an integer >= 1");
    }
    out.max_iterations = m.get<int>();
  }
  return out;
}

/// A result as JSON: status, iterations, cost, solve_ms, kkt_residual, constraint_violation,
/// message, x (N + 1 rows of nx), u (N rows of nu). Non-finite numbers become null.
template <class M>
nlohmann::json result_to_json(const SolveResult<M>& r) {
  const auto number = [](double v) {
    return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json();
  };
  nlohmann::json j;
  j["status"] = std::string(to_string(r.status));
  j["iterations"] = r.iterations;
  j["cost"] = number(r.cost);
  j["solve_ms"] = r.solve_time * 1e3;
  j["kkt_residual"] = number(r.kkt_residual);
  j["constraint_violation"] = number(r.constraint_violation);
  j["message"] = r.message;
  auto rows = [&](const auto& m) {
    nlohmann::json out = nlohmann::json::array();
    for (int c = 0; c < m.cols(); ++c) {
      nlohmann::json row = nlohmann::json::array();
      for (int i = 0; i < m.rows(); ++i) row.push_back(number(m(i, c)));
      out.push_back(row);
    }
    return out;
  };
  j["x"] = rows(r.x);
  j["u"] = rows(r.u);
  return j;
}

}  // namespace hlmpc::io
