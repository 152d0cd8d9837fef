// The stop along a path (PathStop) on a curved path: the acceleration it
// hands to the feed-forward is the second derivative of the positions it
// produces (finite differences over the ticks), the speed falls at the
// stop's deceleration, and the positions stay on the path.
#include <cmath>
#include <cstdio>
#include <vector>

#include "trajectory/path_stop.hpp"

#include <CppUTest/TestHarness.h>

using namespace robotenis;

namespace {

// A circle of radius r in the z = 0.75 plane at a constant 4 m/s (at full rate).
struct Circle {
  double r = 0.15;
  double speed = 4.0;
  CartesianSample operator()(double tau) const {
    const double w = speed / r;
    CartesianSample s;
    s.p_m = Vec3(r * std::cos(w * tau), r * std::sin(w * tau), 0.75);
    s.v_m_s = Vec3(-r * w * std::sin(w * tau), r * w * std::cos(w * tau), 0.0);
    s.a_m_s2 = Vec3(-r * w * w * std::cos(w * tau), -r * w * w * std::sin(w * tau), 0.0);
    return s;
  }
};

}  // namespace

TEST_GROUP(PathStop){};

TEST(PathStop, OnACircleTheAccelerationIsThatOfThePositions) {
  const Circle circle;
  const double period = 1e-3;
  const double decel = 50.0;
  PathStop stop(decel, period, 1.5 * period);
  stop.begin(0.0, circle.speed);
  std::vector<CartesianSample> s;
  for (int k = 0; k < 200 && !stop.at_rest(); ++k) s.push_back(stop.step(circle).now);
  CHECK(s.size() > 70);
  double worst = 0.0;
  double worst_tangential = 0.0;
  for (std::size_t k = 1; k + 2 < s.size(); ++k) {
    const Vec3 fd = (s[k + 1].p_m - 2.0 * s[k].p_m + s[k - 1].p_m) / (period * period);
    const Vec3 t = s[k].v_m_s.normalized();
    worst = std::fmax(worst, (fd - s[k].a_m_s2).norm());
    worst_tangential = std::fmax(worst_tangential, std::fabs(s[k].a_m_s2.dot(t) + decel));
    // On the circle.
    DOUBLES_EQUAL(circle.r, std::hypot(s[k].p_m.x(), s[k].p_m.y()), 1e-12);
  }
  // The centripetal acceleration is up to v^2 / r = 107 m/s^2 at the start;
  // the finite differences of the positions agree with the samples' own
  // acceleration within 0.05 m/s^2 (measured 0.017: the midpoint rule's step).
  std::printf("\n  stop on a 150 mm circle from 4 m/s: %zu ticks, |a - d2p/dt2| <= %.3f m/s^2", s.size(), worst);
  CHECK(worst < 0.05);
  CHECK(worst_tangential < 1e-9);          // along the path: exactly the stop's deceleration
  CHECK(s.front().a_m_s2.norm() > 100.0);  // the curvature is in it (a straight-line stop would say 50)
}
