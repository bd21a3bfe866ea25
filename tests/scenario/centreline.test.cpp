#include "hlmpc/scenario/centreline.hpp"

#include <doctest/doctest.h>

#include <cmath>
#include <numbers>

#include "hlmpc/core/random.hpp"

using namespace hlmpc;

namespace {

Eigen::Vector3d vec(const WorldPose& w) {
  return {w.x, w.y, w.heading};
}
Eigen::Vector3d vec(const FramePose& f) {
  return {f.s, f.d, f.heading};
}
WorldPose world(const Eigen::Vector3d& v) {
  return {v(0), v(1), v(2)};
}
FramePose frame(const Eigen::Vector3d& v) {
  return {v(0), v(1), v(2)};
}

// Round trips, and both Jacobians against central differences and against each other, at
// random frame poses within `max_offset` of the centreline.
void check_frame(const Centreline& c, double max_offset, std::uint64_t seed) {
  Random r(seed);
  for (int i = 0; i < 200; ++i) {
    const FramePose f{r.uniform(0.0, c.length()), r.uniform(-max_offset, max_offset),
                      r.uniform(-1.0, 1.0)};
    const WorldPose w = c.to_world(f);
    const FramePose back = c.to_frame(w);
    CAPTURE(f.s);
    CAPTURE(f.d);
    CHECK(back.s == doctest::Approx(f.s).epsilon(1e-9).scale(c.length()));
    CHECK(back.d == doctest::Approx(f.d).epsilon(1e-9).scale(10));
    CHECK(back.heading == doctest::Approx(f.heading).epsilon(1e-9));

    const Eigen::Matrix3d to_world = c.jacobian_to_world(f);
    const Eigen::Matrix3d to_frame = c.jacobian_to_frame(f);
    CHECK((to_frame * to_world - Eigen::Matrix3d::Identity()).norm() < 1e-12);
    constexpr double h = 1e-6;
    Eigen::Matrix3d fd_world, fd_frame;
    for (int j = 0; j < 3; ++j) {
      Eigen::Vector3d e = Eigen::Vector3d::Zero();
      e(j) = h;
      fd_world.col(j) =
          (vec(c.to_world(frame(vec(f) + e))) - vec(c.to_world(frame(vec(f) - e)))) / (2 * h);
      fd_frame.col(j) =
          (vec(c.to_frame(world(vec(w) + e))) - vec(c.to_frame(world(vec(w) - e)))) / (2 * h);
    }
    CHECK((fd_world - to_world).norm() < 1e-6);
    CHECK((fd_frame - to_frame).norm() < 1e-6);
  }
}

}  // namespace

TEST_CASE("centreline: a straight line is a shifted, rotated Cartesian frame") {
  Centreline c(10.0, 5.0, std::numbers::pi / 2);
  c.straight(100.0);
  const WorldPose w = c.to_world({20.0, 3.0, 0.1});
  CHECK(w.x == doctest::Approx(7.0));
  CHECK(w.y == doctest::Approx(25.0));
  CHECK(w.heading == doctest::Approx(std::numbers::pi / 2 + 0.1));
  // Beyond both ends the frame continues along the tangent.
  CHECK(c.to_frame({10.0, -20.0, 0.0}).s == doctest::Approx(-25.0));
  CHECK(c.to_frame({9.0, 205.0, 0.0}).s == doctest::Approx(200.0));
  CHECK(c.to_frame({9.0, 205.0, 0.0}).d == doctest::Approx(1.0));
  check_frame(c, 10.0, 1);
}

TEST_CASE("centreline: on a circle, s is the angle times the radius and d the radial offset") {
  const double radius = 50.0;
  Centreline c(radius, 0.0, std::numbers::pi / 2);  // counter-clockwise around the origin
  c.arc(0.75 * 2 * std::numbers::pi * radius, 1.0 / radius);
  for (double angle : {0.3, 1.7, 3.0, 4.2}) {
    const double r = radius - 4.0;  // 4 m to the left: towards the centre
    const FramePose f = c.to_frame({r * std::cos(angle), r * std::sin(angle), angle});
    CHECK(f.s == doctest::Approx(angle * radius));
    CHECK(f.d == doctest::Approx(4.0));
    CHECK(f.heading == doctest::Approx(-std::numbers::pi / 2));
  }
  // A lane 5 m inside is shorter by the factor (1 - d / R).
  CHECK(c.offset_length(10.0, 110.0, 5.0) == doctest::Approx(100.0 * (1 - 5.0 / radius)));
  CHECK(c.to_frame_velocity({30.0, 5.0, 0.0}, {0.0, 9.0})(0) ==
        doctest::Approx(9.0 / (1 - 5.0 / radius) * std::cos(30.0 / radius)));
  check_frame(c, 12.0, 2);
}

TEST_CASE("centreline: a clothoid-like curve of many arcs, right and left turns") {
  Centreline c(-3.0, 2.0, 0.4);
  c.straight(30.0)
      .clothoid(80.0, 0.0, 1.0 / 60.0)
      .arc(40.0, 1.0 / 60.0)
      .clothoid(60.0, 0.02, -0.03);
  CHECK(c.pieces() == 1 + 32 + 1 + 32);
  CHECK(c.length() == doctest::Approx(210.0));
  // Heading is the integral of the curvature.
  const double turned = 80.0 * 0.5 / 60.0 + 40.0 / 60.0 + 60.0 * 0.5 * (0.02 - 0.03);
  CHECK(c.at(210.0).heading == doctest::Approx(0.4 + turned));
  check_frame(c, 8.0, 3);
}

TEST_CASE("centreline: bad input is refused with the value named") {
  Centreline c;
  CHECK_THROWS_WITH_AS(c.at(1.0), doctest::Contains("no piece"), invalid_argument);
  CHECK_THROWS_WITH_AS(c.straight(-1.0), doctest::Contains("length = -1"), invalid_argument);
  CHECK_THROWS_AS(c.arc(10.0, 1.0), invalid_argument);  // more than a full turn
  c.arc(10.0, 0.1);
  CHECK_THROWS_AS(c.to_frame({NAN, 0.0, 0.0}), invalid_argument);
  CHECK_THROWS_WITH_AS(c.jacobian_to_frame({5.0, 10.0, 0.0}), doctest::Contains("singular"),
                       invalid_argument);
}
