// Geometry, random processes and the two scenarios' sampled statistics (spec §4, §4b).
#include <doctest/doctest.h>

#include <cmath>
#include <numbers>
#include <vector>

#include "hlmpc/hlmpc.hpp"
#include "programs/solvers.hpp"  // the programs library's solvers, compiled once

namespace {

struct Moments {
  double mean = 0, stddev = 0, min = INFINITY, max = -INFINITY;
};
Moments moments(const std::vector<double>& v) {
  Moments m;
  for (double x : v) {
    m.mean += x;
    m.min = std::min(m.min, x);
    m.max = std::max(m.max, x);
  }
  m.mean /= v.size();
  for (double x : v) m.stddev += (x - m.mean) * (x - m.mean);
  m.stddev = std::sqrt(m.stddev / (v.size() - 1));
  return m;
}

}  // namespace

static_assert(hlmpc::Scenario<hlmpc::LaneChangeScenario>);
static_assert(hlmpc::Scenario<hlmpc::ReferenceScenario>);

TEST_CASE("separating-axis overlap of oriented boxes") {
  using hlmpc::OrientedBox;
  const OrientedBox a{0, 0, 0, 4, 2};
  SUBCASE("touching edges and corners count as contact") {
    CHECK(hlmpc::overlaps(a, OrientedBox{4.0, 0, 0, 4, 2}));
    CHECK(hlmpc::overlaps(a, OrientedBox{0, 2.0, 0, 4, 2}));
    CHECK(hlmpc::overlaps(a, OrientedBox{4.0, 2.0, 0, 4, 2}));
  }
  SUBCASE("just apart") {
    CHECK_FALSE(hlmpc::overlaps(a, OrientedBox{4.0 + 1e-6, 0, 0, 4, 2}));
    CHECK_FALSE(hlmpc::overlaps(a, OrientedBox{0, 2.0 + 1e-6, 0, 4, 2}));
  }
  SUBCASE("contained and identical") {
    CHECK(hlmpc::overlaps(a, OrientedBox{0.5, 0.2, 0.3, 1, 0.5}));
    CHECK(hlmpc::overlaps(a, a));
  }
  SUBCASE("rotated: separated although the bounding boxes overlap") {
    // A 2 x 2 square at 45 degrees beyond a's corner (2, 1): its bounding box reaches into a,
    // but the square's edge normal (1, 1)/sqrt(2) separates them by about 0.13 m.
    const OrientedBox r{3.3, 1.3, std::numbers::pi / 4, 2.0, 2.0};
    const Eigen::Vector2d rx = r.longitudinal_extent(), ry = r.lateral_extent();
    REQUIRE(rx(0) < 2.0);  // bounding boxes overlap...
    REQUIRE(ry(0) < 1.0);
    CHECK_FALSE(hlmpc::overlaps(a, r));  // ...the boxes do not
    CHECK_FALSE(hlmpc::overlaps(r, a));
    // Moved towards a along the diagonal, it touches a's corner.
    const OrientedBox closer{r.x - 0.2, r.y - 0.2, r.heading, 2.0, 2.0};
    CHECK(hlmpc::overlaps(a, closer));
  }
  SUBCASE("a rotated long box crossing another") {
    const OrientedBox bar{0, 0, std::numbers::pi / 2, 10, 0.2};
    CHECK(hlmpc::overlaps(a, bar));
    CHECK_FALSE(hlmpc::overlaps(OrientedBox{5, 0, 0, 4, 2}, bar));
  }
  SUBCASE("corners and extents") {
    const OrientedBox b{1, 2, std::numbers::pi / 2, 4, 2};
    const auto c = b.corners();
    CHECK(c[0].x() == doctest::Approx(0.0));  // front left: 2 ahead (+y), 1 to the left (-x)
    CHECK(c[0].y() == doctest::Approx(4.0));
    CHECK(b.lateral_extent()(0) == doctest::Approx(0.0));
    CHECK(b.lateral_extent()(1) == doctest::Approx(4.0));
    CHECK(b.longitudinal_extent()(1) == doctest::Approx(2.0));
  }
}

