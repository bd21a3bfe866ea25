/// @file
/// The paper's chance-aware lane-change scenario (spec §4): three lanes, a moving gap in dense
/// middle-lane traffic, slow front vehicles and a dead end in the ego lane.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "hlmpc/core/exceptions.hpp"
#include "hlmpc/core/random.hpp"
#include "hlmpc/scenario/geometry.hpp"
#include "hlmpc/scenario/reactive_flow.hpp"
#include "hlmpc/scenario/scenario_concept.hpp"

namespace hlmpc {

/// Settings of LaneChangeScenario; the defaults are curriculum 3 of spec §4. Lanes are numbered
/// from the ego lane (0, centre `ego_lane_y`) upwards, `lane_width` apart.
struct LaneChangeSettings {
  double lane_width = 5.0;    ///< [m]
  double ego_lane_y = -2.5;   ///< centre of the lower (ego) lane [m]
  double lateral_min = -4.0;  ///< MPC road bound on p_y [m]
  double lateral_max = 4.0;   ///< [m]
  double time_limit = 15.0;   ///< episode limit [s]

  double ego_x_mean = 30.0;    ///< ego start p_x ~ N(mean, std) [m]
  double ego_x_std = 2.5;      ///< [m]
  double ego_speed_min = 3.0;  ///< ego start v_x ~ U(min, max) [m/s]
  double ego_speed_max = 8.0;  ///< [m/s]

  double chance_x_mean = 50.0;         ///< gap centre at t = 0, ~ N(mean, std) [m]
  double chance_x_std = 10.0;          ///< [m]
  double gap_length = 12.0;            ///< free length between the bumpers around the gap [m]
  double flow_speed_mean = 4.0;        ///< mu_i of the flow (and gap) speed [m/s]
  double flow_speed_std = 1.0;         ///< sigma_i, stationary standard deviation [m/s]
  double flow_correlation_time = 2.0;  ///< correlation time of the speed process [s]

  double car_length = 4.0;                  ///< every car's body [m]
  double car_width = 2.0;                   ///< [m]
  double flow_pitch = 7.5;                  ///< nominal centre distance of flow cars [m]
  int cars_ahead = 16;                      ///< middle-lane cars ahead of the gap
  int cars_behind = 12;                     ///< middle-lane cars behind the gap
  int upper_lane_cars = 30;                 ///< upper-lane cars, spread around the gap
  double upper_pitch = 10.0;                ///< nominal centre distance in the upper lane [m]
  double deviation_longitudinal_std = 0.3;  ///< per-car deviation from the flow [m]
  double deviation_lateral_std = 0.1;       ///< per-car lateral deviation from the lane centre [m]
  double deviation_correlation_time = 2.0;  ///< [s]

  int front_vehicles = 3;          ///< slow cars in the ego lane, one platoon
  double front_pitch = 7.5;        ///< their centre distance [m]
  double front_speed_min = 0.5;    ///< platoon speed ~ U(min, max) [m/s]
  double front_speed_max = 3.0;    ///< [m/s]
  double front_offset_min = 20.0;  ///< nearest front car at gap centre + U(min, max) [m]
  double front_offset_max = 25.0;  ///< [m]
  double dead_end_offset = 40.0;   ///< dead end this far ahead of the nearest front car's start
  double stop_margin = 1.0;        ///< front cars stop this far before the dead end [m]

  double merge_lateral_tolerance = 0.5;  ///< success: |p_y - gap lane centre| [m]
  double merge_heading_tolerance = 0.1;  ///< success: |phi| [rad]

  /// How the target lane's traffic moves: spec §4's flow, or drivers who react to the ego
  /// (docs/traffic.md; the upper lane, which the ego never reaches, keeps spec §4's flow).
  TrafficModel traffic = TrafficModel::paper;
  ReactiveFlowSettings reactive;  ///< the drivers of TrafficModel::reactive

  /// Curriculum i in {1, 2, 3} of spec §4: flow speed (mu, sigma) = (0, 0), (2, 0.5), (4, 1).
  static LaneChangeSettings curriculum(int i) {
    if (i < 1 || i > 3) {
      throw invalid_argument("curriculum = " + std::to_string(i) + ": must be 1, 2 or 3");
    }
    LaneChangeSettings s;
    constexpr double mean[] = {0.0, 2.0, 4.0}, stddev[] = {0.0, 0.5, 1.0};
    s.flow_speed_mean = mean[i - 1];
    s.flow_speed_std = stddev[i - 1];
    return s;
  }

