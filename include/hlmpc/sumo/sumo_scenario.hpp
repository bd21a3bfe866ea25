/// @file
/// The paper's lane-change scenario co-simulated in SUMO: the traffic is SUMO's (IDM car
/// following, lane changes off), the ego is hlmpc's vehicle model, placed in SUMO every step.
/// The scenario works in the road's centreline frame, so the MPC, the observation and the episode
/// runner see the same straight-road world as in the numerical simulator.
#pragma once

#include <libsumo/libsumo.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <numbers>
#include <span>
#include <string>
#include <unordered_map>
#include <vector>

#include "hlmpc/core/concepts.hpp"
#include "hlmpc/core/exceptions.hpp"
#include "hlmpc/core/types.hpp"
#include "hlmpc/io/atomic_file.hpp"
#include "hlmpc/scenario/centreline.hpp"
#include "hlmpc/scenario/geometry.hpp"
#include "hlmpc/scenario/lane_change_scenario.hpp"
#include "hlmpc/scenario/scenario_concept.hpp"
#include "hlmpc/sumo/sumo_network.hpp"
#include "hlmpc/sumo/sumo_session.hpp"

namespace hlmpc {

/// Settings of SumoLaneChangeScenario.
struct SumoLaneChangeSettings {
  /// The numerical scenario whose time-0 layout (cars, gap, front platoon, dead end) and flow
  /// speed processes the SUMO run starts from; one seed gives the same start in both simulators.
  LaneChangeSettings traffic;
  SumoNetworkSettings network;  ///< the road
  double step_length = 0.1;     ///< SUMO's step [s]; advance(dt) needs dt equal to it
  double time_headway = 0.5;    ///< IDM desired time headway of the traffic [s]
  double accel = 2.6;           ///< IDM maximum acceleration [m/s^2]
  double decel = 4.5;           ///< IDM comfortable deceleration [m/s^2]

  /// Curriculum i of the numerical scenario, on the default straight road.
  static SumoLaneChangeSettings curriculum(int i) {
    SumoLaneChangeSettings s;
    s.traffic = LaneChangeSettings::curriculum(i);
    return s;
  }

  /// Throws hlmpc::invalid_argument naming the first bad field.
  void validate() const {
    traffic.validate();
    network.validate();
    detail::require(network.lane_width == traffic.lane_width, "network.lane_width",
                    network.lane_width, "must equal traffic.lane_width");
    detail::require(traffic.ego_lane_y == -0.5 * traffic.lane_width, "traffic.ego_lane_y",
                    traffic.ego_lane_y, "must be -lane_width / 2 (the centreline is lane line 1)");
    detail::require(std::isfinite(step_length) && step_length > 0 && step_length <= 1,
                    "step_length", step_length, "must be in (0, 1] s");
    detail::require(std::isfinite(time_headway) && time_headway > 0, "time_headway", time_headway,
                    "must be positive");
    detail::require(std::isfinite(accel) && accel > 0, "accel", accel, "must be positive");
    detail::require(std::isfinite(decel) && decel > 0, "decel", decel, "must be positive");
  }
};

/// The lane-change scenario in SUMO (satisfies Scenario and StepsEgo).
///
/// It is sampled exactly like LaneChangeScenario (which it runs alongside for the flow speeds):
/// at time 0 every car stands where the numerical scenario puts it, on its lane's centre, shifted
/// along the road so that the dead end falls where SUMO's ego lane ends. From then on SUMO moves
/// the traffic: the frontmost car of the middle and of the upper lane follows the numerical
/// scenario's flow speed, and every other car follows its leader under IDM. The car behind the
/// gap keeps a standstill distance of about the gap's length, so the chance persists; the front
/// platoon drives at its speed to the end of the ego lane and waits there. Unlike in the
/// numerical simulator, the traffic reacts to the ego: once the ego is in their lane, SUMO's cars
/// brake for it.
///
/// SUMO starts lazily, at the first step_ego or advance: constructing a scenario to read its
/// observation or bounds costs nothing. libsumo runs one simulation per process, so only one
/// scenario of a process can be stepping at a time (a second one throws std::logic_error).
class SumoLaneChangeScenario {
 public:
  using Settings = SumoLaneChangeSettings;  ///< its settings

