// The loop-stability unit checked against what it claims, each from another
// derivation: the Schur-Cohn test against polynomials built from known
// roots; the characteristic polynomial against a time-domain simulation of
// the loop (a fine RK4 of the continuous drive and inertia, the tick's delay,
// the rate estimator), on both sides of the predicted boundary; the mass
// matrix against the robot's kinetic energy from the reference model's
// geometry (tests/support/reference_dynamics); and the gains the controller
// refuses, with the error naming the gain and its bound.
#include <cmath>
#include <cstdio>
#include <string>

#include <Eigen/Core>

#include "control/loop_stability.hpp"
#include "controller/controller.hpp"
#include "support/reference_dynamics.hpp"

#include <CppUTest/TestHarness.h>

using namespace robotenis;

namespace {

std::string message(const Error& e) {
  char buf[512];
  return std::string(format_error(e, "gain", buf, sizeof buf));
}

// Coefficients (leading first) of prod (z - r_i) for four real roots.
std::array<double, 5> from_roots(double r1, double r2, double r3, double r4) {
  std::array<double, 5> c{1.0, 0.0, 0.0, 0.0, 0.0};
  int n = 0;
  for (double r : {r1, r2, r3, r4}) {
    for (int i = n + 1; i > 0; --i) c[static_cast<std::size_t>(i)] -= r * c[static_cast<std::size_t>(i - 1)];
    ++n;
  }
  return c;
}

// The loop in the time domain: J w' = K_V (u - w) integrated by RK4 (100
// steps a tick), u computed at tick k from the sample at k and applied from
// tick k+1, the rate the mean over the last tick. Returns the largest |alpha|
// over the last 500 of 4000 ticks after an initial offset of 1e-3 rad.
double simulate_loop(double inertia, double kp, double kd, double kv, double period) {
  double alpha = 1e-3, w = 0.0, u_applied = 0.0, prev = alpha, peak = 0.0;
  constexpr int kSteps = 100;
  const double h = period / kSteps;
  for (int k = 0; k < 4000; ++k) {
    const double rate = (alpha - prev) / period;
    const double u = -kp * alpha - kd * rate;
    prev = alpha;
    for (int s = 0; s < kSteps; ++s) {
      const auto f = [&](double wv) { return kv * (u_applied - wv) / inertia; };
      const double k1 = f(w), k2 = f(w + 0.5 * h * k1), k3 = f(w + 0.5 * h * k2), k4 = f(w + h * k3);
      const double l1 = w, l2 = w + 0.5 * h * k1, l3 = w + 0.5 * h * k2, l4 = w + h * k3;
      alpha += h / 6.0 * (l1 + 2.0 * l2 + 2.0 * l3 + l4);
      w += h / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4);
    }
    u_applied = u;
    if (k >= 3500) peak = std::fmax(peak, std::fabs(alpha));
  }
  return peak;
}

// The two-mass loop in the time domain: the rotor J_r driven by K_V (u - w_r) and joined to the
// arm J_a by k and c, integrated by RK4 (200 steps a tick), the law on the rotor's angle as in
// simulate_loop. Returns the largest |theta_r| over the last 500 of 4000 ticks after an offset of
// 1e-3 rad on both bodies.
double simulate_two_mass(const GearAxis& g, double inertia, double kp, double kd, double kv, double period) {
  using State = Eigen::Vector4d;  // theta_r, w_r, alpha, w_a
  const double jr = g.rotor_inertia_kgm2, ja = inertia - jr, k = g.stiffness_Nm_per_rad, c = g.damping_Nms_per_rad;
  State x(1e-3, 0.0, 1e-3, 0.0);
  double u_applied = 0.0, prev = x[0], peak = 0.0;
  constexpr int kSteps = 200;
  const double h = period / kSteps;
  for (int tick = 0; tick < 4000; ++tick) {
    const double u = -kp * x[0] - kd * (x[0] - prev) / period;
    prev = x[0];
    const auto f = [&](const State& s) {
      const double spring = k * (s[0] - s[2]) + c * (s[1] - s[3]);
      return State(s[1], (kv * (u_applied - s[1]) - spring) / jr, s[3], spring / ja);
    };
    for (int i = 0; i < kSteps; ++i) {
      const State k1 = f(x), k2 = f(x + 0.5 * h * k1), k3 = f(x + 0.5 * h * k2), k4 = f(x + h * k3);
      x += h / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4);
    }
    u_applied = u;
    if (tick >= 3500) peak = std::fmax(peak, std::fabs(x[0]));
  }
  return peak;
}