  /// Throws hlmpc::invalid_argument naming the first bad field.
  void validate() const {
    positive(lane_width, "lane_width");
    finite(ego_lane_y, "ego_lane_y");
    finite(lateral_min, "lateral_min");
    detail::require(std::isfinite(lateral_max) && lateral_max > lateral_min, "lateral_max",
                    lateral_max, "must be finite and above lateral_min");
    positive(time_limit, "time_limit");
    finite(ego_x_mean, "ego_x_mean");
    non_negative(ego_x_std, "ego_x_std");
    range(ego_speed_min, ego_speed_max, "ego_speed_min", "ego_speed_max", 0.0);
    finite(chance_x_mean, "chance_x_mean");
    non_negative(chance_x_std, "chance_x_std");
    positive(gap_length, "gap_length");
    non_negative(flow_speed_mean, "flow_speed_mean");
    non_negative(flow_speed_std, "flow_speed_std");
    positive(flow_correlation_time, "flow_correlation_time");
    positive(car_length, "car_length");
    detail::require(std::isfinite(car_width) && car_width > 0 && car_width < lane_width,
                    "car_width", car_width, "must be positive and below lane_width");
    detail::require(std::isfinite(flow_pitch) && flow_pitch > car_length, "flow_pitch", flow_pitch,
                    "must exceed car_length");
    detail::require(cars_ahead >= 1, "cars_ahead", cars_ahead, "must be at least 1");
    detail::require(cars_behind >= 1, "cars_behind", cars_behind, "must be at least 1");
    detail::require(upper_lane_cars >= 0, "upper_lane_cars", upper_lane_cars,
                    "must be non-negative");
    detail::require(std::isfinite(upper_pitch) && upper_pitch > car_length, "upper_pitch",
                    upper_pitch, "must exceed car_length");
    non_negative(deviation_longitudinal_std, "deviation_longitudinal_std");
    non_negative(deviation_lateral_std, "deviation_lateral_std");
    positive(deviation_correlation_time, "deviation_correlation_time");
    detail::require(front_vehicles >= 1, "front_vehicles", front_vehicles, "must be at least 1");
    detail::require(std::isfinite(front_pitch) && front_pitch > car_length, "front_pitch",
                    front_pitch, "must exceed car_length");
    range(front_speed_min, front_speed_max, "front_speed_min", "front_speed_max", 0.0);
    range(front_offset_min, front_offset_max, "front_offset_min", "front_offset_max", -INFINITY);
    detail::require(std::isfinite(dead_end_offset) &&
                        dead_end_offset > (front_vehicles - 1) * front_pitch + car_length,
                    "dead_end_offset", dead_end_offset, "must leave room for the front vehicles");
    non_negative(stop_margin, "stop_margin");
    positive(merge_lateral_tolerance, "merge_lateral_tolerance");
    positive(merge_heading_tolerance, "merge_heading_tolerance");
    if (traffic == TrafficModel::reactive) reactive.validate();
  }

 private:
  static void finite(double v, const char* name) {
    detail::require(std::isfinite(v), name, v, "must be finite");
  }
  static void positive(double v, const char* name) {
    detail::require(std::isfinite(v) && v > 0, name, v, "must be positive");
  }
  static void non_negative(double v, const char* name) {
    detail::require(std::isfinite(v) && v >= 0, name, v, "must be finite and non-negative");
  }
  static void range(double lo, double hi, const char* lo_name, const char* hi_name, double floor) {
    detail::require(std::isfinite(lo) && lo >= floor, lo_name, lo, "must be finite and in range");
    detail::require(std::isfinite(hi) && hi >= lo, hi_name, hi,
                    "must be finite and >= its minimum");
  }
};

/// The paper's success test: `ego` lies between the bumpers of `rear` and `front` (the cars around
/// the gap), within `merge_lateral_tolerance` of the middle lane's centre and
/// `merge_heading_tolerance` of its direction.
inline bool merged_into_gap(const OrientedBox& ego, const OrientedBox& rear,
                            const OrientedBox& front, const LaneChangeSettings& s) {
  const Eigen::Vector2d ex = ego.longitudinal_extent();
  return ex(0) >= rear.longitudinal_extent()(1) && ex(1) <= front.longitudinal_extent()(0) &&
         std::abs(ego.y - (s.ego_lane_y + s.lane_width)) <= s.merge_lateral_tolerance &&
         std::abs(ego.heading) <= s.merge_heading_tolerance;
}

/// The paper's scenario (spec §4). The gap ("chance") is the 12 m free space between two cars of
/// the middle lane; all middle-lane cars move with one flow speed, an Ornstein-Uhlenbeck process
/// around `flow_speed_mean` (never negative), plus small per-car longitudinal and lateral
/// deviations (their own OU processes). The upper lane carries an independent flow. The front
/// vehicles drive as one slow platoon and stop before the dead end, which closes the ego lane
/// from `dead_end_x()` on. With TrafficModel::paper the traffic does not react to the ego; with
/// TrafficModel::reactive the middle lane's drivers follow their leaders and the ego
/// (observe_ego; docs/traffic.md). Traffic never changes lanes.
class LaneChangeScenario {
 public:
  using Settings = LaneChangeSettings;  ///< its settings