  /// A scenario sampled from `seed`; throws hlmpc::invalid_argument on bad settings.
  SumoLaneChangeScenario(const Settings& settings, std::uint64_t seed)
      : s_(checked(settings)),
        seed_(seed),
        reference_(s_.traffic, seed),
        network_(&detail::SumoSession::instance().network(s_.network)),
        shift_(network_->ego_lane_end_s() - reference_.dead_end_x()) {
    const auto all = reference_.obstacles();
    for (std::size_t i = 0; i + 1 < all.size(); ++i) obstacles_.push_back(all[i]);
    obstacles_.push_back(all.back());  // the dead end, fixed
    world_bodies_.resize(obstacles_.size() - 1);
    for (std::size_t i = 0; i + 1 < obstacles_.size(); ++i) {
      world_bodies_[i] = to_world_box(obstacles_[i].body);
    }
    active_.assign(obstacles_.size() - 1, true);
    const auto lines = reference_.lane_lines();
    lane_lines_.assign(lines.begin(), lines.end());
  }

  SumoLaneChangeScenario(const SumoLaneChangeScenario&) = delete;
  SumoLaneChangeScenario& operator=(const SumoLaneChangeScenario&) = delete;
  ~SumoLaneChangeScenario() { detail::SumoSession::instance().release(this); }

  /// The settings.
  const Settings& settings() const { return s_; }
  /// The ego's initial pose (frame).
  Pose ego_start() const { return reference_.ego_start(); }
  /// MPC road bounds on p_y.
  Eigen::Vector2d lateral_bounds() const { return reference_.lateral_bounds(); }
  /// The gap: the middle of the free space between the two cars around it, and their mean speed.
  Pose chance() const {
    const Obstacle& rear = obstacles_[0];
    const Obstacle& front = obstacles_[s_.traffic.cars_behind];
    const double x =
        0.5 * (rear.body.longitudinal_extent()(1) + front.body.longitudinal_extent()(0));
    return {x, s_.traffic.ego_lane_y + s_.traffic.lane_width, 0.0,
            0.5 * (rear.speed + front.speed)};
  }
  /// The MPC goal: the chance.
  Pose goal() const { return chance(); }
  /// The front platoon's rearmost car.
  Pose nearest_front_vehicle() const {
    const Obstacle& f = obstacles_[front_index()];
    return {f.body.x, f.body.y, 0.0, f.speed};
  }
  /// Where the dead end closes the ego lane (frame) [m].
  double dead_end_x() const { return reference_.dead_end_x(); }
  /// Episode time [s].
  double time() const { return time_; }
  /// Episode limit [s].
  double time_limit() const { return s_.traffic.time_limit; }
  /// The cars (in the frame) and the dead end.
  std::span<const Obstacle> obstacles() const { return obstacles_; }
  /// Lane lines from the lower road edge to the upper one (frame) [m].
  std::span<const double> lane_lines() const { return lane_lines_; }

  /// Frame arc length minus scenario p_x [m]: where the scenario sits on the road.
  double shift() const { return shift_; }
  /// The road's centreline.
  const Centreline& centreline() const { return network_->centreline(); }
  /// Whether SUMO reported a collision of the ego in the last step.
  bool sumo_collision() const { return sumo_collision_; }
  /// Number of vehicles in the simulation (0 before it starts).
  int vehicle_count() const { return started_ ? libsumo::Vehicle::getIDCount() : 0; }

  /// The world pose of a scenario-frame pose.
  WorldPose to_world(double x, double y, double heading) const {
    return centreline().to_world({x + shift_, y, heading});
  }

  /// Steps the ego with the model, one step of dt under `u` (move_ego).
  template <VehicleModel M>
  State<M> step_ego(const M& model, const State<M>& x, const Input<M>& u, double dt) {
    return move_ego(x, [&](const State<M>& world) { return model.step(world, u, dt); });
  }

