// Tests of the in-process drives: the DrivePort timing contract (a command
// written at tick k acts from tick k+1), enabling, disabled = free, input
// checks, and feedback = the plant's encoder samples.
#include <Eigen/Core>
#include <array>
#include <cmath>
#include <cstdint>
#include <limits>

#include "host_sim/direct_drives.hpp"
#include "host_sim/plant.hpp"

#include <CppUTest/TestHarness.h>

using robotenis::DriveCommand;
using robotenis::DriveFault;
using robotenis::DriveFeedback;
using robotenis::kNumArms;
using robotenis::RobotParams;
using robotenis::Status;
using robotenis::host_sim::DirectDrives;
using robotenis::host_sim::Plant;
using robotenis::host_sim::Vec3;

namespace {

std::size_t ix(int i) { return static_cast<std::size_t>(i); }

DriveCommand command(double v1, double v2, double v3, bool enable) {
  DriveCommand c;
  c.velocity_rad_s = {v1, v2, v3};
  c.enable = enable;
  return c;
}

bool same_state(const Plant& a, const Plant& b) {
  return a.truth().alpha_rad == b.truth().alpha_rad && a.truth().alpha_dot_rad_s == b.truth().alpha_dot_rad_s &&
         a.truth().p_m == b.truth().p_m && a.truth().v_mps == b.truth().v_mps;
}

// One control tick as the loop runs it: read → (control) → write → advance.
struct Rig {
  Plant plant;
  DirectDrives drives{plant};
  std::uint64_t now_us = 0;

  Rig() { CHECK(plant.reset(Vec3(0.0, 0.05, 0.75)).status() == Status::kOk); }
  DriveFeedback tick(const DriveCommand& cmd) {
    DriveFeedback fb;
    CHECK(drives.read(now_us, fb) == Status::kOk);
    CHECK(drives.write(now_us, cmd) == Status::kOk);
    drives.advance_one_tick();
    now_us += 1000;
    return fb;
  }
};

}  // namespace

TEST_GROUP(DirectDrives){};

TEST(DirectDrives, CommandActsFromTheNextTick) {
  const RobotParams rp;
  Rig a, b;
  const DriveCommand hold = command(-0.25, -0.25, -0.25, true);
  for (int k = 0; k < 5; ++k) {
    a.tick(hold);
    b.tick(hold);
  }
  CHECK(same_state(a.plant, b.plant));
  // Tick k: b writes a very different command. Its integration over tick k
  // still uses the old one, so both plants end tick k identical.
  a.tick(hold);
  b.tick(command(4.0, -3.0, 2.0, true));
  CHECK(same_state(a.plant, b.plant));
  // From tick k+1 on the new command acts.
  a.tick(hold);
  b.tick(command(4.0, -3.0, 2.0, true));
  CHECK_FALSE(same_state(a.plant, b.plant));
  // The torque applied in tick k+1 is K_V (4 − α̇) on arm 1 (not saturated).
  const double kv = rp.drive.velocity_gain_Nms_per_rad;
  DOUBLES_EQUAL(kv * (4.0 - b.plant.truth().alpha_dot_rad_s[0]), b.plant.truth().drive_torque_Nm[0], 1e-9);
}

TEST(DirectDrives, EnabledFromTheTickAfterTheEnableCommand) {
  Rig r;
  const DriveCommand off = command(1.0, 1.0, 1.0, false);
  const DriveCommand on = command(1.0, 1.0, 1.0, true);
  for (int k = 0; k < 3; ++k) {
    const DriveFeedback fb = r.tick(off);
    for (int i = 0; i < kNumArms; ++i) CHECK_FALSE(fb.axis[ix(i)].enabled);
    for (int i = 0; i < kNumArms; ++i) DOUBLES_EQUAL(0.0, r.plant.truth().drive_torque_Nm[ix(i)], 0.0);
  }
  // Tick k: enable is written; the read of tick k still says disabled and
  // tick k's integration has no torque.
  DriveFeedback fb = r.tick(on);
  for (int i = 0; i < kNumArms; ++i) CHECK_FALSE(fb.axis[ix(i)].enabled);
  for (int i = 0; i < kNumArms; ++i) DOUBLES_EQUAL(0.0, r.plant.truth().drive_torque_Nm[ix(i)], 0.0);
  // Tick k+1: reported enabled, and torque flows.
  fb = r.tick(on);
  for (int i = 0; i < kNumArms; ++i) {
    CHECK_TRUE(fb.axis[ix(i)].enabled);
    CHECK(std::fabs(r.plant.truth().drive_torque_Nm[ix(i)]) > 1.0);
  }
  // Disabling is symmetric: one more tick of torque, then none.
  fb = r.tick(off);
  CHECK_TRUE(fb.axis[0].enabled);
  CHECK(std::fabs(r.plant.truth().drive_torque_Nm[0]) > 1.0);
  fb = r.tick(off);
  CHECK_FALSE(fb.axis[0].enabled);
  for (int i = 0; i < kNumArms; ++i) DOUBLES_EQUAL(0.0, r.plant.truth().drive_torque_Nm[ix(i)], 0.0);
}

