/// @file
/// The high-level policy: observation -> z-score normalisation -> MLP -> fixed affine output map
/// -> decision vector z (spec §5).
#pragma once

#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <numbers>
#include <string>
#include <vector>

#include "hlmpc/closed_loop/decision.hpp"
#include "hlmpc/core/exceptions.hpp"
#include "hlmpc/learning/mlp.hpp"
#include "hlmpc/mpc/decision_layout.hpp"
#include "hlmpc/scenario/scenario_concept.hpp"

namespace hlmpc {

/// What a policy's network sees of the observation of Eq. 8.
enum class ObservationFrame {
  absolute,  ///< Eq. 8 as it is: world-frame positions (the paper; a decision at t = 0)
  /// For decisions during the episode: the gap's and the front vehicle's p_x relative to the
  /// ego's, and, in place of the ego's own p_x, the episode time of the decision [s] (how much
  /// of the time limit is left). Positions stay within the ranges seen at t = 0 as the scene
  /// moves on.
  ego
};

/// Name of a frame ("absolute", "ego").
constexpr std::string_view to_string(ObservationFrame f) {
  return f == ObservationFrame::absolute ? "absolute" : "ego";
}

/// The network's input features before normalisation: observation `o` taken at episode time `t`
/// [s], in frame `f`.
inline Observation features(const Observation& o, double t, ObservationFrame f) {
  if (f == ObservationFrame::absolute) return o;
  Observation x = o;
  x(0) = t;
  x(4) = o(4) - o(0);
  x(7) = o(7) - o(0);
  return x;
}

/// When a policy decides and what its network sees: its decision period (infinite: once per
/// episode) and its observation frame.
struct DecisionSchedule {
  double period = decide_once;                          ///< seconds between decisions
  ObservationFrame frame = ObservationFrame::absolute;  ///< the network's input frame

  /// The paper's: once per episode, Eq. 8 as it is.
  static DecisionSchedule once() { return {}; }
  /// Re-deciding every `period` seconds in the ego frame.
  static DecisionSchedule every(double period) { return {period, ObservationFrame::ego}; }
  /// Whether the policy decides more than once per episode.
  bool redecides() const { return std::isfinite(period); }
  /// Throws hlmpc::invalid_argument on a period that is not positive.
  void validate() const { validate_decision_period(period); }
  /// Equal when the period and the frame are.
  bool operator==(const DecisionSchedule&) const = default;
};

/// Per-feature z-score normalisation `(o - mean) / scale` of the observation. Features that do
/// not vary in the scenario distribution (scale 0) keep scale 1.
struct Normalisation {
  Observation mean = Observation::Zero();   ///< feature means
  Observation scale = Observation::Ones();  ///< feature standard deviations (positive)

  /// The normalised observation.
  Observation apply(const Observation& o) const { return (o - mean).cwiseQuotient(scale); }

  /// Statistics of the initial observation over `samples` scenarios of type Sc sampled from
  /// `settings` (seeds 0..samples-1 of a dedicated stream), as features of `frame`. In the ego
  /// frame the time feature, constant at t = 0, gets the statistics of a time uniform over the
  /// episode, `[0, time_limit]`.
  template <Scenario Sc>
  static Normalisation of(const typename Sc::Settings& settings, int samples = 2000,
                          ObservationFrame frame = ObservationFrame::absolute) {
    detail::require(samples >= 2, "samples", samples, "must be at least 2");
    Normalisation n;
    Observation sum = Observation::Zero(), sq = Observation::Zero();
    double time_limit = 0;
    for (int i = 0; i < samples; ++i) {
      Sc sc(settings, derive_seed(0x6e6f726dull, static_cast<std::uint64_t>(i)));
      const Observation o = features(observe(sc, sc.ego_start()), 0.0, frame);
      time_limit = sc.time_limit();
      sum += o;
      sq += o.cwiseAbs2();
    }
    n.mean = sum / samples;
    const Observation var = ((sq - samples * n.mean.cwiseAbs2()) / (samples - 1)).cwiseMax(0.0);
    for (int i = 0; i < var.size(); ++i) {
      n.scale(i) = var(i) > 1e-12 ? std::sqrt(var(i)) : 1.0;
    }
    if (frame == ObservationFrame::ego) {
      n.mean(0) = time_limit / 2;
      n.scale(0) = time_limit / std::sqrt(12.0);
    }
    return n;
  }

