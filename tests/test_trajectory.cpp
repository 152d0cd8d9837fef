// 4-5-6-7 segments and chained motions checked by dense sampling and finite
// differences: the polynomial's end conditions and peaks, the binding limit
// of every segment, continuity of chained motions, and the validation that
// guards a motion before it runs.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <limits>
#include <random>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "core/status.hpp"
#include "kinematics/kinematics.hpp"
#include "params/robot_params.hpp"
#include "support/reference_dynamics.hpp"
#include "trajectory/path_stop.hpp"
#include "trajectory/trajectory.hpp"

#include <CppUTest/TestHarness.h>

using robotenis::CartesianSample;
using robotenis::DeltaKinematics;
using robotenis::Error;
using robotenis::Motion;
using robotenis::MotionCheckOptions;
using robotenis::PathStop;
using robotenis::Result;
using robotenis::RobotParams;
using robotenis::Segment;
using robotenis::Status;
using robotenis::Vec3;

namespace {

#define CHECK_STATUS(expected, actual) STRCMP_EQUAL(robotenis::to_string(expected), robotenis::to_string(actual))

constexpr double kG = 9.81;
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kInf = std::numeric_limits<double>::infinity();

// The table-tennis benchmark (shared/robotenis/motion-tabletennis.csv), m.
const Vec3 kTableTennis[21] = {
    {0.000, 0.000, 0.750},   {0.269, -0.261, 0.659}, {-0.035, -0.065, 0.656}, {0.261, 0.192, 0.728},
    {-0.064, -0.196, 0.836}, {0.183, 0.035, 0.708},  {-0.136, -0.136, 0.737}, {-0.104, 0.249, 0.733},
    {0.079, -0.105, 0.731},  {-0.074, 0.256, 0.664}, {-0.231, -0.102, 0.769}, {0.139, 0.192, 0.739},
    {0.012, -0.144, 0.689},  {-0.015, 0.232, 0.711}, {-0.047, -0.214, 0.820}, {-0.134, 0.137, 0.746},
    {0.052, -0.185, 0.796},  {0.181, 0.226, 0.755},  {0.179, -0.280, 0.828},  {-0.173, -0.098, 0.704},
    {0.242, 0.162, 0.748},
};

std::string message(const Error& e) {
  char buf[256];
  return std::string(robotenis::format_error(e, "segment", buf, sizeof buf));
}

bool contains(const std::string& text, const char* part) { return text.find(part) != std::string::npos; }

// s(u) and its derivatives, expanded from 35u^4 - 84u^5 + 70u^6 - 20u^7 here.
double poly_s(double u) {
  return 35 * std::pow(u, 4) - 84 * std::pow(u, 5) + 70 * std::pow(u, 6) - 20 * std::pow(u, 7);
}
double poly_ds(double u) {
  return 140 * std::pow(u, 3) - 420 * std::pow(u, 4) + 420 * std::pow(u, 5) - 140 * std::pow(u, 6);
}
double poly_d2s(double u) { return 420 * u * u - 1680 * std::pow(u, 3) + 2100 * std::pow(u, 4) - 840 * std::pow(u, 5); }

// Maximum of f over [0, 1]: a dense grid, then golden-section refinement.
template <typename F>
double dense_max(F f) {
  const int n = 200000;
  int best = 0;
  for (int i = 1; i <= n; ++i) {
    if (f(static_cast<double>(i) / n) > f(static_cast<double>(best) / n)) best = i;
  }
  double lo = std::max(0.0, (best - 1.0) / n);
  double hi = std::min(1.0, (best + 1.0) / n);
  const double gr = (std::sqrt(5.0) - 1.0) / 2.0;
  for (int k = 0; k < 200; ++k) {
    const double a = hi - gr * (hi - lo);
    const double b = lo + gr * (hi - lo);
    if (f(a) > f(b)) {
      hi = b;
    } else {
      lo = a;
    }
  }
  return f(0.5 * (lo + hi));
}

struct Peaks {
  double v = 0.0;
  double a = 0.0;
};

Peaks sample_peaks(const Segment& s, int samples) {
  Peaks pk;
  for (int n = 0; n <= samples; ++n) {
    const CartesianSample c = s.eval(s.duration_s() * n / samples);
    pk.v = std::max(pk.v, c.v_m_s.norm());
    pk.a = std::max(pk.a, c.a_m_s2.norm());
  }
  return pk;
}

}  // namespace