TEST(DirectDrives, DisabledDrivesLeaveTheArmsFree) {
  Rig r;
  Plant free_plant;
  CHECK(free_plant.reset(Vec3(0.0, 0.05, 0.75)).status() == Status::kOk);
  for (int k = 0; k < 100; ++k) {
    r.tick(command(3.0, -2.0, 5.0, false));
    free_plant.tick();
    for (int i = 0; i < kNumArms; ++i) DOUBLES_EQUAL(0.0, r.plant.truth().drive_torque_Nm[ix(i)], 0.0);
  }
  CHECK(same_state(r.plant, free_plant));
  CHECK(r.plant.truth().p_m.z() > 0.8);  // it fell
}

TEST(DirectDrives, BrakesHoldTheArmsWhileEveryDriveIsDisabled) {
  Rig r;
  r.drives.set_brakes(true);
  const Vec3 start = r.plant.truth().p_m;
  for (int k = 0; k < 100; ++k) r.tick(command(3.0, -2.0, 5.0, false));
  CHECK(r.plant.truth().p_m == start);  // held exactly where it stood
  // Enabled, the drives move the arms again, one tick after the command as always.
  r.tick(command(1.0, 1.0, 1.0, true));
  CHECK(r.plant.truth().p_m == start);
  r.tick(command(1.0, 1.0, 1.0, true));
  CHECK(r.plant.truth().p_m != start);
}

TEST(DirectDrives, FeedbackIsTheEncoderSampleAtTheStartOfTheTick) {
  Rig r;
  const DriveCommand cmd = command(-0.3, -0.2, -0.4, true);
  for (int k = 0; k < 20; ++k) {
    const std::array<double, kNumArms> before = r.plant.measured_joint_rad();
    const std::array<double, kNumArms> truth_before = r.plant.truth().alpha_rad;
    const DriveFeedback fb = r.tick(cmd);
    for (int i = 0; i < kNumArms; ++i) {
      DOUBLES_EQUAL(before[ix(i)], fb.axis[ix(i)].position_rad, 0.0);
      CHECK(std::fabs(fb.axis[ix(i)].position_rad - truth_before[ix(i)]) <=
            0.5 * r.plant.encoder_step_rad() * (1.0 + 1e-9));
      CHECK_TRUE(fb.axis[ix(i)].fresh);
      CHECK(fb.axis[ix(i)].fault == DriveFault::kNone);
    }
  }
  LONGS_EQUAL(20, r.drives.stats().reads);
  LONGS_EQUAL(20, r.drives.stats().writes);
  LONGS_EQUAL(20, r.drives.stats().ticks);
}

TEST(DirectDrives, NonFiniteVelocityIsRejectedAndNothingApplied) {
  Rig a, b;
  const DriveCommand hold = command(-0.25, -0.25, -0.25, true);
  a.tick(hold);
  b.tick(hold);
  // b: a bad command at this tick is refused; the held command stays in force.
  DriveFeedback fb;
  CHECK(b.drives.read(b.now_us, fb) == Status::kOk);
  CHECK(b.drives.write(b.now_us, command(0.0, std::nan(""), 0.0, true)) == Status::kInvalidArgument);
  CHECK(b.drives.write(b.now_us, command(std::numeric_limits<double>::infinity(), 0.0, 0.0, true)) ==
        Status::kInvalidArgument);
  b.drives.advance_one_tick();
  b.now_us += 1000;
  a.tick(hold);
  for (int k = 0; k < 5; ++k) {
    a.tick(hold);
    DriveFeedback f2;
    CHECK(b.drives.read(b.now_us, f2) == Status::kOk);
    b.drives.advance_one_tick();  // no new write: the last good command holds
    b.now_us += 1000;
  }
  CHECK(same_state(a.plant, b.plant));
  LONGS_EQUAL(2, b.drives.stats().rejected_writes);
  for (int i = 0; i < kNumArms; ++i) CHECK(std::isfinite(b.plant.truth().alpha_rad[ix(i)]));
}