  /// Moves the ego one step: `step_in_world(state)` integrates the car in the world frame (so
  /// the road's curvature acts on it; the closed loop passes its plant), the result goes back
  /// to the scenario frame, and the ego is placed in SUMO there.
  template <class StateVector, class StepInWorld>
  StateVector move_ego(const StateVector& x, StepInWorld&& step_in_world) {
    static_assert(StateVector::RowsAtCompileTime >= 3,
                  "the ego's states 0..2 must be (p_x, p_y, phi)");
    start();
    const WorldPose w = to_world(x(0), x(1), x(2));
    StateVector world_state = x;
    world_state(0) = w.x;
    world_state(1) = w.y;
    world_state(2) = w.heading;
    const StateVector next_world = step_in_world(world_state);
    if (!next_world.allFinite()) return next_world;  // the runner stops on it
    const FramePose f = centreline().to_frame({next_world(0), next_world(1), next_world(2)});
    StateVector next = next_world;
    next(0) = f.s - shift_;
    next(1) = f.d;
    next(2) = x(2) + std::remainder(f.heading - x(2), 2 * std::numbers::pi);  // no jump at pi
    const double half = 0.5 * s_.traffic.car_length;
    libsumo::Vehicle::moveToXY(ego_id, "", -1, next_world(0) + half * std::cos(next_world(2)),
                               next_world(1) + half * std::sin(next_world(2)),
                               navigation_degrees(next_world(2)), 2);
    return next;
  }

  /// One SUMO step of dt (which must equal settings().step_length).
  void advance(double dt) {
    detail::require(std::isfinite(dt) && std::abs(dt - s_.step_length) < 1e-9, "dt", dt,
                    "must equal the SUMO step length");
    start();
    for (const auto& [index, lane] : leaders_) {
      if (!active_[index]) continue;
      libsumo::Vehicle::setSpeed(ids_[index], lane_speed(lane));
    }
    libsumo::Simulation::step();
    sumo_collision_ = false;
    for (const libsumo::TraCICollision& c : libsumo::Simulation::getCollisions()) {
      if (c.collider == ego_id || c.victim == ego_id) sumo_collision_ = true;
    }
    for (const std::string& id : libsumo::Simulation::getArrivedIDList()) {
      const auto it = index_.find(id);
      if (it != index_.end()) active_[it->second] = false;
    }
    read_traffic();
    reference_.advance(dt);
    time_ += dt;
  }

  /// What the ego body (frame) touches: a collision SUMO reported in the last step, else our
  /// own check (cars in the world frame, the dead end and the road edges in the frame).
  Contact contact(const OrientedBox& ego) const {
    if (sumo_collision_) return Contact::vehicle;
    return geometric_contact(ego);
  }

  /// hlmpc's own contact check only.
  Contact geometric_contact(const OrientedBox& ego) const {
    const OrientedBox ego_world = to_world_box(ego);
    const Eigen::Vector2d ex = ego.longitudinal_extent();
    for (std::size_t i = 0; i < world_bodies_.size(); ++i) {
      if (!active_[i]) continue;
      const Eigen::Vector2d ox = obstacles_[i].body.longitudinal_extent();
      if (ox(1) < ex(0) - 1.0 || ox(0) > ex(1) + 1.0) continue;  // cheap rejection
      if (overlaps(ego_world, world_bodies_[i])) return Contact::vehicle;
    }
    if (overlaps(ego, obstacles_.back().body)) return Contact::dead_end;
    if (leaves_band(ego, lane_lines_.front(), lane_lines_.back())) return Contact::road_edge;
    return Contact::none;
  }

  /// Success: the numerical scenario's test (merged_into_gap), on SUMO's positions.
  bool merged(const OrientedBox& ego) const {
    return merged_into_gap(ego, obstacles_[0].body, obstacles_[s_.traffic.cars_behind].body,
                           s_.traffic);
  }

  /// SUMO's id of the ego vehicle.
  static constexpr const char* ego_id = "ego";

 private:
  enum class Lane { middle, upper, front };

  static const Settings& checked(const Settings& s) {
    s.validate();
    return s;
  }
  static double navigation_degrees(double heading) {
    return 90.0 - heading * 180.0 / std::numbers::pi;
  }

  std::size_t front_index() const {
    return static_cast<std::size_t>(s_.traffic.cars_behind + s_.traffic.cars_ahead +
                                    s_.traffic.upper_lane_cars);
  }
  Lane lane_of(std::size_t i) const {
    const std::size_t middle = s_.traffic.cars_behind + s_.traffic.cars_ahead;
    return i < middle ? Lane::middle : i < front_index() ? Lane::upper : Lane::front;
  }
  double lane_speed(Lane lane) const {
    const auto ref = reference_.obstacles();
    return lane == Lane::middle ? reference_.chance().speed : ref[front_index() - 1].speed;
  }