TEST_GROUP(Trajectory) {
  RobotParams params;
  DeltaKinematics kin{params};
};

TEST(Trajectory, ProfileEndsAtRestAndFollowsThePolynomial) {
  const Vec3 a(0.1, -0.2, 0.7);
  const Vec3 b(-0.15, 0.05, 0.85);
  const Result<Segment> seg = Segment::make(a, b, 4.0, 98.1);
  CHECK(seg.ok());
  const double t_end = seg->duration_s();
  const CartesianSample s0 = seg->eval(0.0);
  const CartesianSample s1 = seg->eval(t_end);
  CHECK((s0.p_m - a).norm() < 1e-15);
  CHECK((s1.p_m - b).norm() < 1e-15);
  for (const CartesianSample* s : {&s0, &s1}) {
    DOUBLES_EQUAL(0.0, s->v_m_s.norm(), 1e-15);
    DOUBLES_EQUAL(0.0, s->a_m_s2.norm(), 1e-15);
    DOUBLES_EQUAL(0.0, s->j_m_s3.norm(), 1e-15);
  }
  // Interior: the position is s(u) along the line; v, a, j are the time
  // derivatives (central differences, h = 1e-6 s).
  const Vec3 delta = b - a;
  const double h = 1e-6;
  double worst_s = 0.0;
  double worst_v = 0.0;
  double worst_a = 0.0;
  double worst_j = 0.0;
  for (int n = 1; n < 100; ++n) {
    const double t = t_end * n / 100.0;
    const double u = t / t_end;
    const CartesianSample c = seg->eval(t);
    const CartesianSample cp = seg->eval(t + h);
    const CartesianSample cm = seg->eval(t - h);
    worst_s = std::max(worst_s, (c.p_m - (a + delta * poly_s(u))).norm());
    worst_v = std::max(worst_v, ((cp.p_m - cm.p_m) / (2 * h) - c.v_m_s).norm());
    worst_a = std::max(worst_a, ((cp.v_m_s - cm.v_m_s) / (2 * h) - c.a_m_s2).norm() / 98.1);
    worst_j = std::max(worst_j, ((cp.a_m_s2 - cm.a_m_s2) / (2 * h) - c.j_m_s3).norm() / c.j_m_s3.norm());
  }
  std::printf("\n  trajectory: s(u) to %.2g m; FD of p, v, a vs v %.2g m/s, a %.2g (rel.), jerk %.2g (rel.)\n", worst_s,
              worst_v, worst_a, worst_j);
  CHECK(worst_s < 1e-15 * 100);
  CHECK(worst_v < 1e-8);
  CHECK(worst_a < 1e-7);
  // The jerk's relative error stays small except next to its zeros; 1e-5 is ample.
  CHECK(worst_j < 1e-5);
}

TEST(Trajectory, PeakFactorsMatchADenseSearch) {
  const double acc = dense_max([](double u) { return std::fabs(poly_d2s(u)); });
  const double vel = dense_max([](double u) { return poly_ds(u); });
  std::printf("\n  trajectory: max |s''| = %.10f (firmware %.10f), max s' = %.10f\n", acc,
              robotenis::peak_acceleration_factor(), vel);
  DOUBLES_EQUAL(acc, robotenis::peak_acceleration_factor(), 1e-9);
  DOUBLES_EQUAL(7.5131884, robotenis::peak_acceleration_factor(), 1e-7);
  DOUBLES_EQUAL(vel, robotenis::kPeakVelocityFactor, 1e-12);
  DOUBLES_EQUAL(2.1875, robotenis::kPeakVelocityFactor, 0.0);
  // s(0) = 0, s(1) = 1 and the ends at rest, from the expanded polynomial.
  DOUBLES_EQUAL(0.0, poly_s(0.0), 0.0);
  DOUBLES_EQUAL(1.0, poly_s(1.0), 1e-15);
}

