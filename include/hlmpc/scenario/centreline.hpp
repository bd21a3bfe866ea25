/// @file
/// The frame of a road centreline (Frenet-like): arc length `s`, lateral offset `d` (left
/// positive) and heading relative to the tangent. The paper runs its MPC in this frame on curved
/// roads, as if the road were straight.
#pragma once

#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <vector>

#include "hlmpc/core/exceptions.hpp"

namespace hlmpc {

/// A pose in the world frame: position [m] and heading [rad].
struct WorldPose {
  double x = 0.0;        ///< [m]
  double y = 0.0;        ///< [m]
  double heading = 0.0;  ///< [rad], counter-clockwise from the world x axis
};

/// A pose in the centreline frame.
struct FramePose {
  double s = 0.0;        ///< arc length along the centreline [m]
  double d = 0.0;        ///< lateral offset, positive to the left of the direction of travel [m]
  double heading = 0.0;  ///< heading relative to the centreline's tangent at s, in (-pi, pi]
};

/// A planar curve of straight and circular pieces (piecewise-constant curvature), starting at a
/// given point and heading. Curved roads that are not arcs (clothoids, splines) are approximated
/// by many short arcs: `clothoid` does so for a linearly varying curvature.
///
/// Beyond its ends the frame continues along the end tangents, so every world point has a frame
/// pose. Within a piece, the conversions are exact and smooth; where the lateral offset reaches
/// the radius of curvature (`1 - kappa d <= 0`) the frame is singular and the conversions throw.
class Centreline {
 public:
  /// A centreline starting at (x, y) with the given heading [rad].
  explicit Centreline(double x = 0.0, double y = 0.0, double heading = 0.0) {
    detail::require(std::isfinite(x), "x", x, "must be finite");
    detail::require(std::isfinite(y), "y", y, "must be finite");
    detail::require(std::isfinite(heading), "heading", heading, "must be finite");
    end_ = {x, y, heading};
  }

  /// Appends a straight piece of `length` [m].
  Centreline& straight(double length) { return arc(length, 0.0); }

  /// Appends a circular arc of `length` [m] and signed `curvature` [1/m] (positive: turning left).
  Centreline& arc(double length, double curvature) {
    detail::require(std::isfinite(length) && length > 0, "length", length, "must be positive");
    detail::require(std::isfinite(curvature), "curvature", curvature, "must be finite");
    detail::require(std::abs(curvature) * length < 2 * std::numbers::pi, "curvature * length",
                    curvature * length, "a piece must turn by less than a full circle");
    const Piece p{end_.x, end_.y, end_.heading, length_, length, curvature};
    pieces_.push_back(p);
    length_ += length;
    end_ = at_piece(p, length);
    return *this;
  }

  /// Appends `pieces` arcs over `length` [m] whose curvature goes linearly from `curvature_start`
  /// to `curvature_end` (a clothoid, sampled at each piece's midpoint).
  Centreline& clothoid(double length, double curvature_start, double curvature_end,
                       int pieces = 32) {
    detail::require(pieces >= 1, "pieces", pieces, "must be at least 1");
    detail::require(std::isfinite(length) && length > 0, "length", length, "must be positive");
    const double piece = length / pieces;
    for (int i = 0; i < pieces; ++i) {
      const double f = (i + 0.5) / pieces;
      arc(piece, curvature_start + f * (curvature_end - curvature_start));
    }
    return *this;
  }

  /// Total arc length [m].
  double length() const { return length_; }
  /// Number of pieces.
  std::size_t pieces() const { return pieces_.size(); }

  /// The centreline's point and tangent heading at arc length s (extrapolated beyond the ends).
  WorldPose at(double s) const {
    require_pieces();
    detail::require(std::isfinite(s), "s", s, "must be finite");
    const Piece& p = piece_containing(s);
    return at_piece(p, s - p.s0);
  }