  OrientedBox to_world_box(const OrientedBox& b) const {
    const WorldPose w = to_world(b.x, b.y, b.heading);
    return {w.x, w.y, w.heading, b.length, b.width};
  }

  // Loads this scenario's traffic into SUMO and inserts it (one SUMO step, SUMO time 0.1 being
  // scenario time 0).
  void start() {
    if (started_) return;
    auto& session = detail::SumoSession::instance();
    session.acquire(this);
    const auto routes = session.directory() / "traffic.rou.xml";
    write_file_atomically(routes, route_file());
    const std::string seed = std::to_string(seed_ % 2147483647u);
    libsumo::Simulation::load({"-n",
                               network_->net_file().string(),
                               "-r",
                               routes.string(),
                               "--step-length",
                               SumoNetwork::number(s_.step_length),
                               "--begin",
                               "0",
                               "--collision.action",
                               "warn",
                               "--collision.check-junctions",
                               "true",
                               "--collision.mingap-factor",
                               "0",
                               "--time-to-teleport",
                               "-1",
                               "--no-step-log",
                               "true",
                               "--no-warnings",
                               "true",
                               "--duration-log.disable",
                               "true",
                               "--seed",
                               seed});
    libsumo::Simulation::step();
    const int expected = static_cast<int>(ids_.size()) + 1;
    if (libsumo::Vehicle::getIDCount() != expected) {
      throw std::runtime_error("SUMO inserted " + std::to_string(libsumo::Vehicle::getIDCount()) +
                               " of the scenario's " + std::to_string(expected) + " vehicles");
    }
    for (const std::string& id : ids_) libsumo::Vehicle::setLaneChangeMode(id, 0);
    for (const auto& leader : leaders_) libsumo::Vehicle::setSpeedMode(ids_[leader.first], 0);
    libsumo::Vehicle::setLaneChangeMode(ego_id, 0);
    libsumo::Vehicle::setSpeedMode(ego_id, 0);
    started_ = true;
    read_traffic();
  }

  // The route file: vehicle types, two routes, and every vehicle at its time-0 place.
  std::string route_file() {
    const LaneChangeSettings& t = s_.traffic;
    const double v_flow = t.flow_speed_mean, tau = s_.time_headway;
    const auto type = [&](const char* id, double min_gap, double max_speed) {
      return std::string("  <vType id=\"") + id + "\" carFollowModel=\"IDM\" length=\"" +
             SumoNetwork::number(t.car_length) + "\" width=\"" + SumoNetwork::number(t.car_width) +
             "\" minGap=\"" + SumoNetwork::number(std::max(0.5, min_gap)) + "\" tau=\"" +
             SumoNetwork::number(tau) + "\" accel=\"" + SumoNetwork::number(s_.accel) +
             "\" decel=\"" + SumoNetwork::number(s_.decel) + "\" maxSpeed=\"" +
             SumoNetwork::number(std::max(max_speed, 0.01)) + "\" speedDev=\"0\"/>\n";
    };
    const double front_speed = obstacles_[front_index()].speed;
    std::string xml = "<routes>\n";
    xml += type("flow", t.flow_pitch - t.car_length - tau * v_flow, s_.network.speed_limit);
    xml += type("upper", t.upper_pitch - t.car_length - tau * v_flow, s_.network.speed_limit);
    xml += type("gap_keeper", t.gap_length - tau * v_flow, s_.network.speed_limit);
    xml += type("front", t.front_pitch - t.car_length - tau * front_speed, front_speed);
    xml += type("ego", 0.0, s_.network.speed_limit);
    xml +=
        "  <route id=\"through\" edges=\"main exit\"/>\n  <route id=\"exit_only\" "
        "edges=\"exit\"/>\n";

    ids_.clear();
    index_.clear();
    leaders_.clear();
    double lead_x[2] = {-INFINITY, -INFINITY};
    std::size_t lead_i[2] = {0, 0};
    for (std::size_t i = 0; i + 1 < obstacles_.size(); ++i) {
      const Lane lane = lane_of(i);
      const char* type_id = lane == Lane::front   ? "front"
                            : lane == Lane::upper ? "upper"
                            : i == 0              ? "gap_keeper"
                                                  : "flow";
      const int lane_index = lane == Lane::front ? 0 : lane == Lane::middle ? 1 : 2;
      const std::string id = (lane == Lane::front   ? "front_"
                              : lane == Lane::upper ? "upper_"
                                                    : "middle_") +
                             std::to_string(i);
      ids_.push_back(id);
      index_.emplace(id, i);
      xml += vehicle(id, type_id, obstacles_[i].body.x, lane_index, obstacles_[i].speed);
      if (lane != Lane::front) {
        const int l = lane == Lane::middle ? 0 : 1;
        if (obstacles_[i].body.x > lead_x[l]) {
          lead_x[l] = obstacles_[i].body.x;
          lead_i[l] = i;
        }
      }
    }
    leaders_ = {{lead_i[0], Lane::middle}, {lead_i[1], Lane::upper}};
    const Pose e = ego_start();
    xml += vehicle(ego_id, "ego", e.x, 0, e.speed);
    return xml + "</routes>\n";
  }