TEST(Trajectory, TheBindingLimitIsMetAndTheOtherNeverExceeded) {
  // Crossover length: the velocity limit binds when 2.1875 D / v > sqrt(K_a D / a).
  std::mt19937_64 rng(20);
  std::normal_distribution<double> n01(0.0, 1.0);
  struct Limits {
    double v, a;
  };
  int bound_v = 0;
  int bound_a = 0;
  for (const Limits lim : {Limits{4.0, 98.1}, Limits{2.0, 39.24}, Limits{1.0, 50.0}}) {
    const double crossover = robotenis::peak_acceleration_factor() * lim.v * lim.v /
                             (robotenis::kPeakVelocityFactor * robotenis::kPeakVelocityFactor * lim.a);
    for (const double factor : {0.05, 0.3, 0.9, 1.1, 2.0, 5.0}) {
      const double length = factor * crossover;
      const Vec3 dir = Vec3(n01(rng), n01(rng), n01(rng)).normalized();
      const Vec3 start(0.01, -0.02, 0.75);
      const Result<Segment> seg = Segment::make(start, start + length * dir, lim.v, lim.a);
      CHECK(seg.ok());
      DOUBLES_EQUAL(length, seg->length_m(), 1e-12);
      const Peaks pk = sample_peaks(*seg, 20000);
      CHECK(pk.v <= lim.v * (1.0 + 1e-12));
      CHECK(pk.a <= lim.a * (1.0 + 1e-12));
      if (factor > 1.0) {
        CHECK_TEXT(pk.v >= lim.v * 0.999, "velocity limit should bind on a long segment");
        ++bound_v;
      } else {
        CHECK_TEXT(pk.a >= lim.a * 0.999, "acceleration limit should bind on a short segment");
        ++bound_a;
      }
    }
  }
  LONGS_EQUAL(9, bound_v);
  LONGS_EQUAL(9, bound_a);
}

TEST(Trajectory, SeedTestMotionDuration) {
  const Result<Segment> seg = Segment::make(Vec3(0.0, 0.0, 0.75), Vec3(-0.2, 0.2, 0.75), 2.0, 4.0 * kG);
  CHECK(seg.ok());
  std::printf("\n  trajectory: seed test motion lasts %.6f s\n", seg->duration_s());
  // The speed limit binds: T = (35/16) L / v_max, L = 0.2 sqrt(2) m (the paper's 0.3094 s).
  DOUBLES_EQUAL(35.0 / 16.0 * 0.2 * std::sqrt(2.0) / 2.0, seg->duration_s(), 1e-15);
  DOUBLES_EQUAL(0.3094, seg->duration_s(), 0.00005);
  const Peaks pk = sample_peaks(*seg, 20000);
  std::printf("  sampled peak speed %.9f m/s\n", pk.v);
  DOUBLES_EQUAL(2.0, pk.v, 1e-8);  // 20000 samples include u = 1/2
}

TEST(Trajectory, SegmentRejectsBadInput) {
  const Vec3 a(0.0, 0.0, 0.75);
  const Vec3 b(0.1, 0.0, 0.75);
  CHECK_STATUS(Status::kInvalidArgument, Segment::make(a, a, 4.0, 98.1).status());
  CHECK_STATUS(Status::kInvalidArgument, Segment::make(Vec3(kNaN, 0.0, 0.75), b, 4.0, 98.1).status());
  CHECK_STATUS(Status::kInvalidArgument, Segment::make(a, Vec3(0.0, kInf, 0.75), 4.0, 98.1).status());
  for (double bad : {0.0, -1.0, kNaN, kInf}) {
    CHECK_STATUS(Status::kInvalidArgument, Segment::make(a, b, bad, 98.1).status());
    CHECK_STATUS(Status::kInvalidArgument, Segment::make(a, b, 4.0, bad).status());
  }
}

