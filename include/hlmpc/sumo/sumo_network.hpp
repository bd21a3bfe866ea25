/// @file
/// The three-lane road of the SUMO co-simulation: its centreline, the plain-XML network that
/// `netconvert` turns into a SUMO net, and the lanes as SUMO built them. Needs SUMO's
/// `netconvert` at run time (target hlmpc::sumo).
#pragma once

#include <fcntl.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>  // environ (g++ defines _GNU_SOURCE)

#include <Eigen/Core>
#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <sstream>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

#include "hlmpc/core/exceptions.hpp"
#include "hlmpc/io/atomic_file.hpp"
#include "hlmpc/scenario/centreline.hpp"

namespace hlmpc {

/// The road's shape.
enum class SumoRoad {
  straight,  ///< a straight road
  ring       ///< a section of a ring road: the whole road on one circular arc (turning left)
};

/// Name of a road shape ("straight", "ring").
constexpr std::string_view to_string(SumoRoad r) {
  return r == SumoRoad::ring ? "ring" : "straight";
}

/// Geometry of the generated network. The centreline (the frame's `d = 0`) is the line between
/// the ego lane (lane 0, centre `d = -lane_width / 2`) and the middle lane; the upper lane is
/// lane 2. The ego lane ends (a dead end) at arc length `closure_s`; the two other lanes go on.
struct SumoNetworkSettings {
  SumoRoad road = SumoRoad::straight;     ///< road shape
  double ring_radius = 150.0;             ///< centreline radius of the ring [m]
  double lane_width = 5.0;                ///< [m], as in the numerical scenario
  double closure_s = 250.0;               ///< where the ego lane ends [m]
  double length = 600.0;                  ///< total road length [m]
  double speed_limit = 20.0;              ///< lane speed [m/s]
  std::string netconvert = "netconvert";  ///< the program (looked up in PATH)

  /// Throws hlmpc::invalid_argument naming the first bad field.
  void validate() const {
    detail::require(std::isfinite(lane_width) && lane_width > 0, "lane_width", lane_width,
                    "must be positive");
    detail::require(std::isfinite(closure_s) && closure_s > 20, "closure_s", closure_s,
                    "must exceed 20 m");
    detail::require(std::isfinite(length) && length > closure_s + 20, "length", length,
                    "must exceed closure_s by at least 20 m");
    detail::require(std::isfinite(speed_limit) && speed_limit > 0, "speed_limit", speed_limit,
                    "must be positive");
    if (road == SumoRoad::ring) {
      detail::require(std::isfinite(ring_radius) && ring_radius > 4 * lane_width &&
                          length / ring_radius < 2 * 3.14159,
                      "ring_radius", ring_radius,
                      "must exceed 4 lane widths, and the road must be shorter than the ring");
    }
    detail::require(!netconvert.empty(), "netconvert", 0, "must name a program");
  }

  /// Equal settings give the same network.
  bool operator==(const SumoNetworkSettings&) const = default;

  /// The centreline of this road.
  Centreline centreline() const {
    Centreline c(0.0, 0.0, 0.0);
    if (road == SumoRoad::ring) return c.arc(length, 1.0 / ring_radius);
    return c.straight(length);
  }
};

/// One lane of the built network: SUMO's id and shape (its centre polyline), with lane
/// positions of world points.
struct SumoLane {
  std::string id;                      ///< e.g. "main_0"
  std::vector<Eigen::Vector2d> shape;  ///< world polyline
  std::vector<double> cumulative;      ///< arc length at each vertex

  /// Length of the lane [m].
  double length() const { return cumulative.empty() ? 0.0 : cumulative.back(); }