  /// Throws hlmpc::invalid_argument on a non-finite mean or a non-positive scale.
  void validate() const {
    detail::require_finite_entries(mean, "normalisation.mean");
    detail::require_finite_entries(scale, "normalisation.scale");
    for (int i = 0; i < scale.size(); ++i) {
      detail::require(scale(i) > 0, ("normalisation.scale[" + std::to_string(i) + "]").c_str(),
                      scale(i), "must be positive");
    }
  }
};

/// The fixed map from the network's output y to z, per entry: `z_i = offset_i + scale_i y_i`
/// (spec §5's affine map), plus, where `anchor_i >= 0`, the observation feature `o(anchor_i)`
/// (a decision relative to the scene, e.g. `p_x,tra` from the gap's position), or, where
/// `exponential_i`, `z_i = exp(offset_i + scale_i y_i)` (a positive weight spanning decades).
/// The paper's map (`paper`) is purely affine; hlmpc's default (`relative`) anchors the reference
/// position to the gap and the ego lane and puts the weights on a log scale (docs/learning.md).
struct OutputMap {
  static constexpr double max_exponent = 12.0;  ///< exp entries: the exponent is clamped to +-this

  Eigen::VectorXd offset;         ///< z at y = 0 (exp entries: log z at y = 0)
  Eigen::VectorXd scale;          ///< dz/dy (exp entries: dlog z/dy), non-zero
  std::vector<int> anchor;        ///< per entry: observation feature added to z, or -1
  std::vector<bool> exponential;  ///< per entry: whether z = exp(offset + scale y)
  /// Per entry (empty: none): whether the decision's episode time is subtracted, so that the
  /// network gives an episode time and z holds the time-to-go from the decision (the tracking
  /// time of a re-deciding policy, OutputMap::reactive).
  std::vector<bool> countdown;

  /// The paper's affine map for a layout: a fresh network (y near 0) proposes a moderate
  /// decision, track `p_x = 50 m`, `p_y = 0`, `phi = 0`, `v_x = 5 m/s`, `v_y = omega = 0` with
  /// `Q_max = 1` until `t_tra = 2 s`; the scales are the natural ranges of the entries.
  static OutputMap paper(LayoutKind k) {
    OutputMap m;
    if (k == LayoutKind::augmented) {
      m.offset.resize(13);
      m.scale.resize(13);
      m.offset << 50, 0, 0, 5, 0, 0, 1, 1, 1, 1, 1, 1, 2;
      m.scale << 10, 2.5, 0.3, 3, 0.5, 0.3, 2, 2, 2, 2, 2, 2, 2;
    } else {
      m.offset.resize(4);
      m.scale.resize(4);
      m.offset << 50, 0, 0, 2;
      m.scale << 10, 2.5, 0.3, 2;
    }
    m.anchor.assign(m.offset.size(), -1);
    m.exponential.assign(m.offset.size(), false);
    return m;
  }

  /// hlmpc's default map: `p_x,tra = p_x^c(0) + 5 + 5 y` (from the gap), `p_y,tra = p_y(0) + y`
  /// (from the ego's lane), `phi`, `v_x`, `v_y`, `omega` and `t_tra` affine as in `paper` around
  /// `(0, 6, 0, 0, 2.5)`, and `Q_max,i = exp(2 + 2 y_i)` (7.4 at y = 0, a factor e^2 per unit).
  static OutputMap relative(LayoutKind k) {
    OutputMap m = paper(k);
    m.anchor[0] = 4;  // the chance's p_x in the observation (Eq. 8)
    m.anchor[1] = 1;  // the ego's p_y
    m.offset(0) = 5;
    m.scale(0) = 5;
    m.offset(1) = 0;
    m.scale(1) = 1;
    if (k == LayoutKind::augmented) {
      m.offset(3) = 6;
      for (int i = 6; i < 12; ++i) {
        m.offset(i) = 2;
        m.scale(i) = 2;
        m.exponential[i] = true;
      }
      m.offset(12) = 2.5;
      m.scale(12) = 1.5;
    } else {
      m.offset(3) = 2.5;
      m.scale(3) = 1.5;
    }
    return m;
  }