TEST(Trajectory, ChainedMotionIsContinuousAndRestsAtTheEnds) {
  const Vec3 w[5] = {{0.0, 0.0, 0.75}, {0.2, -0.1, 0.7}, {-0.1, 0.25, 0.85}, {-0.25, -0.2, 0.65}, {0.1, 0.1, 0.8}};
  Motion m;
  CHECK_STATUS(Status::kOk, m.build(w, 5, 4.0, 98.1).status());
  LONGS_EQUAL(4, m.segment_count());
  double sum = 0.0;
  for (int i = 0; i < 4; ++i) {
    DOUBLES_EQUAL(sum, m.segment_start_s(i), 1e-15);
    sum += m.segment(i).duration_s();
    CHECK((m.segment(i).start() - w[i]).norm() == 0.0);
    CHECK((m.segment(i).end() - w[i + 1]).norm() == 0.0);
  }
  DOUBLES_EQUAL(sum, m.duration_s(), 1e-15);
  // At each joint: the waypoint, at rest, and p, v, a continuous across it.
  const double eps = 1e-9;
  for (int i = 1; i < 4; ++i) {
    const double tj = m.segment_start_s(i);
    const CartesianSample at = m.eval(tj);
    const CartesianSample before = m.eval(tj - eps);
    const CartesianSample after = m.eval(tj + eps);
    CHECK((at.p_m - w[i]).norm() < 1e-15);
    DOUBLES_EQUAL(0.0, at.v_m_s.norm(), 1e-15);
    DOUBLES_EQUAL(0.0, at.a_m_s2.norm(), 1e-15);
    CHECK((before.p_m - after.p_m).norm() < 1e-12);
    CHECK((before.v_m_s - after.v_m_s).norm() < 1e-9);
    CHECK((before.a_m_s2 - after.a_m_s2).norm() < 1e-6);
    LONGS_EQUAL(i, m.segment_at(tj));
    LONGS_EQUAL(i - 1, m.segment_at(tj - eps));
    LONGS_EQUAL(i, m.segment_at(tj + eps));
    LONGS_EQUAL(i - 1, m.segment_at(0.5 * (m.segment_start_s(i - 1) + tj)));
  }
  // Continuity over the whole motion: no jump between fine samples.
  double max_step = 0.0;
  CartesianSample prev = m.eval(0.0);
  for (int n = 1; n <= 100000; ++n) {
    const CartesianSample c = m.eval(m.duration_s() * n / 100000.0);
    max_step = std::max(max_step, (c.p_m - prev.p_m).norm());
    prev = c;
  }
  CHECK(max_step < 4.0 * m.duration_s() / 100000.0 * 1.001);
  // Clamped outside [0, T]: at rest on the first and last waypoints.
  for (double t : {-1.0, -1e-9, 0.0}) {
    const CartesianSample c = m.eval(t);
    CHECK((c.p_m - w[0]).norm() < 1e-15);
    DOUBLES_EQUAL(0.0, c.v_m_s.norm() + c.a_m_s2.norm() + c.j_m_s3.norm(), 1e-15);
    LONGS_EQUAL(0, m.segment_at(t));
  }
  for (double t : {m.duration_s(), m.duration_s() + 1e-9, m.duration_s() + 5.0}) {
    const CartesianSample c = m.eval(t);
    CHECK((c.p_m - w[4]).norm() < 1e-15);
    DOUBLES_EQUAL(0.0, c.v_m_s.norm() + c.a_m_s2.norm() + c.j_m_s3.norm(), 1e-15);
    LONGS_EQUAL(3, m.segment_at(t));
  }
}

TEST(Trajectory, BuildErrors) {
  const Vec3 w[4] = {{0.0, 0.0, 0.75}, {0.1, 0.0, 0.75}, {0.1, 0.0, 0.75}, {0.0, 0.1, 0.75}};
  Motion m;
  // A motion needs two waypoints.
  const Error one = m.build(w, 1, 4.0, 98.1);
  CHECK_STATUS(Status::kInvalidArgument, one.code);
  CHECK(contains(message(one), "at least 2 waypoints"));
  CHECK_STATUS(Status::kInvalidArgument, m.build(nullptr, 3, 4.0, 98.1).status());
  // Waypoints 2 and 3 coincide: segment 2 has zero length.
  const Error zero = m.build(w, 4, 4.0, 98.1);
  CHECK_STATUS(Status::kInvalidArgument, zero.code);
  LONGS_EQUAL(2, zero.index);
  CHECK_TEXT(contains(message(zero), "segment 2") && contains(message(zero), "zero length"), message(zero).c_str());
  LONGS_EQUAL(0, m.segment_count());
  // Limits.
  for (double bad : {0.0, -4.0, kNaN, kInf}) {
    const Error ev = m.build(w, 2, bad, 98.1);
    CHECK_STATUS(Status::kInvalidArgument, ev.code);
    CHECK_TEXT(contains(message(ev), "v_max"), message(ev).c_str());
    const Error ea = m.build(w, 2, 4.0, bad);
    CHECK_STATUS(Status::kInvalidArgument, ea.code);
    CHECK_TEXT(contains(message(ea), "a_max"), message(ea).c_str());
  }
  // Capacity: kMaxWaypoints fit, one more does not.
  static Vec3 many[Motion::kMaxWaypoints + 1];
  for (int i = 0; i <= Motion::kMaxWaypoints; ++i) {
    many[i] = Vec3(i % 2 == 0 ? -0.1 : 0.1, 0.0, 0.75);
  }
  CHECK_STATUS(Status::kOk, m.build(many, Motion::kMaxWaypoints, 4.0, 98.1).status());
  LONGS_EQUAL(Motion::kMaxSegments, m.segment_count());
  const Error cap = m.build(many, Motion::kMaxWaypoints + 1, 4.0, 98.1);
  CHECK_STATUS(Status::kCapacityExceeded, cap.code);
  LONGS_EQUAL(0, m.segment_count());
}