TEST_CASE("the random source is seeded, reproducible and has the right moments") {
  hlmpc::Random a(7), b(7), c(8);
  bool all_same = true, any_differs = false;
  for (int i = 0; i < 100; ++i) {
    const double x = a.normal(), y = b.normal(), z = c.normal();
    all_same = all_same && x == y;
    any_differs = any_differs || x != z;
  }
  CHECK(all_same);
  CHECK(any_differs);
  hlmpc::Random r(1);
  std::vector<double> u, n;
  for (int i = 0; i < 200000; ++i) {
    u.push_back(r.uniform(3, 8));
    n.push_back(r.normal(50, 10));
  }
  const Moments mu = moments(u), mn = moments(n);
  CHECK(mu.min >= 3.0);
  CHECK(mu.max < 8.0);
  CHECK(mu.mean == doctest::Approx(5.5).epsilon(0.01));
  CHECK(mu.stddev == doctest::Approx(5 / std::sqrt(12.0)).epsilon(0.01));
  CHECK(mn.mean == doctest::Approx(50).epsilon(0.002));
  CHECK(mn.stddev == doctest::Approx(10).epsilon(0.01));
}

TEST_CASE("the Ornstein-Uhlenbeck speed process: stationary mean, spread and correlation time") {
  hlmpc::Random r(3);
  std::vector<double> values, lagged;
  for (int run = 0; run < 400; ++run) {
    hlmpc::OrnsteinUhlenbeck p(4.0, 1.0, 2.0, r, 0.0);
    const double v0 = p.value();
    for (int k = 0; k < 20; ++k) p.advance(0.1, r);  // 2 s: one correlation time
    values.push_back(v0);
    lagged.push_back(p.value());
  }
  const Moments m0 = moments(values), m1 = moments(lagged);
  CHECK(m0.mean == doctest::Approx(4.0).epsilon(0.05));
  CHECK(m1.mean == doctest::Approx(4.0).epsilon(0.05));
  CHECK(m1.stddev == doctest::Approx(1.0).epsilon(0.1));
  double cov = 0;
  for (std::size_t i = 0; i < values.size(); ++i) {
    cov += (values[i] - m0.mean) * (lagged[i] - m1.mean);
  }
  const double corr = cov / (values.size() - 1) / (m0.stddev * m1.stddev);
  CHECK(corr == doctest::Approx(std::exp(-1.0)).epsilon(0.2));
  hlmpc::OrnsteinUhlenbeck floor(0.0, 1.0, 2.0, r, 0.0);
  for (int k = 0; k < 1000; ++k) CHECK(floor.advance(0.1, r) >= 0.0);
}

TEST_CASE("the paper scenario's sampled statistics match spec §4") {
  const auto settings = hlmpc::LaneChangeSettings::curriculum(3);
  std::vector<double> ego_x, ego_v, chance_x, front_offset, front_v, flow_v, gap;
  for (std::uint64_t seed = 0; seed < 3000; ++seed) {
    hlmpc::LaneChangeScenario s(settings, seed);
    const auto e = s.ego_start();
    CHECK_EQ(e.y, -2.5);
    CHECK_EQ(e.heading, 0.0);
    ego_x.push_back(e.x);
    ego_v.push_back(e.speed);
    chance_x.push_back(s.chance().x);
    CHECK_EQ(s.chance().y, 2.5);
    front_offset.push_back(s.nearest_front_vehicle().x - s.chance().x);
    front_v.push_back(s.nearest_front_vehicle().speed);
    CHECK_EQ(s.nearest_front_vehicle().y, -2.5);
    if (seed < 300) {
      for (int k = 0; k < 30; ++k) s.advance(0.1);  // 3 s later: the flow speed is stationary
      flow_v.push_back(s.chance().speed);
      // The free space between the cars around the gap: 12 m up to the small deviations.
      const auto obstacles = s.obstacles();
      gap.push_back(obstacles[settings.cars_behind].body.longitudinal_extent()(0) -
                    obstacles[0].body.longitudinal_extent()(1));
    }
  }
  const Moments ex = moments(ego_x), ev = moments(ego_v), cx = moments(chance_x),
                fo = moments(front_offset), fv = moments(front_v), vf = moments(flow_v),
                g = moments(gap);
  CHECK(ex.mean == doctest::Approx(30).epsilon(0.005));
  CHECK(ex.stddev == doctest::Approx(2.5).epsilon(0.05));
  CHECK(ev.min >= 3.0);
  CHECK(ev.max <= 8.0);
  CHECK(ev.mean == doctest::Approx(5.5).epsilon(0.03));
  CHECK(cx.mean == doctest::Approx(50).epsilon(0.01));
  CHECK(cx.stddev == doctest::Approx(10).epsilon(0.05));
  CHECK(fo.min >= 20.0);
  CHECK(fo.max <= 25.0);
  CHECK(fv.min >= 0.5);
  CHECK(fv.max <= 3.0);
  CHECK(vf.mean == doctest::Approx(4.0).epsilon(0.05));
  CHECK(vf.stddev == doctest::Approx(1.0).epsilon(0.15));
  CHECK(vf.min >= 0.0);
  CHECK(g.mean == doctest::Approx(12.0).epsilon(0.02));
  CHECK(g.stddev < 0.6);
}

