/// @file
/// Adam with a step learning-rate decay and gradient-norm clipping (spec §5).
#pragma once

#include <Eigen/Core>
#include <cmath>

#include "hlmpc/core/exceptions.hpp"

namespace hlmpc {

/// Settings of Adam; the defaults are spec §5's.
struct AdamSettings {
  double learning_rate = 3e-4;  ///< initial step size
  double beta1 = 0.9;           ///< first-moment decay
  double beta2 = 0.999;         ///< second-moment decay
  double epsilon = 1e-8;        ///< denominator guard
  double decay = 0.96;          ///< learning rate x decay ...
  int decay_every = 32;         ///< ... every this many updates (PyTorch StepLR)
  double clip_norm = 10.0;      ///< gradients longer than this are scaled to it (inf: off)

  /// Throws hlmpc::invalid_argument naming the first bad field.
  void validate() const {
    detail::require(std::isfinite(learning_rate) && learning_rate > 0, "learning_rate",
                    learning_rate, "must be positive");
    detail::require(beta1 >= 0 && beta1 < 1, "beta1", beta1, "must be in [0, 1)");
    detail::require(beta2 >= 0 && beta2 < 1, "beta2", beta2, "must be in [0, 1)");
    detail::require(std::isfinite(epsilon) && epsilon > 0, "epsilon", epsilon, "must be positive");
    detail::require(std::isfinite(decay) && decay > 0 && decay <= 1, "decay", decay,
                    "must be in (0, 1]");
    detail::require(decay_every >= 1, "decay_every", decay_every, "must be at least 1");
    detail::require(!std::isnan(clip_norm) && clip_norm > 0, "clip_norm", clip_norm,
                    "must be positive");
  }
};

/// Adam for gradient *ascent* on a parameter vector (the policy maximises its reward). Its state
/// (moments, step count) is public data so that it can be saved and restored exactly.
class Adam {
 public:
  AdamSettings settings;  ///< hyperparameters
  Eigen::VectorXd m;      ///< first moment
  Eigen::VectorXd v;      ///< second moment
  long steps = 0;         ///< updates taken

  /// An optimiser for `size` parameters.
  explicit Adam(Eigen::Index size = 0, AdamSettings s = {})
      : settings(s), m(Eigen::VectorXd::Zero(size)), v(Eigen::VectorXd::Zero(size)) {
    settings.validate();
  }

  /// Learning rate of the next update: `lr * decay^floor(steps / decay_every)`.
  double learning_rate() const {
    return settings.learning_rate *
           std::pow(settings.decay, static_cast<double>(steps / settings.decay_every));
  }

  /// One ascent step `params += lr * m_hat / (sqrt(v_hat) + eps)` along `gradient` (clipped to
  /// `clip_norm` first). Returns the gradient's norm before clipping. Throws on a size mismatch
  /// or a non-finite gradient (the parameters are then left unchanged).
  double ascend(Eigen::VectorXd& params, Eigen::VectorXd gradient) {
    detail::require(params.size() == m.size() && gradient.size() == m.size(), "gradient size",
                    gradient.size(), "must match the optimiser's parameter count");
    detail::require_finite_entries(gradient, "gradient");
    const double norm = gradient.norm();
    if (norm > settings.clip_norm) gradient *= settings.clip_norm / norm;
    const double lr = learning_rate();
    ++steps;
    m = settings.beta1 * m + (1 - settings.beta1) * gradient;
    v = settings.beta2 * v + (1 - settings.beta2) * gradient.cwiseAbs2();
    const double c1 = 1 - std::pow(settings.beta1, static_cast<double>(steps));
    const double c2 = 1 - std::pow(settings.beta2, static_cast<double>(steps));
    params.array() += lr * (m.array() / c1) / ((v.array() / c2).sqrt() + settings.epsilon);
    return norm;
  }
};

}  // namespace hlmpc