  /// A scenario sampled from `seed`; throws hlmpc::invalid_argument on bad settings.
  LaneChangeScenario(const Settings& settings, std::uint64_t seed)
      : s_(checked(settings)),
        random_(seed),
        ego_start_{random_.normal(s_.ego_x_mean, s_.ego_x_std), s_.ego_lane_y, 0.0,
                   random_.uniform(s_.ego_speed_min, s_.ego_speed_max)},
        chance_x_(random_.normal(s_.chance_x_mean, s_.chance_x_std)),
        flow_(s_.flow_speed_mean, s_.flow_speed_std, s_.flow_correlation_time, random_, 0.0),
        upper_flow_(s_.flow_speed_mean, s_.flow_speed_std, s_.flow_correlation_time, random_, 0.0),
        upper_origin_(chance_x_ + random_.uniform(0.0, s_.upper_pitch)),
        front_speed_(random_.uniform(s_.front_speed_min, s_.front_speed_max)),
        front_start_(chance_x_ + random_.uniform(s_.front_offset_min, s_.front_offset_max)) {
    dead_end_x_ = front_start_ + s_.dead_end_offset;
    const double boundary = 0.5 * (s_.gap_length + s_.car_length);
    for (int i = 0; i < s_.cars_behind; ++i) add_flow_car(-boundary - i * s_.flow_pitch, 1);
    for (int i = 0; i < s_.cars_ahead; ++i) add_flow_car(boundary + i * s_.flow_pitch, 1);
    const int upper_behind = s_.upper_lane_cars / 3;
    for (int i = 0; i < s_.upper_lane_cars; ++i) {
      add_flow_car((i - upper_behind) * s_.upper_pitch, 2);
    }
    for (int i = 0; i < s_.front_vehicles; ++i) {
      obstacles_.push_back({box(0.0, s_.ego_lane_y), front_speed_, Obstacle::Kind::front});
    }
    const double closure = 100.0;  // the dead end closes the ego lane from dead_end_x on
    obstacles_.push_back(
        {OrientedBox{dead_end_x_ + 0.5 * closure, s_.ego_lane_y, 0.0, closure, s_.lane_width}, 0.0,
         Obstacle::Kind::dead_end});
    for (int i = 0; i <= 3; ++i) lane_lines_.push_back(lane_y(0) + (i - 0.5) * s_.lane_width);
    if (s_.traffic == TrafficModel::reactive) start_reactive_lane(seed);
    place_traffic();
  }

  /// The settings.
  const Settings& settings() const { return s_; }
  /// The ego's initial pose.
  Pose ego_start() const { return ego_start_; }
  /// MPC road bounds on p_y.
  Eigen::Vector2d lateral_bounds() const { return {s_.lateral_min, s_.lateral_max}; }
  /// Gap centre and flow speed now (reacting traffic: the centre and mean speed of the two cars
  /// around the gap).
  Pose chance() const {
    if (s_.traffic == TrafficModel::paper) return {chance_x_, lane_y(1), 0.0, flow_.value()};
    const Obstacle& rear = obstacles_[0];
    const Obstacle& front = obstacles_[s_.cars_behind];
    return {0.5 * (rear.body.x + front.body.x), lane_y(1), 0.0, 0.5 * (rear.speed + front.speed)};
  }
  /// The MPC goal `x_g = [p_x^c, 2.5, 0, v_x^c, 0, 0]` as a pose.
  Pose goal() const { return chance(); }
  /// The platoon's rearmost car (the one the ego meets first).
  Pose nearest_front_vehicle() const {
    const Obstacle& f = obstacles_[front_index_];
    return {f.body.x, f.body.y, 0.0, f.speed};
  }
  /// Where the dead end closes the ego lane [m].
  double dead_end_x() const { return dead_end_x_; }
  /// Episode time [s].
  double time() const { return time_; }
  /// Episode limit [s].
  double time_limit() const { return s_.time_limit; }
  /// Every car and the dead end, as of time().
  std::span<const Obstacle> obstacles() const { return obstacles_; }
  /// Lane lines from the lower road edge to the upper one [m].
  std::span<const double> lane_lines() const { return lane_lines_; }

