/// @file
/// What the closed-loop runner needs from a traffic scenario, so that users can write their own.
#pragma once

#include <Eigen/Core>
#include <concepts>
#include <cstdint>
#include <span>
#include <string_view>

#include "hlmpc/scenario/geometry.hpp"

namespace hlmpc {

/// Planar pose and longitudinal speed of a vehicle.
struct Pose {
  double x = 0.0;        ///< longitudinal position [m]
  double y = 0.0;        ///< lateral position [m]
  double heading = 0.0;  ///< [rad]
  double speed = 0.0;    ///< longitudinal speed [m/s]
};

/// What the ego body touches.
enum class Contact {
  none,      ///< nothing
  vehicle,   ///< another car
  dead_end,  ///< the closure of the ego lane
  road_edge  ///< the body left the road
};

/// Name of a contact kind ("none", "vehicle", "dead_end", "road_edge").
constexpr std::string_view to_string(Contact c) {
  switch (c) {
    case Contact::none:
      return "none";
    case Contact::vehicle:
      return "vehicle";
    case Contact::dead_end:
      return "dead_end";
    case Contact::road_edge:
      return "road_edge";
  }
  return "unknown";
}

/// One obstacle of a scene, for logging and plotting.
struct Obstacle {
  /// What the obstacle is.
  enum class Kind { flow, front, dead_end };
  OrientedBox body;  ///< its body
  double speed;      ///< its longitudinal speed [m/s]
  Kind kind;         ///< its role
};

/// The observation of Eq. 8: initial ego `(p_x, p_y, phi, v_x)`, chance `(p_x, p_y, v_x)`,
/// nearest front vehicle `(p_x, p_y, v_x)`, unnormalised.
using Observation = Eigen::Matrix<double, 10, 1>;

/// A traffic scenario: sampled from settings and a seed, it owns the traffic, advances it in
/// time, and judges the ego's body. In the numerical scenarios the traffic does not react to the
/// ego, so one seed is one traffic history; a co-simulated one (SumoLaneChangeScenario) learns
/// the ego's pose through the optional `step_ego` (the StepsEgo concept), and its traffic may
/// react.
///
/// - `S(settings, seed)`: a sampled scenario at time 0;
/// - `ego_start()`: the ego's initial pose; `lateral_bounds()`: the MPC's road bounds on p_y;
/// - `chance()`: the gap's current centre and speed (heading unused); `goal()`: the MPC goal
///   `x_g` as a pose; `nearest_front_vehicle()`: the observation's front vehicle;
/// - `advance(dt)`: moves the traffic; `time()`, `time_limit()`;
/// - `contact(ego)`: what the ego's body touches; `merged(ego)`: the success condition;
/// - `obstacles()`, `lane_lines()`: the scene, for logs and plots (the first and last lane line
///   are the road edges).
template <class S>
concept Scenario = std::constructible_from<S, const typename S::Settings&, std::uint64_t> &&
    requires(S& s, const S& cs, const OrientedBox& ego, double dt) {
  typename S::Settings;
  { cs.ego_start() } -> std::convertible_to<Pose>;
  { cs.lateral_bounds() } -> std::convertible_to<Eigen::Vector2d>;
  { cs.chance() } -> std::convertible_to<Pose>;
  { cs.goal() } -> std::convertible_to<Pose>;
  { cs.nearest_front_vehicle() } -> std::convertible_to<Pose>;
  {s.advance(dt)};
  { cs.time() } -> std::convertible_to<double>;
  { cs.time_limit() } -> std::convertible_to<double>;
  { cs.contact(ego) } -> std::same_as<Contact>;
  { cs.merged(ego) } -> std::same_as<bool>;
  { cs.obstacles() } -> std::convertible_to<std::span<const Obstacle>>;
  { cs.lane_lines() } -> std::convertible_to<std::span<const double>>;
};

/// The observation of Eq. 8 for a scenario and the ego's pose.
template <Scenario S>
Observation observe(const S& scenario, const Pose& ego) {
  const Pose c = scenario.chance();
  const Pose f = scenario.nearest_front_vehicle();
  Observation o;
  o << ego.x, ego.y, ego.heading, ego.speed, c.x, c.y, c.speed, f.x, f.y, f.speed;
  return o;
}

}  // namespace hlmpc