TEST(Trajectory, ValidateRejectsAWaypointOutsideTheWorkspace) {
  const Vec3 w[4] = {{0.0, 0.0, 0.75}, {0.1, 0.0, 0.75}, {0.1, 0.0, 0.95}, {0.0, 0.0, 0.75}};
  Motion m;
  CHECK_STATUS(Status::kOk, m.build(w, 4, 4.0, 98.1).status());
  const Error e = robotenis::validate_motion(m, kin);
  CHECK_STATUS(Status::kOutsideWorkspace, e.code);
  LONGS_EQUAL(2, e.index);
  CHECK_TEXT(contains(message(e), "segment 2") && contains(message(e), "z above the workspace maximum"),
             message(e).c_str());
}

TEST(Trajectory, ValidateRejectsAnUnreachableWaypoint) {
  // A box wide enough to admit the point; waypoint 3 lies beyond arm 2's reach.
  RobotParams wide = params;
  wide.limits.workspace_min_m = {-2.0, -2.0, 0.1};
  wide.limits.workspace_max_m = {2.0, 2.0, 2.0};
  const DeltaKinematics kin_wide(wide);
  // Moving away from arm 2 leaves it alone short: 2 cm past its reach boundary.
  const Vec3 centre(0.0, 0.0, 0.75);
  const Vec3 dir = -reference::radial(params, 1);
  double in = 0.0;
  double out = 3.0;
  for (int n = 0; n < 60; ++n) {
    const double mid = 0.5 * (in + out);
    (reference::arm_roots(params, 1, centre + mid * dir).reachable ? in : out) = mid;
  }
  const Vec3 far = centre + (out + 0.02) * dir;
  for (int i = 0; i < 3; ++i) CHECK(reference::arm_roots(params, i, far).reachable == (i != 1));
  const Vec3 w[4] = {{0.0, 0.0, 0.75}, {0.1, 0.0, 0.75}, far, {0.0, 0.0, 0.75}};
  Motion m;
  CHECK_STATUS(Status::kOk, m.build(w, 4, 4.0, 98.1).status());
  // Checked at the waypoints only (a sample period longer than any segment),
  // so that no interior sample trips first on the way there.
  MotionCheckOptions only_ends;
  only_ends.sample_period_s = 10.0;
  only_ends.min_samples_per_segment = 1;
  const Error e = robotenis::validate_motion(m, kin_wide, only_ends);
  CHECK_STATUS(Status::kUnreachable, e.code);
  LONGS_EQUAL(2, e.index);
  LONGS_EQUAL(2, e.arm);
  CHECK_TEXT(contains(message(e), "segment 2: arm 2"), message(e).c_str());
  // Sampled densely, the way there fails too (near the reach boundary or past it).
  CHECK(robotenis::validate_motion(m, kin_wide).status() != Status::kOk);
  // As the first waypoint, the very first sample fails.
  const Vec3 w2[2] = {far, {0.0, 0.0, 0.75}};
  CHECK_STATUS(Status::kOk, m.build(w2, 2, 4.0, 98.1).status());
  const Error e2 = robotenis::validate_motion(m, kin_wide);
  CHECK_STATUS(Status::kUnreachable, e2.code);
  LONGS_EQUAL(1, e2.index);
  LONGS_EQUAL(2, e2.arm);
}