  /// What the reacting traffic sees of the ego at this step (its body and longitudinal speed),
  /// for the next advance(). The paper's traffic ignores it.
  void observe_ego(const OrientedBox& ego, double speed) {
    if (s_.traffic == TrafficModel::paper) return;
    const Eigen::Vector2d ex = ego.longitudinal_extent();
    const double lane_line = lane_y(0) + 0.5 * s_.lane_width;
    ego_.rear = ex(0);
    ego_.front = ex(1);
    ego_.speed = speed;
    ego_.in_lane = ego.lateral_extent()(1) > lane_line + s_.reactive.lane_overlap;
    ego_.intends = ego.y - lane_y(0) >= s_.reactive.intention_offset;
    ego_seen_ = true;
    if (ego_.in_lane && !new_follower_) {
      const std::size_t k = middle_.first_behind(ego_.rear);
      if (k < middle_.size()) new_follower_ = k;
    }
  }

  /// The strongest braking [m/s^2] of the new follower (the car behind the ego in the target
  /// lane when the ego entered it) since then, while the ego was its leader (the braking the ego
  /// imposed on it, MOBIL's measure); NaN before the ego entered or with the paper's traffic.
  double new_follower_braking() const {
    return new_follower_ ? std::max(0.0, -new_follower_lowest_acceleration_) : NAN;
  }

  /// Moves the traffic forward by dt [s].
  void advance(double dt) {
    detail::require(std::isfinite(dt) && dt > 0, "dt", dt, "must be positive");
    if (s_.traffic == TrafficModel::reactive) {
      middle_.advance(dt, flow_.value(), ego_seen_ ? &ego_ : nullptr);
      if (new_follower_ && middle_.ego_follower() == *new_follower_) {
        new_follower_lowest_acceleration_ =
            std::min(new_follower_lowest_acceleration_, middle_.ego_follower_acceleration());
      }
    }
    chance_x_ += flow_.value() * dt;
    upper_origin_ += upper_flow_.value() * dt;
    flow_.advance(dt, random_);
    upper_flow_.advance(dt, random_);
    for (auto& d : deviations_) {
      d.longitudinal.advance(dt, random_);
      d.lateral.advance(dt, random_);
    }
    time_ += dt;
    place_traffic();
  }

  /// What the ego body touches: a car or the dead end first, else the road edges.
  Contact contact(const OrientedBox& ego) const {
    const Eigen::Vector2d ex = ego.longitudinal_extent();
    for (const Obstacle& o : obstacles_) {
      const Eigen::Vector2d ox = o.body.longitudinal_extent();
      if (ox(1) < ex(0) || ox(0) > ex(1)) continue;  // cheap rejection before the SAT test
      if (overlaps(ego, o.body)) {
        return o.kind == Obstacle::Kind::dead_end ? Contact::dead_end : Contact::vehicle;
      }
    }
    if (leaves_band(ego, lane_lines_.front(), lane_lines_.back())) return Contact::road_edge;
    return Contact::none;
  }

  /// Success condition (merged_into_gap): the body lies between the bumpers around the gap,
  /// within `merge_lateral_tolerance` of the gap lane's centre, heading within
  /// `merge_heading_tolerance`.
  bool merged(const OrientedBox& ego) const {
    return merged_into_gap(ego, obstacles_[0].body, obstacles_[s_.cars_behind].body, s_);
  }

 private:
  struct Deviation {
    OrnsteinUhlenbeck longitudinal, lateral;
  };