// The largest Kd (Kp fixed) that `stable` accepts, by bisection from a stable lo and an unstable hi.
template <typename Stable>
double kd_bound(const Stable& stable, double lo, double hi) {
  for (int i = 0; i < 50; ++i) {
    const double mid = 0.5 * (lo + hi);
    (stable(mid) ? lo : hi) = mid;
  }
  return lo;
}

// The reference robot's axis with the realistic preset's gear (docs/realistic-plant.md).
constexpr double kGearStiffness = 1.0e5;
constexpr double kRotorInertia = 0.02;
constexpr double kGearDamping = 3.65;  // ~5 % of critical for the rotor against the arm's 0.04

}  // namespace

TEST_GROUP(LoopStability){};

TEST(LoopStability, TheTwoMassLoopBecomesTheRigidOneAsTheGearStiffens) {
  // A very stiff, well damped gear: the rotor's mode is far above the loop, and the Kd bound is the
  // rigid loop's (a different polynomial of a different model: degree 6 from a matrix exponential
  // against the closed form of degree 4).
  const double kv = 30.0, period = 1e-3, inertia = 0.4;
  const GearAxis stiff{kRotorInertia, 1.0e9, 2.0 * std::sqrt(1.0e9 * kRotorInertia)};
  const double rigid = kd_bound([&](double kd) { return loop_stable(inertia, 400.0, kd, kv, period, 1.0); }, 0.0, 50.0);
  const double two_mass =
      kd_bound([&](double kd) { return two_mass_loop_stable(stiff, inertia, 400.0, kd, kv, period, 1.0); }, 0.0, 50.0);
  std::printf("\n  Kd bound at Kp 400, J %.1f: rigid %.4f, two-mass with k 1e9 %.4f", inertia, rigid, two_mass);
  DOUBLES_EQUAL(rigid, two_mass, 0.01 * rigid);
}

TEST(LoopStability, TheTwoMassBoundIsWhereTheSimulatedAxisStartsToRing) {
  // The realistic preset's gear, with and without its damping, at the heaviest and a light joint
  // inertia of the robust range: 3 % under the bound the axis settles, 3 % over it rings.
  const double kv = 30.0, period = 1e-3;
  for (const double c : {0.0, kGearDamping}) {
    for (const double inertia : {0.4, 2.3}) {
      const GearAxis gear{kRotorInertia, kGearStiffness, c};
      const double bound = kd_bound(
          [&](double kd) { return two_mass_loop_stable(gear, inertia, 400.0, kd, kv, period, 1.0); }, 0.0, 20.0);
      std::printf("\n  gear k 1e5, rotor 0.02, c %.2f, J %.1f: Kd <= %.3f", c, inertia, bound);
      CHECK(bound > 0.5 && bound < 2.0);  // the rigid loop's bound is 11.3 at J 0.4: the gear's mode sets it
      CHECK(simulate_two_mass(gear, inertia, 400.0, 0.97 * bound, kv, period) < 1e-3);
      CHECK(simulate_two_mass(gear, inertia, 400.0, 1.03 * bound, kv, period) > 1e-3);
    }
  }
}

TEST(LoopStability, AnElasticGearInTheRobotFileRefusesTheDefaultKdByName) {
  RobotParams p;
  p.drive.gear_stiffness_Nm_per_rad = kGearStiffness;
  // Without the rotor's inertia the check takes the gear as rigid, as before.
  CHECK(make_loop_stability(p)->check(ControlGains{}).ok());
  p.drive.rotor_inertia_kgm2 = kRotorInertia;
  p.drive.gear_damping_Nms_per_rad = kGearDamping;
  const Result<LoopStability> ls = make_loop_stability(p);
  CHECK(ls.ok());
  CHECK(ls->gear().elastic());
  const Result<void> r = ls->check(ControlGains{});
  CHECK(r.status() == Status::kInvalidArgument);
  const std::string text = message(r.error());
  CHECK_TEXT(text.find("Kd above its bound for a stable loop") != std::string::npos, text.c_str());
  CHECK_TEXT(text.find("through the gear (k 100000 N m/rad, rotor 0.02 kg m^2)") != std::string::npos, text.c_str());
  std::printf("\n  %s", text.c_str());
  // Measured 1.086 (0.979 without the damping): K_d 1 passes, the default 2 does not.
  DOUBLES_EQUAL(1.086, r.error().limit, 0.005);
  ControlGains one;
  one.kd = 1.0;
  CHECK(ls->check(one).ok());
  p.drive.gear_damping_Nms_per_rad = 0.0;
  const Result<void> undamped = make_loop_stability(p)->check(one);
  CHECK(undamped.status() == Status::kInvalidArgument);
  DOUBLES_EQUAL(0.979, undamped.error().limit, 0.005);
}