TEST(Trajectory, ValidateRejectsAnInteriorJointLimitCrossing) {
  // Along y at x = 0.3, z = 0.6 arm 1's angle dips inside the segment
  // (symmetric in y, lowest at y = 0) while arms 2 and 3 stay well above it;
  // a joint limit set between the dip and the end values is crossed only
  // inside the segment.
  const Vec3 a(0.3, -0.3, 0.6);
  const Vec3 b(0.3, 0.3, 0.6);
  auto alpha1 = [&](const Vec3& p) { return reference::arm_roots(params, 0, p).alpha_out_rad; };
  const double ends_max = std::max(alpha1(a), alpha1(b));
  const double ends_min = std::min(alpha1(a), alpha1(b));
  double lo = 1e9;
  double hi = -1e9;
  for (int n = 0; n <= 1000; ++n) {
    const double al = alpha1(a + (b - a) * (n / 1000.0));
    lo = std::min(lo, al);
    hi = std::max(hi, al);
  }
  RobotParams narrow = params;
  const bool above = hi - ends_max > ends_min - lo;
  CHECK_TEXT(std::max(hi - ends_max, ends_min - lo) > 0.02, "the construction needs an interior extreme");
  if (above) {
    narrow.limits.joint_max_rad = 0.5 * (hi + ends_max);
  } else {
    narrow.limits.joint_min_rad = 0.5 * (lo + ends_min);
  }
  const DeltaKinematics kin_narrow(narrow);
  // Both waypoints are valid setpoints on their own...
  CHECK(kin_narrow.inverse_checked(a).ok());
  CHECK(kin_narrow.inverse_checked(b).ok());
  const Vec3 w[3] = {{0.0, 0.0, 0.75}, a, b};
  Motion m;
  CHECK_STATUS(Status::kOk, m.build(w, 3, 4.0, 98.1).status());
  // ... and at the waypoints alone the motion passes ...
  MotionCheckOptions only_ends;
  only_ends.sample_period_s = 10.0;
  only_ends.min_samples_per_segment = 1;
  CHECK_STATUS(Status::kOk, robotenis::validate_motion(m, kin_narrow, only_ends).status());
  // ... but the interior of segment 2 crosses the limit.
  const Error e = robotenis::validate_motion(m, kin_narrow);
  CHECK_STATUS(Status::kJointLimit, e.code);
  LONGS_EQUAL(2, e.index);
  LONGS_EQUAL(1, e.arm);
  CHECK_TEXT(contains(message(e), above ? "above the joint maximum" : "below the joint minimum"), message(e).c_str());
  std::printf("\n  trajectory: interior crossing: arm 1 %s %.4f rad inside, %.4f..%.4f at the ends\n",
              above ? "peaks at" : "dips to", above ? hi : lo, ends_min, ends_max);
}

TEST(Trajectory, ValidateRejectsTooHighJointVelocity) {
  const Vec3 w[2] = {{0.0, 0.0, 0.75}, {-0.2, 0.2, 0.75}};
  Motion m;
  CHECK_STATUS(Status::kOk, m.build(w, 2, 2.0, 39.24).status());
  // Peak joint rate of this motion, from the reference model.
  double peak = 0.0;
  int peak_arm = 0;
  for (int n = 0; n <= 2000; ++n) {
    const CartesianSample c = m.eval(m.duration_s() * n / 2000.0);
    reference::State s;
    CHECK(reference::solve_state(params, c.p_m, c.v_m_s, c.a_m_s2, s));
    for (int i = 0; i < 3; ++i) {
      if (std::fabs(s.alpha_dot_rad_s[i]) > peak) {
        peak = std::fabs(s.alpha_dot_rad_s[i]);
        peak_arm = i;
      }
    }
  }
  CHECK_STATUS(Status::kOk, robotenis::validate_motion(m, kin).status());
  RobotParams slow = params;
  slow.drive.velocity_limit_rad_s = 0.9 * peak;
  const DeltaKinematics kin_slow(slow);
  const Error e = robotenis::validate_motion(m, kin_slow);
  CHECK_STATUS(Status::kJointLimit, e.code);
  LONGS_EQUAL(1, e.index);
  CHECK(e.arm >= 1 && e.arm <= 3);
  CHECK(std::fabs(e.value) > slow.drive.velocity_limit_rad_s);
  CHECK(std::fabs(e.value) <= peak * (1.0 + 1e-9));
  DOUBLES_EQUAL(slow.drive.velocity_limit_rad_s, e.limit, 0.0);
  CHECK_TEXT(contains(message(e), "joint velocity"), message(e).c_str());
  MotionCheckOptions no_rate;
  no_rate.check_joint_velocity = false;
  CHECK_STATUS(Status::kOk, robotenis::validate_motion(m, kin_slow, no_rate).status());
  std::printf("\n  trajectory: seed motion peak joint rate %.3f rad/s (arm %d)\n", peak, peak_arm + 1);
}

TEST(Trajectory, ValidateRejectsBadOptionsAndEmptyMotions) {
  Motion empty;
  CHECK_STATUS(Status::kInvalidArgument, robotenis::validate_motion(empty, kin).status());
  const Vec3 w[2] = {{0.0, 0.0, 0.75}, {0.1, 0.0, 0.75}};
  Motion m;
  CHECK_STATUS(Status::kOk, m.build(w, 2, 4.0, 98.1).status());
  for (double bad : {0.0, -0.001, kNaN}) {
    MotionCheckOptions o;
    o.sample_period_s = bad;
    CHECK_STATUS(Status::kInvalidArgument, robotenis::validate_motion(m, kin, o).status());
  }
}