  /// The map of a re-deciding policy: `relative`, but `p_y,tra = lane_y + y` in the road's
  /// frame (lane_y: the ego lane's centre), not from the ego's current p_y, so that a decision
  /// taken halfway across means the same place as one taken in the lane.
  /// Its tracking time is time-to-go, `tau = t_tra - t_decision` with `t_tra = 2.5 + 1.5 y`
  /// the episode time the network names: a fresh network then leaves the lane at about 2.5 s
  /// whenever it is asked, as a once-per-episode one does (a time-to-go read directly from y
  /// would hold the window ahead of the car, and the lane, at every decision: docs/learning.md).
  /// With `speed_from_gap` (augmented layout), `v_x,ref = v^c + 3 y` from the gap's speed at
  /// the decision (Eq. 8's feature 6): a velocity frame that moves with the gap, as `p_x` does.
  static OutputMap reactive(LayoutKind k, double lane_y, bool speed_from_gap = false) {
    OutputMap m = relative(k);
    m.anchor[1] = -1;
    m.offset(1) = lane_y;
    if (speed_from_gap && k == LayoutKind::augmented) {
      m.anchor[3] = 6;  // the chance's speed in the observation (Eq. 8)
      m.offset(3) = 0;
    }
    m.countdown.assign(m.offset.size(), false);
    m.countdown.back() = true;
    return m;
  }

  /// Whether the map is the paper's kind: affine, no anchor, no exponential entry.
  bool affine() const {
    return std::all_of(anchor.begin(), anchor.end(), [](int a) { return a < 0; }) &&
           std::none_of(exponential.begin(), exponential.end(), [](bool e) { return e; });
  }

  /// z for network output y and observation o taken at episode time t [s].
  Eigen::VectorXd apply(const Eigen::VectorXd& y, const Observation& o, double t = 0.0) const {
    Eigen::VectorXd z = offset + scale.cwiseProduct(y);
    for (Eigen::Index i = 0; i < z.size(); ++i) {
      if (exponential[i]) z(i) = std::exp(std::clamp(z(i), -max_exponent, max_exponent));
      if (anchor[i] >= 0) z(i) += o(anchor[i]);
      if (!countdown.empty() && countdown[i]) z(i) -= t;
    }
    return z;
  }

  /// dz_i/dy_i at network output y (the map is diagonal).
  Eigen::VectorXd derivative(const Eigen::VectorXd& y) const {
    Eigen::VectorXd d = scale;
    for (Eigen::Index i = 0; i < d.size(); ++i) {
      if (!exponential[i]) continue;
      const double e = offset(i) + scale(i) * y(i);
      d(i) = std::abs(e) < max_exponent ? scale(i) * std::exp(e) : 0.0;
    }
    return d;
  }

  /// Throws hlmpc::invalid_argument on a size mismatch, non-finite entries, a zero scale, an
  /// anchor that is no observation feature or an anchored exponential entry.
  void validate(int size) const {
    detail::require(offset.size() == size, "output_map.offset size", offset.size(),
                    ("must be " + std::to_string(size)).c_str());
    detail::require(scale.size() == size, "output_map.scale size", scale.size(),
                    ("must be " + std::to_string(size)).c_str());
    detail::require(static_cast<int>(anchor.size()) == size, "output_map.anchor size",
                    anchor.size(), ("must be " + std::to_string(size)).c_str());
    detail::require(static_cast<int>(exponential.size()) == size, "output_map.exponential size",
                    exponential.size(), ("must be " + std::to_string(size)).c_str());
    detail::require(countdown.empty() || static_cast<int>(countdown.size()) == size,
                    "output_map.countdown size", countdown.size(),
                    ("must be 0 or " + std::to_string(size)).c_str());
    detail::require_finite_entries(offset, "output_map.offset");
    detail::require_finite_entries(scale, "output_map.scale");
    for (int i = 0; i < size; ++i) {
      const std::string anchor_field = "output_map.anchor[" + std::to_string(i) + "]";
      detail::require(scale(i) != 0, ("output_map.scale[" + std::to_string(i) + "]").c_str(),
                      scale(i), "must be non-zero");
      detail::require(anchor[i] >= -1 && anchor[i] < Observation::RowsAtCompileTime,
                      anchor_field.c_str(), anchor[i],
                      "must be -1 or an observation feature (0-9)");
      detail::require(!(exponential[i] && anchor[i] >= 0), anchor_field.c_str(), anchor[i],
                      "an exponential entry cannot be anchored");
    }
  }
};

/// The policy of spec §5: `z = map(MLP(normalise(features(o, t))), o)`, queried once per episode
/// (the paper) or every `schedule().period` seconds (a re-deciding policy, whose tracking time
/// counts from the decision: decision_tracking).
class Policy {
 public:
  /// A policy with the spec's architecture (10 -> 128 x 4 -> |z|, LeakyReLU 0.01), parameters
  /// initialised from `seed`.
  static Policy create(LayoutKind layout, const Normalisation& normalisation, std::uint64_t seed,
                       std::vector<int> hidden = {128, 128, 128, 128}) {
    return create(layout, normalisation, seed, OutputMap::paper(layout), std::move(hidden));
  }
  /// The same with output map `map`.
  static Policy create(LayoutKind layout, const Normalisation& normalisation, std::uint64_t seed,
                       OutputMap map, std::vector<int> hidden = {128, 128, 128, 128}) {
    std::vector<int> sizes{Observation::RowsAtCompileTime};
    sizes.insert(sizes.end(), hidden.begin(), hidden.end());
    sizes.push_back(decision_size(layout));
    Policy p(layout, Mlp(sizes, 0.01), normalisation, std::move(map));
    p.net_.initialise(seed);
    return p;
  }