  /// Signed curvature at arc length s [1/m] (0 beyond the ends).
  double curvature(double s) const {
    require_pieces();
    if (s < 0 || s > length_) return 0.0;
    return piece_containing(s).curvature;
  }

  /// World pose of a frame pose.
  WorldPose to_world(const FramePose& f) const {
    detail::require(std::isfinite(f.d), "d", f.d, "must be finite");
    detail::require(std::isfinite(f.heading), "heading", f.heading, "must be finite");
    const WorldPose c = at(f.s);
    return {c.x - f.d * std::sin(c.heading), c.y + f.d * std::cos(c.heading),
            wrap(c.heading + f.heading)};
  }

  /// Frame pose of a world pose: the nearest point of the centreline (over all pieces, with the
  /// end tangents extended). Throws hlmpc::invalid_argument for non-finite input.
  FramePose to_frame(const WorldPose& w) const {
    require_pieces();
    detail::require(std::isfinite(w.x), "x", w.x, "must be finite");
    detail::require(std::isfinite(w.y), "y", w.y, "must be finite");
    detail::require(std::isfinite(w.heading), "heading", w.heading, "must be finite");
    double best_s = 0.0, best_dist = std::numeric_limits<double>::infinity();
    auto consider = [&](double s) {
      const WorldPose c = at(s);
      const double dist = std::hypot(w.x - c.x, w.y - c.y);
      if (dist < best_dist) {
        best_dist = dist;
        best_s = s;
      }
    };
    for (const Piece& p : pieces_) consider(p.s0 + project(p, w.x, w.y));
    // The tangent lines beyond the two ends.
    const Piece& first = pieces_.front();
    const double before =
        (w.x - first.x0) * std::cos(first.heading0) + (w.y - first.y0) * std::sin(first.heading0);
    if (before < 0) consider(before);
    const double after =
        (w.x - end_.x) * std::cos(end_.heading) + (w.y - end_.y) * std::sin(end_.heading);
    if (after > 0) consider(length_ + after);
    const WorldPose c = at(best_s);
    const double d = -(w.x - c.x) * std::sin(c.heading) + (w.y - c.y) * std::cos(c.heading);
    return {best_s, d, wrap(w.heading - c.heading)};
  }

  /// Jacobian of the frame pose (s, d, relative heading) with respect to the world pose
  /// (x, y, heading), at a frame pose.
  Eigen::Matrix3d jacobian_to_frame(const FramePose& f) const {
    const WorldPose c = at(f.s);
    const double k = curvature(f.s), scale = scale_at(k, f.d);
    const double cs = std::cos(c.heading), sn = std::sin(c.heading);
    Eigen::Matrix3d j;
    j << cs / scale, sn / scale, 0.0,  //
        -sn, cs, 0.0,                  //
        -k * cs / scale, -k * sn / scale, 1.0;
    return j;
  }

  /// Jacobian of the world pose (x, y, heading) with respect to the frame pose (s, d, relative
  /// heading): the inverse of jacobian_to_frame at the same point.
  Eigen::Matrix3d jacobian_to_world(const FramePose& f) const {
    const WorldPose c = at(f.s);
    const double k = curvature(f.s), scale = scale_at(k, f.d);
    const double cs = std::cos(c.heading), sn = std::sin(c.heading);
    Eigen::Matrix3d j;
    j << cs * scale, -sn, 0.0,  //
        sn * scale, cs, 0.0,    //
        k, 0.0, 1.0;
    return j;
  }

  /// Frame velocity (ds/dt, dd/dt) of a world velocity (vx, vy) at frame pose f.
  Eigen::Vector2d to_frame_velocity(const FramePose& f, const Eigen::Vector2d& v) const {
    return jacobian_to_frame(f).topLeftCorner<2, 2>() * v;
  }