  static const Settings& checked(const Settings& s) {
    s.validate();
    return s;
  }
  double lane_y(int lane) const { return s_.ego_lane_y + lane * s_.lane_width; }
  OrientedBox box(double x, double y) const { return {x, y, 0.0, s_.car_length, s_.car_width}; }
  void add_flow_car(double offset, int lane) {
    offsets_.push_back(offset);
    deviations_.push_back(
        {{0.0, s_.deviation_longitudinal_std, s_.deviation_correlation_time, random_},
         {0.0, s_.deviation_lateral_std, s_.deviation_correlation_time, random_}});
    obstacles_.push_back({box(0.0, lane_y(lane)), 0.0, Obstacle::Kind::flow});
  }
  // The middle lane's drivers for TrafficModel::reactive, rearmost first: their types drawn
  // from a stream of their own (the paper's draws stay as they are), at spec §4's positions
  // moved apart to each driver's own equilibrium gap at the flow's speed, the gap kept at least
  // as long as it is.
  void start_reactive_lane(std::uint64_t seed) {
    Random drivers(derive_seed(seed, 0x64726976657273));
    const auto& mix = s_.reactive.mix;
    const double total = mix[0] + mix[1] + mix[2];
    const int n = s_.cars_behind + s_.cars_ahead;
    std::vector<DriverType> types(n);
    for (auto& t : types) {
      const double u = drivers.uniform() * total;
      t = u < mix[0]            ? DriverType::yielding
          : u < mix[0] + mix[1] ? DriverType::ignoring
                                : DriverType::closing;
    }
    // order[k]: the obstacle index of the k-th car from the rear.
    order_.clear();
    for (int i = s_.cars_behind - 1; i >= 0; --i) order_.push_back(i);
    for (int i = 0; i < s_.cars_ahead; ++i) order_.push_back(s_.cars_behind + i);
    const double v = flow_.value();
    std::vector<double> x(n), speeds(n, v);
    std::vector<DriverType> ordered(n);
    for (int k = 0; k < n; ++k) ordered[k] = types[order_[k]];
    const auto spaced = [&](int k, double paper_gap) {  // car k's gap to car k + 1
      return std::max(paper_gap, desired_gap(s_.reactive.of(ordered[k]), v, 0.0));
    };
    const int rear_of_gap = s_.cars_behind - 1;  // k of the car behind the gap
    const double paper_gap = s_.flow_pitch - s_.car_length;
    x[rear_of_gap + 1] = chance_x_ + 0.5 * (s_.gap_length + s_.car_length);
    for (int k = rear_of_gap + 2; k < n; ++k) {
      x[k] = x[k - 1] + s_.car_length + spaced(k - 1, paper_gap);
    }
    x[rear_of_gap] = x[rear_of_gap + 1] - s_.car_length - spaced(rear_of_gap, s_.gap_length);
    for (int k = rear_of_gap - 1; k >= 0; --k) {
      x[k] = x[k + 1] - s_.car_length - spaced(k, paper_gap);
    }
    middle_ = ReactiveLane(s_.reactive, s_.car_length, std::move(x), std::move(speeds),
                           std::move(ordered));
  }

  void place_traffic() {
    const int middle = s_.cars_behind + s_.cars_ahead;
    for (std::size_t i = 0; i < offsets_.size(); ++i) {
      const bool in_middle = static_cast<int>(i) < middle;
      Obstacle& o = obstacles_[i];
      o.body.x = (in_middle ? chance_x_ : upper_origin_) + offsets_[i] +
                 deviations_[i].longitudinal.value();
      o.body.y = lane_y(in_middle ? 1 : 2) + deviations_[i].lateral.value();
      o.speed = in_middle ? flow_.value() : upper_flow_.value();
    }
    for (std::size_t k = 0; k < order_.size(); ++k) {  // the reacting drivers, where they are
      Obstacle& o = obstacles_[order_[k]];
      o.body.x = middle_.position(k);
      o.speed = middle_.speed(k);
    }
    front_index_ = offsets_.size();
    for (int i = 0; i < s_.front_vehicles; ++i) {
      Obstacle& o = obstacles_[front_index_ + i];
      const double free_x = front_start_ + i * s_.front_pitch + front_speed_ * time_;
      const double stop_x = dead_end_x_ - s_.stop_margin - 0.5 * s_.car_length -
                            (s_.front_vehicles - 1 - i) * s_.front_pitch;
      o.body.x = std::min(free_x, stop_x);
      o.speed = free_x < stop_x ? front_speed_ : 0.0;
    }
  }

  Settings s_;
  Random random_;
  Pose ego_start_;
  double chance_x_;
  OrnsteinUhlenbeck flow_, upper_flow_;
  double upper_origin_;
  double front_speed_, front_start_, dead_end_x_ = 0.0;
  double time_ = 0.0;
  std::vector<double> offsets_;
  std::vector<Deviation> deviations_;
  std::vector<Obstacle> obstacles_;  // middle lane (behind, ahead), upper lane, front, dead end
  std::size_t front_index_ = 0;
  std::vector<double> lane_lines_;
  ReactiveLane middle_;             // TrafficModel::reactive: the middle lane's drivers
  std::vector<std::size_t> order_;  // their obstacle indices, rearmost first
  ReactiveLane::Ego ego_;           // what they saw of the ego
  bool ego_seen_ = false;
  std::optional<std::size_t> new_follower_;      // its index in middle_, once the ego entered
  double new_follower_lowest_acceleration_ = 0;  // since then [m/s^2]
};

}  // namespace hlmpc
