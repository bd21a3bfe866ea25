/// @file
/// Oriented rectangles and their separating-axis overlap test (vehicle bodies, the dead end).
#pragma once

#include <Eigen/Core>
#include <array>
#include <cmath>

namespace hlmpc {

/// A rectangle of `length` x `width` centred at `(x, y)` and rotated by `heading` [rad].
struct OrientedBox {
  double x = 0.0;        ///< centre, longitudinal [m]
  double y = 0.0;        ///< centre, lateral [m]
  double heading = 0.0;  ///< rotation of the long side from the x axis [rad]
  double length = 4.0;   ///< extent along the heading [m]
  double width = 2.0;    ///< extent across the heading [m]

  /// The four corners, counter-clockwise from the front left.
  std::array<Eigen::Vector2d, 4> corners() const {
    const Eigen::Vector2d along(std::cos(heading), std::sin(heading));
    const Eigen::Vector2d across(-along.y(), along.x());
    const Eigen::Vector2d c(x, y), l = 0.5 * length * along, w = 0.5 * width * across;
    return {c + l + w, c - l + w, c - l - w, c + l - w};
  }

  /// Smallest and largest lateral coordinate of the body [m].
  Eigen::Vector2d lateral_extent() const {
    const double half =
        0.5 * (length * std::abs(std::sin(heading)) + width * std::abs(std::cos(heading)));
    return {y - half, y + half};
  }

  /// Smallest and largest longitudinal coordinate of the body [m].
  Eigen::Vector2d longitudinal_extent() const {
    const double half =
        0.5 * (length * std::abs(std::cos(heading)) + width * std::abs(std::sin(heading)));
    return {x - half, x + half};
  }
};

namespace detail {
// Half the extent of box b projected on the unit axis n.
inline double projected_radius(const OrientedBox& b, const Eigen::Vector2d& n) {
  const Eigen::Vector2d along(std::cos(b.heading), std::sin(b.heading));
  const Eigen::Vector2d across(-along.y(), along.x());
  return 0.5 * (b.length * std::abs(n.dot(along)) + b.width * std::abs(n.dot(across)));
}
}  // namespace detail

/// True when the two rectangles share interior or boundary points (touching counts as a
/// collision). Separating-axis test on the four edge normals of the two boxes.
inline bool overlaps(const OrientedBox& a, const OrientedBox& b) {
  const Eigen::Vector2d d(b.x - a.x, b.y - a.y);
  const std::array<double, 2> headings{a.heading, b.heading};
  for (double h : headings) {
    const Eigen::Vector2d along(std::cos(h), std::sin(h));
    const Eigen::Vector2d across(-along.y(), along.x());
    for (const Eigen::Vector2d& n : {along, across}) {
      // A tolerance of 1e-12 m keeps exactly touching boxes (up to rounding) in collision.
      if (std::abs(d.dot(n)) >
          detail::projected_radius(a, n) + detail::projected_radius(b, n) + 1e-12) {
        return false;
      }
    }
  }
  return true;
}

/// True when the box sticks out of the lateral band [lower, upper] (the road between its edges).
inline bool leaves_band(const OrientedBox& b, double lower, double upper) {
  const Eigen::Vector2d ey = b.lateral_extent();
  return ey(0) < lower || ey(1) > upper;
}

}  // namespace hlmpc