  // A vehicle whose centre is at scenario p_x = x on lane `lane_index` (0..2) of the road.
  std::string vehicle(const std::string& id, const char* type, double x, int lane_index,
                      double speed) const {
    const double lane_y = s_.traffic.ego_lane_y + lane_index * s_.traffic.lane_width;
    const WorldPose front = to_world(x + 0.5 * s_.traffic.car_length, lane_y, 0.0);
    const Eigen::Vector2d p(front.x, front.y);
    const SumoLane& main = network_->lane(false, lane_index);
    double pos = main.position_of(p);
    bool on_exit = false;
    if (lane_index > 0 && pos > main.length() - 1e-3) {
      on_exit = true;
      pos = std::max(network_->lane(true, lane_index - 1).position_of(p), 0.1);
    }
    pos = std::max(pos, 0.1);
    return "  <vehicle id=\"" + id + "\" type=\"" + type + "\" route=\"" +
           (on_exit ? "exit_only" : "through") + "\" depart=\"0\" departLane=\"" +
           std::to_string(on_exit ? lane_index - 1 : lane_index) + "\" departPos=\"" +
           SumoNetwork::number(pos) + "\" departSpeed=\"" +
           SumoNetwork::number(std::max(speed, 0.0)) + "\" insertionChecks=\"none\"/>\n";
  }

  // Every active car's pose from SUMO, in the world and in the frame.
  void read_traffic() {
    const double half = 0.5 * s_.traffic.car_length;
    for (std::size_t i = 0; i < ids_.size(); ++i) {
      if (!active_[i]) continue;
      const libsumo::TraCIPosition p = libsumo::Vehicle::getPosition(ids_[i]);
      const double heading = (90.0 - libsumo::Vehicle::getAngle(ids_[i])) * std::numbers::pi / 180;
      const double cx = p.x - half * std::cos(heading), cy = p.y - half * std::sin(heading);
      const FramePose f = centreline().to_frame({cx, cy, heading});
      Obstacle& o = obstacles_[i];
      o.body.x = f.s - shift_;
      o.body.y = f.d;
      o.body.heading = f.heading;
      o.speed = libsumo::Vehicle::getSpeed(ids_[i]);
      world_bodies_[i] = {cx, cy, heading, o.body.length, o.body.width};
    }
  }

  Settings s_;
  std::uint64_t seed_;
  LaneChangeScenario reference_;
  const SumoNetwork* network_;
  double shift_;
  double time_ = 0.0;
  bool started_ = false, sumo_collision_ = false;
  std::vector<Obstacle> obstacles_;  // as LaneChangeScenario's: middle, upper, front, dead end
  std::vector<OrientedBox> world_bodies_;
  std::vector<bool> active_;  // still in SUMO (a car that reaches the road's end leaves)
  std::vector<std::string> ids_;
  std::unordered_map<std::string, std::size_t> index_;
  std::vector<std::pair<std::size_t, Lane>> leaders_;
  std::vector<double> lane_lines_;
};

}  // namespace hlmpc
