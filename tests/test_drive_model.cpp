// DriveIntegral and GearCompliance (firmware/control/drive_model.hpp) on
// scripted ticks whose answers follow from their definitions by hand: the
// drive's integral is T x (the references it applied) less the way the shaft
// turned, carried on by the lead; the wind-up is τ/k and its rate the change
// over a tick.
#include <array>

#include "control/drive_model.hpp"

#include <CppUTest/TestHarness.h>

using namespace robotenis;

namespace {
constexpr double kT = 1e-3;
constexpr std::array<bool, kNumArms> kOn{true, true, true};
constexpr std::array<bool, kNumArms> kOff{false, false, false};
}  // namespace

TEST_GROUP(DriveModel){};

TEST(DriveModel, AnIntegralGainOfZeroDoesNothing) {
  DriveIntegral d(0.0, kT, 1.5);
  CHECK(!d.active());
  for (int k = 0; k < 10; ++k) {
    d.update(kOn, Vec3(0.1 * k, 0.0, 0.0), Vec3(100.0, 0.0, 0.0));
    d.sent(Vec3(3.0, 3.0, 3.0));
  }
  CHECK(d.torque_Nm() == Vec3::Zero());
}

TEST(DriveModel, TheIntegralIsTheAppliedReferencesLessTheShaftsTurn) {
  const double ki = 600.0, lead = 1.5;
  DriveIntegral d(ki, kT, lead);
  CHECK(d.active());
  // Off, then up at tick 1 from angles a0. Arm 1 held still against a reference of 2 rad/s
  // (a stalled arm: every applied reference is error); arm 2 follows its 1 rad/s exactly, a
  // tick behind its reference (the transport delay); arm 3 is never sent anything.
  const Vec3 a0(0.2, -0.1, 0.4);
  d.update(kOff, a0, Vec3::Zero());
  d.sent(Vec3::Zero());
  for (int k = 1; k <= 6; ++k) {
    // Arm 2 has turned by the references applied so far: sent from tick 1, each acting a tick later.
    const int applied = k >= 3 ? k - 2 : 0;
    const Vec3 alpha(a0(0), a0(1) + kT * 1.0 * applied, a0(2));
    const Vec3 rate(0.0, k >= 3 ? 1.0 : 0.0, 0.0);
    d.update(kOn, alpha, rate);
    // Arm 1: T x 2 x (applied) plus the lead at the last tick's error (2 − 0 once a reference was sent).
    const double last1 = k >= 2 ? 2.0 : 0.0;
    DOUBLES_EQUAL(ki * (kT * 2.0 * applied + lead * kT * last1), d.torque_Nm()(0), 1e-12);
    // Arm 2: nothing left but the lead's error, (1 − the rate) once it moves.
    const double last2 = k >= 2 ? 1.0 : 0.0;
    DOUBLES_EQUAL(ki * lead * kT * (last2 - rate(1)), d.torque_Nm()(1), 1e-12);
    DOUBLES_EQUAL(0.0, d.torque_Nm()(2), 0.0);
    d.sent(Vec3(2.0, 1.0, 0.0));
  }
  // Disabled: the drive drops its integral; up again, it starts from the angle it is at.
  d.update(kOff, Vec3(1.0, 1.0, 1.0), Vec3::Zero());
  CHECK(d.torque_Nm() == Vec3::Zero());
  d.sent(Vec3(2.0, 2.0, 2.0));  // not applied: the drives are off
  d.update(kOn, Vec3(1.0, 1.0, 1.0), Vec3::Zero());
  CHECK(d.torque_Nm() == Vec3::Zero());
  // One axis off alone: only its integral goes.
  d.sent(Vec3(1.0, 1.0, 1.0));
  d.sent(Vec3(1.0, 1.0, 1.0));
  d.update({true, false, true}, Vec3(1.0, 1.0, 1.0), Vec3::Zero());
  DOUBLES_EQUAL(ki * (kT * 1.0 + lead * kT * 1.0), d.torque_Nm()(0), 1e-12);
  DOUBLES_EQUAL(0.0, d.torque_Nm()(1), 0.0);
}

TEST(DriveModel, TheWindUpIsTheTorqueOverTheStiffness) {
  GearCompliance rigid(0.0, kT);
  CHECK(!rigid.active());
  rigid.update(true, Vec3(100.0, 0.0, 0.0));
  CHECK(rigid.windup_rad() == Vec3::Zero());

  const double k = 1.0e5;
  GearCompliance g(k, kT);
  CHECK(g.active());
  g.update(true, Vec3(50.0, -20.0, 0.0));
  DOUBLES_EQUAL(50.0 / k, g.windup_rad()(0), 1e-18);
  DOUBLES_EQUAL(-20.0 / k, g.windup_rad()(1), 1e-18);
  CHECK(g.windup_rate_rad_s() == Vec3::Zero());  // no last tick to take a rate from
  g.update(true, Vec3(60.0, -20.0, 5.0));
  DOUBLES_EQUAL(10.0 / k / kT, g.windup_rate_rad_s()(0), 1e-12);
  DOUBLES_EQUAL(0.0, g.windup_rate_rad_s()(1), 1e-12);
  DOUBLES_EQUAL(5.0 / k / kT, g.windup_rate_rad_s()(2), 1e-12);
  // Out of closed loop: nothing, and the rate starts again from 0.
  g.update(false, Vec3(60.0, -20.0, 5.0));
  CHECK(g.windup_rad() == Vec3::Zero());
  g.update(true, Vec3(80.0, 0.0, 0.0));
  CHECK(g.windup_rate_rad_s() == Vec3::Zero());
  DOUBLES_EQUAL(80.0 / k, g.windup_rad()(0), 1e-18);
}
