/// @file
/// One actuator channel of the plant (the steering or the acceleration): the command passes a
/// dead time, a first-order lag, a rate limit and a value limit before the car feels it.
#pragma once

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>
#include <vector>

#include "hlmpc/core/exceptions.hpp"

namespace hlmpc {

/// What lies between a commanded input and the one the car executes, for one input. The
/// defaults are transparent: no dead time, no lag, no limits (the ideal plant).
struct ActuatorChannel {
  double dead_time = 0.0;      ///< the command acts this much later [s], >= 0
  double time_constant = 0.0;  ///< first-order lag after the dead time [s], >= 0 (0: none)
  /// The executed input changes by at most this much per second [unit/s], > 0 (infinity: no
  /// limit).
  double rate_limit = std::numeric_limits<double>::infinity();
  double lower = -std::numeric_limits<double>::infinity();  ///< executed input's lower bound
  double upper = std::numeric_limits<double>::infinity();   ///< executed input's upper bound

  /// Whether the channel passes every command on unchanged and at once.
  bool transparent() const {
    return dead_time == 0.0 && time_constant == 0.0 && std::isinf(rate_limit) &&
           std::isinf(lower) && std::isinf(upper);
  }

  /// Throws hlmpc::invalid_argument naming `<channel>.<field>` and the bad value.
  void validate(const std::string& channel) const {
    const auto field = [&](const char* name) { return channel + "." + name; };
    detail::require(std::isfinite(dead_time) && dead_time >= 0, field("dead_time").c_str(),
                    dead_time, "must be finite and non-negative [s]");
    detail::require(std::isfinite(time_constant) && time_constant >= 0,
                    field("time_constant").c_str(), time_constant,
                    "must be finite and non-negative [s]");
    detail::require(!std::isnan(rate_limit) && rate_limit > 0, field("rate_limit").c_str(),
                    rate_limit, "must be positive (infinity: no limit)");
    detail::require(!std::isnan(lower) && lower < std::numeric_limits<double>::infinity(),
                    field("lower").c_str(), lower, "must be below infinity");
    detail::require(!std::isnan(upper) && upper > lower, field("upper").c_str(), upper,
                    "must be above the lower bound");
  }
};

/// The state of one channel between sub-steps of length h: the commands still in the dead time
/// and the executed value. Sized once, in reset(); step() does not allocate.
class ActuatorChannelState {
 public:
  /// Starts at rest on `value` (clipped to the channel's bounds), the dead time filled with it.
  void reset(const ActuatorChannel& channel, double h, double value) {
    channel_ = channel;
    h_ = h;
    // The dead time in whole sub-steps (docs/plant.md: rounded to the nearest).
    const auto delay = static_cast<std::size_t>(std::lround(channel.dead_time / h));
    value_ = std::clamp(value, channel.lower, channel.upper);
    pending_.assign(delay, value_);
    next_ = 0;
    lag_ = channel.time_constant > 0 ? -std::expm1(-h / channel.time_constant) : 1.0;
  }

  /// One sub-step under `command`; returns the executed value over it.
  double step(double command) {
    double arriving = command;
    if (!pending_.empty()) {
      arriving = pending_[next_];
      pending_[next_] = command;
      next_ = (next_ + 1) % pending_.size();
    }
    // The lag's exact discretisation for an input held over the sub-step, then the limits; a
    // channel without them passes the command on to the bit.
    double target = channel_.time_constant > 0 ? value_ + lag_ * (arriving - value_) : arriving;
    if (std::isfinite(channel_.rate_limit)) {
      const double max_change = channel_.rate_limit * h_;
      target = value_ + std::clamp(target - value_, -max_change, max_change);
    }
    value_ = std::clamp(target, channel_.lower, channel_.upper);
    return value_;
  }

  /// The executed value now.
  double value() const { return value_; }

 private:
  ActuatorChannel channel_;
  double h_ = 0.0;
  double lag_ = 1.0;
  double value_ = 0.0;
  std::vector<double> pending_;
  std::size_t next_ = 0;
};

}  // namespace hlmpc