TEST(LoopStability, SchurCohnAgreesWithKnownRoots) {
  CHECK(schur_stable(from_roots(0.5, -0.9, 0.99, 0.2), 4));
  CHECK(schur_stable(from_roots(-0.999, 0.0, 0.3, -0.3), 4));
  CHECK_FALSE(schur_stable(from_roots(0.5, -0.9, 1.01, 0.2), 4));
  CHECK_FALSE(schur_stable(from_roots(0.5, -1.2, 0.1, 0.2), 4));
  CHECK_FALSE(schur_stable(from_roots(1.0, 0.5, 0.1, 0.2), 4));  // on the circle: not strictly inside
  // A complex pair 0.95 e^{+-i 1.2}: z^2 - 2 (0.95 cos 1.2) z + 0.9025, times (z - 0.1)(z + 0.4).
  const double b = -2.0 * 0.95 * std::cos(1.2);
  const double c = 0.9025;
  // (z^2 + b z + c)(z^2 + 0.3 z - 0.04)
  const std::array<double, 5> pair{1.0, b + 0.3, c + 0.3 * b - 0.04, 0.3 * c - 0.04 * b, -0.04 * c};
  CHECK(schur_stable(pair, 4));
  const double b2 = -2.0 * 1.05 * std::cos(1.2);
  const double c2 = 1.1025;
  const std::array<double, 5> out{1.0, b2 + 0.3, c2 + 0.3 * b2 - 0.04, 0.3 * c2 - 0.04 * b2, -0.04 * c2};
  CHECK_FALSE(schur_stable(out, 4));
}

// On both sides of the predicted boundary, 3 % away, the time-domain loop
// decays (below the 1e-3 rad start) or grows (above it), at the two ends of
// the robot's inertia range and for each gain.
TEST(LoopStability, PolynomialAgreesWithTheLoopInTheTimeDomain) {
  const double kv = 30.0;
  const double period = 1e-3;
  for (double inertia : {0.14, 0.4, 2.3}) {
    const LoopStability one(JointInertiaRange{inertia, inertia}, LoopRobustness{1.0, 1.0, 1.0}, kv, period);
    const double kp2 = one.max_kp_per_s(2.0);
    const double kp0 = one.max_kp_per_s(0.0);
    const double kd = one.max_kd(400.0);
    std::printf("\n  J %.2f kg m^2: Kp(Kd=2) <= %.0f, Kp(Kd=0) <= %.0f, Kd(Kp=400) <= %.2f", inertia, kp2, kp0, kd);
    CHECK(simulate_loop(inertia, 0.97 * kp2, 2.0, kv, period) < 1e-3);
    CHECK(simulate_loop(inertia, 1.03 * kp2, 2.0, kv, period) > 1e-3);
    CHECK(simulate_loop(inertia, 0.97 * kp0, 0.0, kv, period) < 1e-3);
    CHECK(simulate_loop(inertia, 1.03 * kp0, 0.0, kv, period) > 1e-3);
    if (kd > 0.0) {
      CHECK(simulate_loop(inertia, 400.0, 0.97 * kd, kv, period) < 1e-3);
      CHECK(simulate_loop(inertia, 400.0, 1.03 * kd, kv, period) > 1e-3);
    }
  }
}

// M from the kinetic energy: T(u) = 1/2 I_t |u|^2 + sum_i m_b/6 (|v_B|^2 +
// v_B.v_C + |v_C|^2) + 1/2 m_c |v_C|^2 for the joint rates u, v_B = e_i u_i,
// v_C = J u (the uniform rod's energy integrated in closed form); M by
// polarisation. Agreement to 1e-9 relative.
TEST(LoopStability, MassMatrixIsTheKineticEnergy) {
  const RobotParams p;
  const Vec3 poses[] = {Vec3(0.0, 0.0, 0.75), Vec3(0.25, -0.2, 0.62), Vec3(-0.3, 0.3, 0.9)};
  for (const Vec3& pose : poses) {
    reference::State s;
    CHECK(reference::solve_state(p, pose, Vec3::Zero(), Vec3::Zero(), s));
    const Mat3 jac = reference::jacobian(s);
    const auto energy = [&](const Vec3& u) {
      const Vec3 vc = jac * u;
      double t = 0.5 * p.inertia.arm_motor_inertia_kgm2 * u.squaredNorm() +
                 0.5 * p.inertia.platform_mass_kg * vc.squaredNorm();
      for (int i = 0; i < 3; ++i) {
        const Vec3 vb = reference::elbow_tangent(p, i, s.alpha_rad[i]) * u[i];
        t += p.inertia.forearm_mass_kg / 6.0 * (vb.squaredNorm() + vb.dot(vc) + vc.squaredNorm());
      }
      return t;
    };
    const Result<Mat3> m = joint_mass_matrix(p, pose);
    CHECK(m.ok());
    for (int j = 0; j < 3; ++j) {
      for (int k = 0; k < 3; ++k) {
        const double ref = energy(Vec3::Unit(j) + Vec3::Unit(k)) - energy(Vec3::Unit(j)) - energy(Vec3::Unit(k));
        const double mjk = j == k ? 2.0 * energy(Vec3::Unit(j)) : ref;
        DOUBLES_EQUAL(mjk, (*m)(j, k), 1e-9 * (*m).norm());
      }
    }
  }
}

