/// @file
/// The high-level policy: observation -> z-score normalisation -> MLP -> fixed affine output map
/// -> decision vector z (spec §5).
#pragma once

#include <Eigen/Core>
#include <cmath>
#include <cstdint>
#include <numbers>
#include <string>

#include "hlmpc/core/exceptions.hpp"
#include "hlmpc/learning/mlp.hpp"
#include "hlmpc/mpc/decision_layout.hpp"
#include "hlmpc/scenario/scenario_concept.hpp"

namespace hlmpc {

/// Which decision vector a policy outputs.
enum class LayoutKind {
  augmented,  ///< the 13-entry z of Eq. 7 (AugmentedLayout)
  se3         ///< the 4-entry (p_x, p_y, phi, t_tra) of the SE(3) baseline (Se3Layout)
};

/// Name of a layout kind ("augmented", "se3").
constexpr std::string_view to_string(LayoutKind k) {
  return k == LayoutKind::augmented ? "augmented" : "se3";
}

/// Size of z for a layout kind (13 or 4).
constexpr int decision_size(LayoutKind k) {
  return k == LayoutKind::augmented ? 13 : 4;
}

/// Per-feature z-score normalisation `(o - mean) / scale` of the observation. Features that do
/// not vary in the scenario distribution (scale 0) keep scale 1.
struct Normalisation {
  Observation mean = Observation::Zero();   ///< feature means
  Observation scale = Observation::Ones();  ///< feature standard deviations (positive)

  /// The normalised observation.
  Observation apply(const Observation& o) const { return (o - mean).cwiseQuotient(scale); }

  /// Statistics of the initial observation over `samples` scenarios of type Sc sampled from
  /// `settings` (seeds 0..samples-1 of a dedicated stream).
  template <Scenario Sc>
  static Normalisation of(const typename Sc::Settings& settings, int samples = 2000) {
    detail::require(samples >= 2, "samples", samples, "must be at least 2");
    Normalisation n;
    Observation sum = Observation::Zero(), sq = Observation::Zero();
    for (int i = 0; i < samples; ++i) {
      Sc sc(settings, derive_seed(0x6e6f726dull, static_cast<std::uint64_t>(i)));
      const Observation o = observe(sc, sc.ego_start());
      sum += o;
      sq += o.cwiseAbs2();
    }
    n.mean = sum / samples;
    const Observation var = ((sq - samples * n.mean.cwiseAbs2()) / (samples - 1)).cwiseMax(0.0);
    for (int i = 0; i < var.size(); ++i) {
      n.scale(i) = var(i) > 1e-12 ? std::sqrt(var(i)) : 1.0;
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

/// The fixed affine map from the network's output y to z: `z = offset + scale (.) y`, per entry.
/// Defaults (documented in docs/learning.md) centre a fresh network (y near 0) on a moderate
/// decision: track `p_x = 50 m`, `p_y = 0`, `phi = 0`, `v_x = 5 m/s`, `v_y = omega = 0` with
/// `Q_max = 1` until `t_tra = 2 s`; the scales are the natural ranges of the entries.
struct OutputMap {
  Eigen::VectorXd offset;  ///< z at y = 0
  Eigen::VectorXd scale;   ///< dz/dy (non-zero)

  /// The default map for a layout.
  static OutputMap defaults(LayoutKind k) {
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
    return m;
  }
  /// z for network output y.
  Eigen::VectorXd apply(const Eigen::VectorXd& y) const { return offset + scale.cwiseProduct(y); }

  /// Throws hlmpc::invalid_argument on a size mismatch, non-finite entries or a zero scale.
  void validate(int size) const {
    detail::require(offset.size() == size, "output_map.offset size", offset.size(),
                    ("must be " + std::to_string(size)).c_str());
    detail::require(scale.size() == size, "output_map.scale size", scale.size(),
                    ("must be " + std::to_string(size)).c_str());
    detail::require_finite_entries(offset, "output_map.offset");
    detail::require_finite_entries(scale, "output_map.scale");
    for (int i = 0; i < size; ++i) {
      detail::require(scale(i) != 0, ("output_map.scale[" + std::to_string(i) + "]").c_str(),
                      scale(i), "must be non-zero");
    }
  }
};

/// The policy of spec §5: `z = map(MLP(normalise(o)))`, queried once per episode.
class Policy {
 public:
  /// A policy with the spec's architecture (10 -> 128 x 4 -> |z|, LeakyReLU 0.01), parameters
  /// initialised from `seed`.
  static Policy create(LayoutKind layout, const Normalisation& normalisation, std::uint64_t seed,
                       std::vector<int> hidden = {128, 128, 128, 128}) {
    std::vector<int> sizes{Observation::RowsAtCompileTime};
    sizes.insert(sizes.end(), hidden.begin(), hidden.end());
    sizes.push_back(decision_size(layout));
    Policy p(layout, Mlp(sizes, 0.01), normalisation, OutputMap::defaults(layout));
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

  /// The decision vector for an (unnormalised) observation.
  Eigen::VectorXd decide(const Observation& o) const {
    return map_.apply(net_.forward(norm_.apply(o)));
  }
  /// The decision vector, keeping the network's tape for `gradient`.
  Eigen::VectorXd decide(const Observation& o, Mlp::Tape& tape) const {
    return map_.apply(net_.forward(norm_.apply(o), tape));
  }
  /// dR/dtheta from dR/dz at the point of `tape`: the chain rule through the output map
  /// (`dz/dy = scale`) and the network.
  Eigen::VectorXd gradient(const Mlp::Tape& tape, const Eigen::VectorXd& dr_dz) const {
    return net_.vjp(tape, dr_dz.cwiseProduct(map_.scale));
  }

 private:
  LayoutKind layout_;
  Mlp net_;
  Normalisation norm_;
  OutputMap map_;
};

/// A trained policy as a DecisionSource for the runner and the evaluation (Layout L must match
/// the policy's layout kind; `decide` checks).
template <class L>
struct PolicyDecision {
  using Layout = L;      ///< how z is read
  const Policy* policy;  ///< the policy (not owned)
  /// The policy's z for an observation.
  Eigen::VectorXd decide(const Observation& o) const { return policy->decide(o); }
};

}  // namespace hlmpc