TEST_CASE("curricula set the flow speed; curriculum 1 is static") {
  CHECK_EQ(hlmpc::LaneChangeSettings::curriculum(2).flow_speed_mean, 2.0);
  CHECK_EQ(hlmpc::LaneChangeSettings::curriculum(2).flow_speed_std, 0.5);
  CHECK_THROWS_AS(hlmpc::LaneChangeSettings::curriculum(4), hlmpc::invalid_argument);
  hlmpc::LaneChangeScenario s(hlmpc::LaneChangeSettings::curriculum(1), 5);
  const double x0 = s.chance().x;
  for (int k = 0; k < 50; ++k) s.advance(0.1);
  CHECK_EQ(s.chance().speed, 0.0);
  CHECK_EQ(s.chance().x, x0);
}

TEST_CASE("front vehicles stop before the dead end") {
  auto settings = hlmpc::LaneChangeSettings::curriculum(3);
  settings.front_speed_min = settings.front_speed_max = 3.0;
  hlmpc::LaneChangeScenario s(settings, 11);
  for (int k = 0; k < 150; ++k) s.advance(0.1);
  for (const auto& o : s.obstacles()) {
    if (o.kind != hlmpc::Obstacle::Kind::front) continue;
    CHECK(o.body.longitudinal_extent()(1) < s.dead_end_x());
    CHECK_EQ(o.speed, 0.0);
  }
}

TEST_CASE("contacts and the merge condition of the paper scenario") {
  hlmpc::LaneChangeScenario s(hlmpc::LaneChangeSettings::curriculum(3), 2);
  const auto c = s.chance();
  using hlmpc::Contact;
  using hlmpc::OrientedBox;
  CHECK(s.contact(OrientedBox{s.ego_start().x, -2.5, 0, 4, 2}) == Contact::none);
  const auto& car = s.obstacles()[3].body;
  CHECK(s.contact(OrientedBox{car.x + 1, car.y, 0.2, 4, 2}) == Contact::vehicle);
  CHECK(s.contact(OrientedBox{s.dead_end_x() + 1, -2.5, 0, 4, 2}) == Contact::dead_end);
  CHECK(s.contact(OrientedBox{s.ego_start().x, -4.2, 0, 4, 2}) == Contact::road_edge);
  CHECK(s.merged(OrientedBox{c.x, 2.5, 0, 4, 2}));
  CHECK(s.merged(OrientedBox{c.x + 0.5, 2.9, 0.09, 4, 2}));
  CHECK_FALSE(s.merged(OrientedBox{c.x, 2.5, 0.2, 4, 2}));
  CHECK_FALSE(s.merged(OrientedBox{c.x, 3.1, 0, 4, 2}));
  CHECK_FALSE(s.merged(OrientedBox{c.x - 5.5, 2.5, 0, 4, 2}));  // reaches into the rear car
  CHECK_FALSE(s.merged(OrientedBox{c.x, -2.5, 0, 4, 2}));
}