TEST(Trajectory, TableTennisMotion) {
  Motion m;
  CHECK_STATUS(Status::kOk, m.build(kTableTennis, 21, 4.0, 10.0 * kG).status());
  LONGS_EQUAL(20, m.segment_count());
  CHECK_STATUS(Status::kOk, robotenis::validate_motion(m, kin).status());
  double min_len = 1e9;
  for (int i = 0; i < 20; ++i) min_len = std::min(min_len, m.segment(i).length_m());
  CHECK(min_len > 0.35);
  // Dense sampling of the whole motion (10 us), peak joint rate from the reference.
  double peak_v = 0.0;
  double peak_a = 0.0;
  double peak_rate = 0.0;
  const int samples = static_cast<int>(m.duration_s() / 1e-5);
  for (int n = 0; n <= samples; ++n) {
    const CartesianSample c = m.eval(m.duration_s() * n / samples);
    peak_v = std::max(peak_v, c.v_m_s.norm());
    peak_a = std::max(peak_a, c.a_m_s2.norm());
    if (n % 10 == 0) {
      reference::State s;
      CHECK(reference::solve_state(params, c.p_m, c.v_m_s, c.a_m_s2, s));
      peak_rate = std::max(peak_rate, s.alpha_dot_rad_s.cwiseAbs().maxCoeff());
    }
  }
  std::printf(
      "\n  trajectory: table tennis: %.6f s rest to rest, shortest segment %.4f m, peaks %.4f m/s, "
      "%.3f m/s^2 (%.2f g), joint rate %.2f rad/s\n",
      m.duration_s(), min_len, peak_v, peak_a, peak_a / kG, peak_rate);
  // Every segment is speed-bound: the duration in closed form is (35/16) sum(L) / v_max.
  double length = 0.0;
  for (int i = 0; i < 20; ++i) length += m.segment(i).length_m();
  DOUBLES_EQUAL(35.0 / 16.0 * length / 4.0, m.duration_s(), 1e-12);
  DOUBLES_EQUAL(4.509, m.duration_s(), 0.0005);
  DOUBLES_EQUAL(4.0, peak_v, 1e-6);  // sampled every 10 us
  CHECK(peak_v <= 4.0 * (1.0 + 1e-12));
  CHECK(peak_a <= 10.0 * kG * (1.0 + 1e-12));
  // Every segment is longer than the crossover (about 0.256 m), so the speed
  // limit binds everywhere and the acceleration peaks, below 10 g, on the
  // shortest: 7.5131884 L / T^2 with T = (35/16) L / v_max.
  const double t_min = robotenis::kPeakVelocityFactor * min_len / 4.0;
  DOUBLES_EQUAL(robotenis::peak_acceleration_factor() * min_len / (t_min * t_min), peak_a, 1e-3);
}

// ---- The stop along the path (PathStop) ----

TEST_GROUP(PathStop){};

namespace {

/// Runs a stop of `seg` begun at path time `t0` with the speed of the sample a
/// tick before; returns the samples until at rest.
std::vector<CartesianSample> stop_samples(const Segment& seg, double t0, double decel, double period) {
  PathStop stop(decel, period, 1.5 * period);
  stop.begin(t0, seg.eval(t0 - period).v_m_s.norm());
  std::vector<CartesianSample> out;
  for (int k = 0; k < 100000 && !stop.at_rest(); ++k)
    out.push_back(stop.step([&](double t) { return seg.eval(t); }).now);
  return out;
}

}  // namespace

