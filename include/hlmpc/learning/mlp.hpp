/// @file
/// A multilayer perceptron on Eigen with LeakyReLU hidden layers: forward pass, and the
/// vector-Jacobian product with respect to its parameters (backpropagation).
#pragma once

#include <Eigen/Core>
#include <cmath>
#include <cstdint>
#include <string>
#include <vector>

#include "hlmpc/core/exceptions.hpp"
#include "hlmpc/core/random.hpp"

namespace hlmpc {

/// MLP `sizes[0] -> sizes[1] -> ... -> sizes.back()`: affine layers, LeakyReLU after every layer
/// but the last (linear output). All parameters live in one flat vector, layer by layer: the
/// weight matrix (out x in, column-major), then the bias; `weight(l)`, `bias(l)` are views.
class Mlp {
 public:
  /// What the forward pass keeps for backpropagation: each layer's input.
  struct Tape {
    std::vector<Eigen::VectorXd> inputs;  ///< input of layer l (after the previous activation)
    std::vector<Eigen::VectorXd> pre;     ///< pre-activation of layer l
  };

  /// An MLP with the given layer sizes (at least input and output) and LeakyReLU slope; the
  /// parameters are zero until `initialise`.
  explicit Mlp(std::vector<int> sizes = {10, 128, 128, 128, 128, 13}, double leaky_slope = 0.01)
      : sizes_(std::move(sizes)), slope_(leaky_slope) {
    detail::require(sizes_.size() >= 2, "layer count", sizes_.size(), "must be at least 2");
    for (std::size_t i = 0; i < sizes_.size(); ++i) {
      detail::require(sizes_[i] >= 1, ("sizes[" + std::to_string(i) + "]").c_str(), sizes_[i],
                      "must be positive");
    }
    detail::require(std::isfinite(slope_), "leaky_slope", slope_, "must be finite");
    Eigen::Index n = 0;
    for (int l = 0; l < layers(); ++l) {
      offsets_.push_back(n);
      n += static_cast<Eigen::Index>(sizes_[l + 1]) * (sizes_[l] + 1);
    }
    params_ = Eigen::VectorXd::Zero(n);
  }

  /// PyTorch's default initialisation, seeded: weights and biases of a layer with `fan_in`
  /// inputs uniform in `[-1/sqrt(fan_in), 1/sqrt(fan_in)]`.
  void initialise(std::uint64_t seed) {
    Random r(seed);
    for (int l = 0; l < layers(); ++l) {
      const double bound = 1.0 / std::sqrt(static_cast<double>(sizes_[l]));
      auto w = weight(l);
      for (Eigen::Index j = 0; j < w.cols(); ++j) {
        for (Eigen::Index i = 0; i < w.rows(); ++i) w(i, j) = r.uniform(-bound, bound);
      }
      auto b = bias(l);
      for (Eigen::Index i = 0; i < b.size(); ++i) b(i) = r.uniform(-bound, bound);
    }
  }

  /// Layer sizes.
  const std::vector<int>& sizes() const { return sizes_; }
  /// LeakyReLU slope for negative inputs.
  double leaky_slope() const { return slope_; }
  /// Number of affine layers.
  int layers() const { return static_cast<int>(sizes_.size()) - 1; }
  /// Input size.
  int input_size() const { return sizes_.front(); }
  /// Output size.
  int output_size() const { return sizes_.back(); }
  /// All parameters.
  const Eigen::VectorXd& parameters() const { return params_; }
  /// All parameters (mutable).
  Eigen::VectorXd& parameters() { return params_; }
  /// Replaces the parameters; throws on a wrong size or a non-finite entry.
  void set_parameters(const Eigen::VectorXd& p) {
    detail::require(p.size() == params_.size(), "parameter count", p.size(),
                    ("must be " + std::to_string(params_.size())).c_str());
    detail::require_finite_entries(p, "parameters");
    params_ = p;
  }

  /// View of layer l's weight matrix (out x in).
  Eigen::Map<Eigen::MatrixXd> weight(int l) {
    return {params_.data() + offsets_[l], sizes_[l + 1], sizes_[l]};
  }
  /// View of layer l's weight matrix (out x in).
  Eigen::Map<const Eigen::MatrixXd> weight(int l) const {
    return {params_.data() + offsets_[l], sizes_[l + 1], sizes_[l]};
  }
  /// View of layer l's bias.
  Eigen::Map<Eigen::VectorXd> bias(int l) {
    return {params_.data() + offsets_[l] + static_cast<Eigen::Index>(sizes_[l + 1]) * sizes_[l],
            sizes_[l + 1]};
  }
  /// View of layer l's bias.
  Eigen::Map<const Eigen::VectorXd> bias(int l) const {
    return {params_.data() + offsets_[l] + static_cast<Eigen::Index>(sizes_[l + 1]) * sizes_[l],
            sizes_[l + 1]};
  }

  /// Output for input x.
  Eigen::VectorXd forward(const Eigen::VectorXd& x) const {
    Tape unused;
    return forward(x, unused);
  }

  /// Output for input x, keeping what backpropagation needs in `tape`.
  Eigen::VectorXd forward(const Eigen::VectorXd& x, Tape& tape) const {
    detail::require(x.size() == input_size(), "input size", x.size(),
                    ("must be " + std::to_string(input_size())).c_str());
    tape.inputs.resize(layers());
    tape.pre.resize(layers());
    Eigen::VectorXd h = x;
    for (int l = 0; l < layers(); ++l) {
      tape.inputs[l] = h;
      tape.pre[l] = weight(l) * h + bias(l);
      h = tape.pre[l];
      if (l + 1 < layers()) h = h.unaryExpr([this](double v) { return v > 0 ? v : slope_ * v; });
    }
    return h;
  }

  /// Vector-Jacobian product `(d output / d parameters)' * dout` at the point of `tape`: the
  /// gradient with respect to the parameters of `dout . output`.
  Eigen::VectorXd vjp(const Tape& tape, const Eigen::VectorXd& dout) const {
    detail::require(static_cast<int>(tape.inputs.size()) == layers(), "tape layers",
                    tape.inputs.size(), "the tape is not from a forward pass of this network");
    detail::require(dout.size() == output_size(), "dout size", dout.size(),
                    ("must be " + std::to_string(output_size())).c_str());
    Eigen::VectorXd grad = Eigen::VectorXd::Zero(params_.size());
    Eigen::VectorXd delta = dout;  // d/d pre-activation of the current layer
    for (int l = layers() - 1; l >= 0; --l) {
      const Eigen::Index wsize = static_cast<Eigen::Index>(sizes_[l + 1]) * sizes_[l];
      Eigen::Map<Eigen::MatrixXd>(grad.data() + offsets_[l], sizes_[l + 1], sizes_[l]) =
          delta * tape.inputs[l].transpose();
      grad.segment(offsets_[l] + wsize, sizes_[l + 1]) = delta;
      if (l > 0) {
        Eigen::VectorXd back = weight(l).transpose() * delta;
        const Eigen::VectorXd& pre = tape.pre[l - 1];
        for (Eigen::Index i = 0; i < back.size(); ++i) back(i) *= pre(i) > 0 ? 1.0 : slope_;
        delta = std::move(back);
      }
    }
    return grad;
  }

 private:
  std::vector<int> sizes_;
  double slope_;
  std::vector<Eigen::Index> offsets_;
  Eigen::VectorXd params_;
};

}  // namespace hlmpc