TEST_CASE("observation of Eq. 8") {
  hlmpc::LaneChangeScenario s(hlmpc::LaneChangeSettings::curriculum(2), 9);
  const auto o = hlmpc::observe(s, s.ego_start());
  CHECK_EQ(o(0), s.ego_start().x);
  CHECK_EQ(o(1), -2.5);
  CHECK_EQ(o(3), s.ego_start().speed);
  CHECK_EQ(o(4), s.chance().x);
  CHECK_EQ(o(5), 2.5);
  CHECK_EQ(o(6), s.chance().speed);
  CHECK_EQ(o(7), s.nearest_front_vehicle().x);
  CHECK_EQ(o(9), s.nearest_front_vehicle().speed);
}

TEST_CASE("the reference scenario's statistics and success test match spec §4b") {
  for (int cur = 1; cur <= 3; ++cur) {
    const auto settings = hlmpc::ReferenceScenarioSettings::curriculum(cur);
    std::vector<double> offset, speed, front;
    for (std::uint64_t seed = 0; seed < 1000; ++seed) {
      hlmpc::ReferenceScenario s(settings, seed);
      const auto e = s.ego_start();
      CHECK(e.x >= 5.0);
      CHECK(e.x <= 35.0);
      CHECK_EQ(e.y, -3.0);
      offset.push_back(s.chance().x - e.x);
      speed.push_back(s.chance().speed);
      front.push_back(s.nearest_front_vehicle().x - s.chance().x);
      CHECK_EQ(s.goal().x, s.chance().x + 2.0);
      CHECK_EQ(s.goal().y, 3.0);
    }
    const Moments o = moments(offset), v = moments(speed), f = moments(front);
    constexpr double lo[] = {15, 15, 10}, hi[] = {55, 40, 30}, vlo[] = {0, 0.5, 2},
                     vhi[] = {0, 2, 4}, flo[] = {15, 15, 20};
    CHECK(o.min >= lo[cur - 1]);
    CHECK(o.max <= hi[cur - 1]);
    CHECK(o.mean == doctest::Approx(0.5 * (lo[cur - 1] + hi[cur - 1])).epsilon(0.03));
    CHECK(v.min >= vlo[cur - 1]);
    CHECK(v.max <= vhi[cur - 1]);
    CHECK(f.min >= flo[cur - 1]);
    CHECK(f.max <= 25.0);
  }
  hlmpc::ReferenceScenario s(hlmpc::ReferenceScenarioSettings::curriculum(1), 1);
  const auto g = s.goal();
  CHECK(s.merged(hlmpc::OrientedBox{g.x, g.y, 0, 4, 2}));
  // 0.5 * 1.5 + 5 * 0.01 = 0.8 > pi/4 in curriculum 1.
  CHECK_FALSE(s.merged(hlmpc::OrientedBox{g.x + 1.5, g.y, 0.01, 4, 2}));
  CHECK(s.contact(hlmpc::OrientedBox{s.chance().x + 9, 3, 0, 4, 2}) == hlmpc::Contact::vehicle);
  CHECK(s.contact(hlmpc::OrientedBox{s.chance().x, 3, 0, 4, 2}) == hlmpc::Contact::none);
}

TEST_CASE("bad scenario settings are rejected with the field named") {
  auto s = hlmpc::LaneChangeSettings::curriculum(3);
  s.flow_speed_std = -1;
  CHECK_THROWS_WITH_AS(hlmpc::LaneChangeScenario(s, 1), doctest::Contains("flow_speed_std"),
                       hlmpc::invalid_argument);
  auto r = hlmpc::ReferenceScenarioSettings::curriculum(3);
  r.gap_offset_max = 1;
  CHECK_THROWS_WITH_AS(hlmpc::ReferenceScenario(r, 1), doctest::Contains("gap_offset_max"),
                       hlmpc::invalid_argument);
}