TEST(LoopStability, InertiaRangeOfTheReferenceRobot) {
  const Result<JointInertiaRange> r = joint_inertia_range(RobotParams{});
  CHECK(r.ok());
  std::printf("\n  joint inertia over the workspace box: %.3f .. %.3f kg m^2", r->min_kgm2, r->max_kgm2);
  // Bounded below by the arm's own inertia about its axis (I_t + m_b L_a^2 / 3 = 0.130 kg m^2).
  CHECK(r->min_kgm2 > 0.060 + 1.315 * 0.16 / 3.0);
  // The centre's eigenvalues lie inside the range.
  const Result<Mat3> m = joint_mass_matrix(RobotParams{}, Vec3(0.0, 0.0, 0.75));
  CHECK(m.ok());
  CHECK(m->diagonal().minCoeff() >= r->min_kgm2 && m->diagonal().maxCoeff() <= r->max_kgm2);
}

TEST(LoopStability, DefaultGainsAcceptedUnstableOnesRefusedByName) {
  const Result<LoopStability> ls = make_loop_stability(RobotParams{});
  CHECK(ls.ok());
  CHECK(ls->check(ControlGains{}).ok());
  // The gains that ran away in the probe: Kp 1000 /s without damping.
  ControlGains fast;
  fast.kp_per_s = 1000.0;
  fast.kd = 0.0;
  const Result<void> r = ls->check(fast);
  CHECK(r.status() == Status::kInvalidArgument);
  const std::string text = message(r.error());
  CHECK_TEXT(text.find("Kp above its bound for a stable loop") != std::string::npos, text.c_str());
  CHECK_TEXT(text.find("Kd = 0") != std::string::npos, text.c_str());
  CHECK_TEXT(text.find("inertia") != std::string::npos, text.c_str());
  // The bound in the error is the largest accepted Kp: just under it passes, just over it not.
  const double bound = r.error().limit;
  CHECK(ls->accepts(0.99 * bound, 0.0));
  CHECK_FALSE(ls->accepts(1.01 * bound, 0.0));
  ControlGains damped;
  damped.kd = 12.0;
  const Result<void> rd = ls->check(damped);
  CHECK(rd.status() == Status::kInvalidArgument);
  CHECK_TEXT(message(rd.error()).find("Kd above its bound for a stable loop") != std::string::npos,
             message(rd.error()).c_str());
  CHECK(ls->accepts(400.0, 0.99 * rd.error().limit));
}

TEST(LoopStability, BoundsFollowThePeriodAndTheDrives) {
  RobotParams slow;
  slow.control_period_s = 0.002;
  RobotParams stiff;
  stiff.drive.velocity_gain_Nms_per_rad = 60.0;
  const double kp_1ms = make_loop_stability(RobotParams{})->max_kp_per_s(0.0);
  const double kp_2ms = make_loop_stability(slow)->max_kp_per_s(0.0);
  const double kp_stiff = make_loop_stability(stiff)->max_kp_per_s(0.0);
  std::printf("\n  Kp bound (Kd = 0): 1 ms %.0f /s, 2 ms %.0f /s, K_V 60: %.0f /s", kp_1ms, kp_2ms, kp_stiff);
  // Twice the delay, about half the gain (a delay-limited integrator loop: Kp T ~ const).
  DOUBLES_EQUAL(0.5, kp_2ms / kp_1ms, 0.1);
  CHECK(kp_stiff > kp_1ms);
}

TEST(LoopStability, ControllerRefusesUnstableGainsAtConfigure) {
  class NullPort : public DrivePort {
    Status DoRead(std::uint64_t, DriveFeedback&) override { return Status::kOk; }
    Status DoWrite(std::uint64_t, const DriveCommand&) override { return Status::kOk; }
  } port;
  Controller c;
  ControllerConfig cfg;
  CHECK(c.configure(RobotParams{}, cfg, port).ok());
  cfg.gains.kp_per_s = 1000.0;
  cfg.gains.kd = 0.0;
  const Result<void> r = c.configure(RobotParams{}, cfg, port);
  CHECK(r.status() == Status::kInvalidArgument);
  CHECK_TEXT(message(r.error()).find("Kp") != std::string::npos, message(r.error()).c_str());
}