  /// A policy from its parts; throws hlmpc::invalid_argument when they do not fit together.
  Policy(LayoutKind layout, Mlp net, Normalisation normalisation, OutputMap map)
      : layout_(layout), net_(std::move(net)), norm_(normalisation), map_(std::move(map)) {
    detail::require(net_.input_size() == Observation::RowsAtCompileTime, "network input size",
                    net_.input_size(), "must be 10 (the observation of Eq. 8)");
    detail::require(net_.output_size() == decision_size(layout_), "network output size",
                    net_.output_size(), "must be the layout's decision size");
    norm_.validate();
    map_.validate(decision_size(layout_));
  }

  /// Its layout.
  LayoutKind layout() const { return layout_; }
  /// The network.
  const Mlp& network() const { return net_; }
  /// The network (mutable: training updates its parameters).
  Mlp& network() { return net_; }
  /// The input normalisation.
  const Normalisation& normalisation() const { return norm_; }
  /// The output map.
  const OutputMap& output_map() const { return map_; }

  /// When it decides and what its network sees.
  const DecisionSchedule& schedule() const { return schedule_; }
  /// Sets the schedule; throws hlmpc::invalid_argument on a bad period.
  void set_schedule(const DecisionSchedule& s) {
    s.validate();
    schedule_ = s;
  }

  /// The decision vector for an (unnormalised) observation taken at episode time `t` [s].
  Eigen::VectorXd decide(const Observation& o, double t = 0.0) const {
    return map_.apply(net_.forward(norm_.apply(features(o, t, schedule_.frame))), o, t);
  }
  /// The decision vector, keeping the network's tape for `gradient`.
  Eigen::VectorXd decide(const Observation& o, Mlp::Tape& tape) const {
    return decide(o, 0.0, tape);
  }
  /// The same at episode time `t` [s].
  Eigen::VectorXd decide(const Observation& o, double t, Mlp::Tape& tape) const {
    return map_.apply(net_.forward(norm_.apply(features(o, t, schedule_.frame)), tape), o, t);
  }
  /// The network's output at the point of `tape` (y, before the output map).
  static const Eigen::VectorXd& output(const Mlp::Tape& tape) { return tape.pre.back(); }
  /// dR/dtheta from dR/dz at the point of `tape`: the chain rule through the output map
  /// (`dz/dy`) and the network.
  Eigen::VectorXd gradient(const Mlp::Tape& tape, const Eigen::VectorXd& dr_dz) const {
    return net_.vjp(tape, dr_dz.cwiseProduct(map_.derivative(output(tape))));
  }
  /// dR/dtheta from dR/dy, the reward's gradient with respect to the network's output.
  Eigen::VectorXd output_gradient(const Mlp::Tape& tape, const Eigen::VectorXd& dr_dy) const {
    return net_.vjp(tape, dr_dy);
  }

 private:
  LayoutKind layout_;
  Mlp net_;
  Normalisation norm_;
  OutputMap map_;
  DecisionSchedule schedule_;
};

/// A trained policy as a DecisionSource for the runner and the evaluation (Layout L must match
/// the policy's layout kind; `decide` checks).
template <class L>
struct PolicyDecision {
  using Layout = L;      ///< how z is read
  const Policy* policy;  ///< the policy (not owned)
  /// The policy's z for an observation at t = 0.
  Eigen::VectorXd decide(const Observation& o) const { return policy->decide(o); }
  /// The policy's z for an observation taken at episode time `t` [s].
  Eigen::VectorXd decide(const Observation& o, double t) const { return policy->decide(o, t); }
};

}  // namespace hlmpc