  /// Arc length of the curve offset by `d` between centreline arc lengths s0 and s1 (s1 >= s0):
  /// the length of a lane whose centre lies d to the left.
  double offset_length(double s0, double s1, double d) const {
    require_pieces();
    detail::require(std::isfinite(s0) && std::isfinite(s1) && s1 >= s0, "s1", s1,
                    "must be finite and not below s0");
    double total = 0.0;
    auto add = [&](double a, double b, double k) {
      if (b > a) total += (b - a) * scale_at(k, d);
    };
    add(s0, std::min(s1, 0.0), 0.0);
    for (const Piece& p : pieces_) {
      add(std::max(s0, p.s0), std::min(s1, p.s0 + p.length), p.curvature);
    }
    add(std::max(s0, length_), s1, 0.0);
    return total;
  }

 private:
  struct Piece {
    double x0, y0, heading0;  // start point and heading
    double s0;                // arc length at the start
    double length;
    double curvature;
  };

  static double wrap(double a) {
    a = std::remainder(a, 2 * std::numbers::pi);
    return a <= -std::numbers::pi ? a + 2 * std::numbers::pi : a;
  }

  static double scale_at(double k, double d) {
    const double scale = 1.0 - k * d;
    detail::require(scale > 1e-9, "1 - curvature * d", scale,
                    "the lateral offset reaches the centre of curvature (singular frame)");
    return scale;
  }

  void require_pieces() const {
    detail::require(!pieces_.empty(), "pieces", 0, "the centreline has no piece yet");
  }

  const Piece& piece_containing(double s) const {
    auto it = std::upper_bound(pieces_.begin(), pieces_.end(), s,
                               [](double v, const Piece& p) { return v < p.s0; });
    return it == pieces_.begin() ? pieces_.front() : *std::prev(it);
  }

  // Point at local arc length sigma; beyond [0, length] the piece continues along its tangent.
  static WorldPose at_piece(const Piece& p, double sigma) {
    if (sigma > p.length && p.curvature != 0.0) {
      const WorldPose e = at_piece(p, p.length);
      const double extra = sigma - p.length;
      return {e.x + extra * std::cos(e.heading), e.y + extra * std::sin(e.heading), e.heading};
    }
    if (sigma < 0 && p.curvature != 0.0) {
      return {p.x0 + sigma * std::cos(p.heading0), p.y0 + sigma * std::sin(p.heading0), p.heading0};
    }
    const double k = p.curvature, h = p.heading0 + k * sigma;
    if (std::abs(k * sigma) < 1e-9) {
      // Straight (or nearly): the chord formula below loses precision.
      const double mid = p.heading0 + 0.5 * k * sigma;
      return {p.x0 + sigma * std::cos(mid), p.y0 + sigma * std::sin(mid), h};
    }
    return {p.x0 + (std::sin(h) - std::sin(p.heading0)) / k,
            p.y0 - (std::cos(h) - std::cos(p.heading0)) / k, h};
  }

  // Local arc length of the point of piece p nearest to (x, y), within [0, length].
  static double project(const Piece& p, double x, double y) {
    const double cs = std::cos(p.heading0), sn = std::sin(p.heading0);
    if (p.curvature == 0.0) return std::clamp((x - p.x0) * cs + (y - p.y0) * sn, 0.0, p.length);
    const double r = 1.0 / p.curvature;
    const double cx = p.x0 - r * sn, cy = p.y0 + r * cs;  // centre of the circle
    // Angles around the centre grow at rate curvature along the arc; measure from its middle.
    const double mid_heading = p.heading0 + 0.5 * p.curvature * p.length;
    const double mid_angle = std::atan2(-std::cos(mid_heading) * r, std::sin(mid_heading) * r);
    const double angle = std::atan2(y - cy, x - cx);
    return std::clamp(0.5 * p.length + wrap(angle - mid_angle) / p.curvature, 0.0, p.length);
  }

  std::vector<Piece> pieces_;
  double length_ = 0.0;
  WorldPose end_;
};

}  // namespace hlmpc
