/// @file
/// The authors' reference implementation's simplified two-lane world (spec §4b), written against
/// the same Scenario concept as the paper's scenario.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <numbers>
#include <span>
#include <string>
#include <vector>

#include "hlmpc/core/exceptions.hpp"
#include "hlmpc/core/random.hpp"
#include "hlmpc/scenario/geometry.hpp"
#include "hlmpc/scenario/scenario_concept.hpp"

namespace hlmpc {

/// Settings of ReferenceScenario; the defaults are its curriculum 3.
struct ReferenceScenarioSettings {
  double lane_width = 6.0;         ///< two lanes, centres at -lane_width/2 (ego) and +lane_width/2
  double lateral_min = -3.5;       ///< MPC road bound on p_y [m]
  double lateral_max = 3.5;        ///< [m]
  double time_limit = 15.0;        ///< [s]
  double ego_x_min = 5.0;          ///< ego p_x ~ U(min, max) [m]
  double ego_x_max = 35.0;         ///< [m]
  double ego_speed_min = 3.0;      ///< ego v_x ~ U(min, max) [m/s]
  double ego_speed_max = 8.0;      ///< [m/s]
  double gap_offset_min = 10.0;    ///< gap centre = ego p_x + U(min, max) [m]
  double gap_offset_max = 30.0;    ///< [m]
  double gap_speed_min = 2.0;      ///< constant gap speed ~ U(min, max) [m/s]
  double gap_speed_max = 4.0;      ///< [m/s]
  double gap_length = 12.0;        ///< [m]
  double traffic_end = 120.0;      ///< the blocks span [0, c - gap/2] and [c + gap/2, end] [m]
  double block_width = 2.0;        ///< [m]
  double front_offset_min = 20.0;  ///< front vehicle at gap centre + U(min, max) [m]
  double front_offset_max = 25.0;  ///< [m]
  double front_speed_min = 0.5;    ///< [m/s]
  double front_speed_max = 3.0;    ///< [m/s]
  double car_length = 4.0;         ///< front vehicle body [m]
  double car_width = 2.0;          ///< [m]
  double goal_ahead = 2.0;         ///< goal p_x = gap centre + goal_ahead [m]
  double success_threshold = std::numbers::pi / 2;  ///< 0.5 |goal - p| + 5 |phi| below this

  /// Curriculum i in {1, 2, 3} of spec §4b.
  static ReferenceScenarioSettings curriculum(int i) {
    if (i < 1 || i > 3) {
      throw invalid_argument("curriculum = " + std::to_string(i) + ": must be 1, 2 or 3");
    }
    ReferenceScenarioSettings s;
    constexpr double off_lo[] = {15, 15, 10}, off_hi[] = {55, 40, 30};
    constexpr double v_lo[] = {0, 0.5, 2}, v_hi[] = {0, 2, 4};
    constexpr double front_lo[] = {15, 15, 20};
    constexpr double threshold[] = {std::numbers::pi / 4, std::numbers::pi / 3,
                                    std::numbers::pi / 2};
    s.gap_offset_min = off_lo[i - 1];
    s.gap_offset_max = off_hi[i - 1];
    s.gap_speed_min = v_lo[i - 1];
    s.gap_speed_max = v_hi[i - 1];
    s.front_offset_min = front_lo[i - 1];
    s.success_threshold = threshold[i - 1];
    return s;
  }

  /// Throws hlmpc::invalid_argument naming the first bad field.
  void validate() const {
    detail::require(std::isfinite(lane_width) && lane_width > 0, "lane_width", lane_width,
                    "must be positive");
    detail::require(std::isfinite(lateral_min), "lateral_min", lateral_min, "must be finite");
    detail::require(std::isfinite(lateral_max) && lateral_max > lateral_min, "lateral_max",
                    lateral_max, "must be finite and above lateral_min");
    detail::require(std::isfinite(time_limit) && time_limit > 0, "time_limit", time_limit,
                    "must be positive");
    range(ego_x_min, ego_x_max, "ego_x_max");
    range(ego_speed_min, ego_speed_max, "ego_speed_max");
    detail::require(ego_speed_min >= 0, "ego_speed_min", ego_speed_min, "must be non-negative");
    range(gap_offset_min, gap_offset_max, "gap_offset_max");
    range(gap_speed_min, gap_speed_max, "gap_speed_max");
    detail::require(gap_speed_min >= 0, "gap_speed_min", gap_speed_min, "must be non-negative");
    detail::require(std::isfinite(gap_length) && gap_length > 0, "gap_length", gap_length,
                    "must be positive");
    detail::require(std::isfinite(traffic_end), "traffic_end", traffic_end, "must be finite");
    detail::require(std::isfinite(block_width) && block_width > 0, "block_width", block_width,
                    "must be positive");
    range(front_offset_min, front_offset_max, "front_offset_max");
    range(front_speed_min, front_speed_max, "front_speed_max");
    detail::require(std::isfinite(car_length) && car_length > 0, "car_length", car_length,
                    "must be positive");
    detail::require(std::isfinite(car_width) && car_width > 0, "car_width", car_width,
                    "must be positive");
    detail::require(std::isfinite(goal_ahead), "goal_ahead", goal_ahead, "must be finite");
    detail::require(std::isfinite(success_threshold) && success_threshold > 0, "success_threshold",
                    success_threshold, "must be positive");
  }