  /// Lane position of the point of the lane nearest to p [m], in [0, length()].
  double position_of(const Eigen::Vector2d& p) const {
    double best = 0.0, best_dist = std::numeric_limits<double>::infinity();
    for (std::size_t i = 0; i + 1 < shape.size(); ++i) {
      const Eigen::Vector2d seg = shape[i + 1] - shape[i];
      const double len2 = seg.squaredNorm();
      const double t = len2 > 0 ? std::clamp((p - shape[i]).dot(seg) / len2, 0.0, 1.0) : 0.0;
      const double dist = (shape[i] + t * seg - p).norm();
      if (dist < best_dist) {
        best_dist = dist;
        best = cumulative[i] + t * (cumulative[i + 1] - cumulative[i]);
      }
    }
    return best;
  }
};

/// The generated SUMO network: writes the plain-XML node, edge and connection files into a
/// directory, runs `netconvert`, and reads back the lane shapes SUMO built. Edge `main` carries
/// the three lanes up to the closure; edge `exit` carries the middle and upper lanes on (as its
/// lanes 0 and 1); the ego lane has no successor, so SUMO's own vehicles stop at its end.
class SumoNetwork {
 public:
  /// Builds the network in `directory` (created if missing). Throws hlmpc::invalid_argument on
  /// bad settings and std::runtime_error when netconvert fails (with its log's path).
  SumoNetwork(const SumoNetworkSettings& settings, const std::filesystem::path& directory)
      : settings_(checked(settings)), centreline_(settings_.centreline()), directory_(directory) {
    namespace fs = std::filesystem;
    fs::create_directories(directory_);
    const double w = settings_.lane_width;
    const auto point = [&](double s, double d) {
      const WorldPose p = centreline_.to_world({s, d, 0.0});
      return number(p.x) + "," + number(p.y);
    };
    const auto shape = [&](double s0, double s1, double d) {
      const int n = std::max(1, static_cast<int>(std::ceil((s1 - s0) / 2.0)));
      std::string text;
      for (int i = 0; i <= n; ++i) {
        if (i > 0) text += " ";
        text += point(s0 + (s1 - s0) * i / n, d);
      }
      return text;
    };
    const auto node = [&](const char* id, double s, double d) {
      const WorldPose p = centreline_.to_world({s, d, 0.0});
      return std::string("  <node id=\"") + id + "\" x=\"" + number(p.x) + "\" y=\"" + number(p.y) +
             "\" type=\"priority\" radius=\"0\"/>\n";
    };
    write_file_atomically(directory_ / "road.nod.xml",
                          "<nodes>\n" + node("start", 0.0, 0.5 * w) +
                              node("close", settings_.closure_s, 0.5 * w) +
                              node("end", settings_.length, w) + "</nodes>\n");
    const std::string common = "\" speed=\"" + number(settings_.speed_limit) + "\" width=\"" +
                               number(w) + "\" spreadType=\"center\" shape=\"";
    write_file_atomically(directory_ / "road.edg.xml",
                          "<edges>\n  <edge id=\"main\" from=\"start\" to=\"close\" numLanes=\"3" +
                              common + shape(0.0, settings_.closure_s, 0.5 * w) +
                              "\"/>\n  <edge id=\"exit\" from=\"close\" to=\"end\" numLanes=\"2" +
                              common + shape(settings_.closure_s, settings_.length, w) +
                              "\"/>\n</edges>\n");
    write_file_atomically(directory_ / "road.con.xml",
                          "<connections>\n"
                          "  <connection from=\"main\" to=\"exit\" fromLane=\"1\" toLane=\"0\"/>\n"
                          "  <connection from=\"main\" to=\"exit\" fromLane=\"2\" toLane=\"1\"/>\n"
                          "</connections>\n");
    run_netconvert();
    for (const char* id : {"main_0", "main_1", "main_2", "exit_0", "exit_1"}) {
      lanes_.push_back(read_lane(id));
    }
  }

  /// The settings.
  const SumoNetworkSettings& settings() const { return settings_; }
  /// The road's centreline (the frame of the MPC).
  const Centreline& centreline() const { return centreline_; }
  /// The SUMO net file.
  std::filesystem::path net_file() const { return directory_ / "road.net.xml"; }
  /// Where the files are.
  const std::filesystem::path& directory() const { return directory_; }
  /// Lane `index` (0..2) of edge main, or of edge exit (0..1: the middle and upper lanes).
  const SumoLane& lane(bool exit_edge, int index) const {
    const int i = exit_edge ? 3 + index : index;
    detail::require(i >= 0 && i < 5 && !(exit_edge && index > 1), "lane index", index,
                    "is not a lane of that edge");
    return lanes_[i];
  }