TEST(PathStop, StopsOnTheLineWithinTheBoundDecelerating) {
  // 0.5 m at 4 m/s: the speed limit binds, the segment peaks at 4 m/s in its
  // middle and slows there at most 7.51 D / T^2 = 50.3 m/s^2 by itself.
  const double period = 1e-3;
  const double decel = 50.0;
  const Vec3 a(-0.25, 0.0, 0.75), b(0.25, 0.0, 0.75);
  const Segment seg = *Segment::make(a, b, 4.0, 98.1);
  const double t0 = 0.5 * seg.duration_s();
  const double v0 = seg.eval(t0 - period).v_m_s.norm();
  const std::vector<CartesianSample> s = stop_samples(seg, t0, decel, period);
  const Vec3 along = (b - a).normalized();
  double off_line = 0.0, worst_decel_excess = 0.0, consistency = 0.0;
  double prev_speed = v0;
  for (std::size_t k = 0; k < s.size(); ++k) {
    off_line = std::max(off_line, ((s[k].p_m - a).cross(along)).norm());
    const double speed = s[k].v_m_s.norm();
    CHECK(speed <= prev_speed);  // never speeds up
    worst_decel_excess = std::max(worst_decel_excess, (prev_speed - speed) / period - decel);
    if (speed > 0.0) CHECK(s[k].v_m_s.dot(along) > 0.0);  // forwards along the path
    if (k + 1 < s.size()) {
      // The position moves by the mean of two ticks' velocities (finite differences).
      const Vec3 mean_v = 0.5 * (s[k].v_m_s + s[k + 1].v_m_s);
      consistency = std::max(consistency, ((s[k + 1].p_m - s[k].p_m) / period - mean_v).norm());
    }
    prev_speed = speed;
  }
  // From the desired position at the switch (the first sample of the stop).
  const double distance = (s.back().p_m - s.front().p_m).norm();
  const double bound = v0 * v0 / (2.0 * decel);
  std::printf(
      "\n  path stop from %.3f m/s at %.0f m/s^2: %.2f mm in %zu ticks (bound %.2f mm), off the line %.2g m, "
      "velocity against position %.2g m/s",
      v0, decel, 1000.0 * distance, s.size(), 1000.0 * bound, off_line, consistency);
  CHECK(off_line < 1e-15);
  DOUBLES_EQUAL(0.0, s.back().v_m_s.norm(), 0.0);
  DOUBLES_EQUAL(0.0, worst_decel_excess, 1e-9);  // the speed falls by D dt a tick, never more here
  std::printf(", %.4f mm under v0^2/(2D)", 1000.0 * (bound - distance));
  CHECK(distance <= bound);
  CHECK(distance > bound - 1.5 * v0 * period);  // and the stop uses it, to within a tick and a half
  CHECK(static_cast<double>(s.size()) <= v0 / (decel * period) + 1.0);
  CHECK(consistency < 5e-4);  // measured 3.2e-4 m/s
}

TEST(PathStop, ASlowerPathIsFlownAsItIs) {
  // Stopped late in a segment, the segment itself slows faster than D: the stop
  // flies it unchanged (rate 1) to its end, and rests there.
  const double period = 1e-3;
  const Vec3 a(0.0, 0.0, 0.75), b(0.0, 0.1, 0.75);
  const Segment seg = *Segment::make(a, b, 1.0, 10.0);
  const double t0 = 0.9 * seg.duration_s();
  const std::vector<CartesianSample> s = stop_samples(seg, t0, 50.0, period);
  for (std::size_t k = 0; k + 1 < s.size(); ++k) {
    const CartesianSample raw = seg.eval(t0 + static_cast<double>(k) * period);
    CHECK((s[k].p_m - raw.p_m).norm() < 1e-15);
    CHECK((s[k].v_m_s - raw.v_m_s).norm() < 1e-15);
  }
  // It comes to rest once the segment is slower than about D dt (5 cm/s): short
  // of its end, but past where the segment was that slow.
  double t = t0;
  while (seg.eval(t).v_m_s.norm() > 50.0 * period) t += period;
  const double short_of_end = (b - s.back().p_m).norm();
  std::printf("\n  a slower path: at rest %.3g mm short of the segment's end (%.3g mm where at D dt)",
              1000.0 * short_of_end, 1000.0 * (b - seg.eval(t).p_m).norm());
  CHECK(short_of_end <= (b - seg.eval(t).p_m).norm());
  CHECK(s.back().v_m_s.isZero());
}

TEST(PathStop, AtRestItStaysThere) {
  const Segment seg = *Segment::make(Vec3(0.0, 0.0, 0.75), Vec3(0.1, 0.0, 0.75), 1.0, 10.0);
  PathStop stop(50.0, 1e-3, 1.5e-3);
  stop.begin(0.0, 0.0);
  const PathStop::Samples s = stop.step([&](double t) { return seg.eval(t); });
  CHECK(stop.at_rest());
  CHECK(s.now.v_m_s.isZero() && s.lead.v_m_s.isZero() && s.now.a_m_s2.isZero());
  CHECK((s.now.p_m - seg.start()).norm() == 0.0);
}