 private:
  static void range(double lo, double hi, const char* hi_name) {
    detail::require(std::isfinite(lo) && std::isfinite(hi) && hi >= lo, hi_name, hi,
                    "must be finite and not below its minimum");
  }
};

/// The reference implementation's world: the ego lane (centre `-lane_width / 2`) and the target
/// lane (`+lane_width / 2`), whose traffic is two rigid blocks around the gap, moving with it at a
/// constant speed; one slow front vehicle in the ego lane; no dead end.
class ReferenceScenario {
 public:
  using Settings = ReferenceScenarioSettings;  ///< its settings

  /// A scenario sampled from `seed`; throws hlmpc::invalid_argument on bad settings.
  ReferenceScenario(const Settings& settings, std::uint64_t seed) : s_(settings), random_(seed) {
    s_.validate();
    const double half = 0.5 * s_.lane_width;
    ego_start_ = {random_.uniform(s_.ego_x_min, s_.ego_x_max), -half, 0.0,
                  random_.uniform(s_.ego_speed_min, s_.ego_speed_max)};
    gap_x_ = ego_start_.x + random_.uniform(s_.gap_offset_min, s_.gap_offset_max);
    gap_speed_ = random_.uniform(s_.gap_speed_min, s_.gap_speed_max);
    const double front_x = gap_x_ + random_.uniform(s_.front_offset_min, s_.front_offset_max);
    const double front_speed = random_.uniform(s_.front_speed_min, s_.front_speed_max);
    const double g = 0.5 * s_.gap_length;
    const double rear_length = std::max(gap_x_ - g, 0.1);
    const double ahead_length = std::max(s_.traffic_end - (gap_x_ + g), 0.1);
    obstacles_ = {
        {{gap_x_ - g - 0.5 * rear_length, half, 0.0, rear_length, s_.block_width},
         gap_speed_,
         Obstacle::Kind::flow},
        {{gap_x_ + g + 0.5 * ahead_length, half, 0.0, ahead_length, s_.block_width},
         gap_speed_,
         Obstacle::Kind::flow},
        {{front_x, -half, 0.0, s_.car_length, s_.car_width}, front_speed, Obstacle::Kind::front}};
    lane_lines_ = {-s_.lane_width, 0.0, s_.lane_width};
  }

  /// The settings.
  const Settings& settings() const { return s_; }
  /// The ego's initial pose.
  Pose ego_start() const { return ego_start_; }
  /// MPC road bounds on p_y.
  Eigen::Vector2d lateral_bounds() const { return {s_.lateral_min, s_.lateral_max}; }
  /// Gap centre and speed now.
  Pose chance() const { return {gap_x_, 0.5 * s_.lane_width, 0.0, gap_speed_}; }
  /// The goal: `goal_ahead` metres ahead of the gap centre, in the target lane's centre.
  Pose goal() const { return {gap_x_ + s_.goal_ahead, 0.5 * s_.lane_width, 0.0, gap_speed_}; }
  /// The front vehicle.
  Pose nearest_front_vehicle() const {
    const Obstacle& f = obstacles_[2];
    return {f.body.x, f.body.y, 0.0, f.speed};
  }
  /// Episode time [s].
  double time() const { return time_; }
  /// Episode limit [s].
  double time_limit() const { return s_.time_limit; }
  /// The two blocks and the front vehicle.
  std::span<const Obstacle> obstacles() const { return obstacles_; }
  /// Road edges and the lane line [m].
  std::span<const double> lane_lines() const { return lane_lines_; }

  /// Moves everything at its constant speed for dt [s].
  void advance(double dt) {
    detail::require(std::isfinite(dt) && dt > 0, "dt", dt, "must be positive");
    for (Obstacle& o : obstacles_) o.body.x += o.speed * dt;
    gap_x_ += gap_speed_ * dt;
    time_ += dt;
  }

  /// What the ego body touches.
  Contact contact(const OrientedBox& ego) const {
    for (const Obstacle& o : obstacles_) {
      if (overlaps(ego, o.body)) return Contact::vehicle;
    }
    if (leaves_band(ego, lane_lines_.front(), lane_lines_.back())) return Contact::road_edge;
    return Contact::none;
  }

  /// The reference success test: `0.5 |goal_xy - p_xy| + 5 |phi| < success_threshold`.
  bool merged(const OrientedBox& ego) const {
    const Pose g = goal();
    return 0.5 * std::hypot(g.x - ego.x, g.y - ego.y) + 5.0 * std::abs(ego.heading) <
           s_.success_threshold;
  }

 private:
  Settings s_;
  Random random_;
  Pose ego_start_;
  double gap_x_ = 0.0, gap_speed_ = 0.0, time_ = 0.0;
  std::vector<Obstacle> obstacles_;
  std::vector<double> lane_lines_;
};

}  // namespace hlmpc