  /// Frame arc length where the ego lane ends, as SUMO built it: at `closure_s` (within a few
  /// centimetres on the ring), since the junction there has radius 0; so no lane is shortened
  /// and no car starts inside a junction.
  double ego_lane_end_s() const {
    const Eigen::Vector2d end = lanes_[0].shape.back();
    return centreline_.to_frame({end.x(), end.y(), 0.0}).s;
  }

  /// Shortest decimal text of x that reads back as the same double (for the XML files).
  static std::string number(double x) {
    char buf[32];
    std::snprintf(buf, sizeof buf, "%.17g", x);
    return buf;
  }

 private:
  static const SumoNetworkSettings& checked(const SumoNetworkSettings& s) {
    s.validate();
    return s;
  }

  void run_netconvert() const {
    const std::string log = (directory_ / "netconvert.log").string();
    const std::string net = net_file().string(), tmp = net + ".tmp";
    std::vector<std::string> args = {settings_.netconvert,
                                     "--node-files",
                                     (directory_ / "road.nod.xml").string(),
                                     "--edge-files",
                                     (directory_ / "road.edg.xml").string(),
                                     "--connection-files",
                                     (directory_ / "road.con.xml").string(),
                                     "--offset.disable-normalization",
                                     "true",
                                     "--no-turnarounds",
                                     "true",
                                     "--output-file",
                                     tmp};
    std::vector<char*> argv;
    for (auto& a : args) argv.push_back(a.data());
    argv.push_back(nullptr);
    posix_spawn_file_actions_t actions;
    posix_spawn_file_actions_init(&actions);
    posix_spawn_file_actions_addopen(&actions, 1, log.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    posix_spawn_file_actions_adddup2(&actions, 1, 2);
    pid_t pid = 0;
    const int spawned = posix_spawnp(&pid, argv[0], &actions, nullptr, argv.data(), ::environ);
    posix_spawn_file_actions_destroy(&actions);
    if (spawned != 0) {
      throw std::runtime_error("cannot run " + settings_.netconvert +
                               " (is SUMO installed?): " + std::strerror(spawned));
    }
    int status = 0;
    waitpid(pid, &status, 0);
    if (!WIFEXITED(status) || WEXITSTATUS(status) != 0) {
      throw std::runtime_error(settings_.netconvert + " failed; see " + log);
    }
    std::filesystem::rename(tmp, net);  // the net appears whole or not at all
  }

  // The shape of lane `id` from the net file (netconvert writes one <lane .../> per line).
  SumoLane read_lane(const std::string& id) const {
    std::ifstream in(net_file());
    std::string line;
    const std::string key = "<lane id=\"" + id + "\"";
    while (std::getline(in, line)) {
      if (line.find(key) == std::string::npos) continue;
      const std::size_t at = line.find("shape=\"");
      if (at == std::string::npos) break;
      const std::size_t end = line.find('"', at + 7);
      std::stringstream points(line.substr(at + 7, end - at - 7));
      SumoLane lane{id, {}, {}};
      std::string xy;
      while (points >> xy) {
        const std::size_t comma = xy.find(',');
        lane.shape.emplace_back(std::stod(xy.substr(0, comma)), std::stod(xy.substr(comma + 1)));
        lane.cumulative.push_back(
            lane.cumulative.empty()
                ? 0.0
                : lane.cumulative.back() +
                      (lane.shape.back() - lane.shape[lane.shape.size() - 2]).norm());
      }
      if (lane.shape.size() < 2) break;
      return lane;
    }
    throw std::runtime_error("the SUMO net " + net_file().string() + " has no usable lane " + id);
  }

  SumoNetworkSettings settings_;
  Centreline centreline_;
  std::filesystem::path directory_;
  std::vector<SumoLane> lanes_;
};

}  // namespace hlmpc
