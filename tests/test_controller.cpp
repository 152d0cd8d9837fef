// The controller's state machine and supervision against a scripted drive
// port: start-up, the controlled stop and each reason for it.
#include <array>
#include <cstdio>
#include <cmath>
#include <cstdint>
#include <vector>

#include "controller/controller.hpp"
#include "scheduler/clock.hpp"
#include "scheduler/scheduler.hpp"

#include <CppUTest/TestHarness.h>

using namespace robotenis;

namespace {

/// Ideal velocity-servo drives: the position integrates the command of the
/// previous tick exactly; enabling takes `enable_delay` ticks. Faults and
/// missing feedback can be scripted.
class ScriptedDrives final : public DrivePort {
 public:
  explicit ScriptedDrives(const Vec3& alpha0) : alpha_(alpha0) {}
  Vec3 alpha_;
  std::array<double, 3> due_{};
  bool enable_cmd_ = false;
  int enabled_for_ = 0;
  int enable_delay = 3;
  bool ever_enabled = false;
  bool drop_feedback_axis2 = false;
  DriveFault fault_axis3 = DriveFault::kNone;
  std::vector<DriveCommand> written;

  void advance(double period) {
    for (int i = 0; i < 3; ++i) alpha_[i] += enabled() ? due_[static_cast<std::size_t>(i)] * period : 0.0;
  }
  bool enabled() const { return enable_cmd_ && enabled_for_ >= enable_delay; }

 private:
  Status DoRead(std::uint64_t, DriveFeedback& out) override {
    for (int i = 0; i < 3; ++i) {
      AxisFeedback& a = out.axis[static_cast<std::size_t>(i)];
      a.position_rad = alpha_[i];
      a.fresh = !(drop_feedback_axis2 && i == 1);
      a.enabled = enabled();
      a.fault = i == 2 ? fault_axis3 : DriveFault::kNone;
    }
    return Status::kOk;
  }
  Status DoWrite(std::uint64_t, const DriveCommand& cmd) override {
    written.push_back(cmd);
    enable_cmd_ = cmd.enable;
    enabled_for_ = cmd.enable ? enabled_for_ + 1 : 0;
    ever_enabled = ever_enabled || cmd.enable;
    due_ = cmd.velocity_rad_s;
    return Status::kOk;
  }
};

struct Rig {
  RobotParams params;
  DeltaKinematics kin{params};
  Motion motion;
  ScriptedDrives drives;
  Controller ctl;
  SimulatedClock clock;
  Scheduler sched{clock};

  /// Ideal integrating drives need no torque feed-forward and have no velocity
  /// loop to damp: the rig uses PD with the desired velocity (pd-vel) and Kd = 0
  /// (with a one-tick delay, Kd > 1 would make such drives diverge).
  static ControllerConfig pd_config() {
    ControllerConfig c;
    c.gains.form = ControlForm::kPdVel;
    c.gains.kd = 0.0;
    return c;
  }

  explicit Rig(const Vec3& start = Vec3(0.0, 0.0, 0.75), ControllerConfig cfg = pd_config())
      : drives(*DeltaKinematics(RobotParams{}).inverse(start)) {
    const Vec3 w[3] = {{0.0, 0.0, 0.75}, {0.1, 0.05, 0.8}, {-0.1, 0.0, 0.7}};
    CHECK(motion.build(w, 3, 2.0, 40.0).status() == Status::kOk);
    CHECK(ctl.configure(params, cfg, drives).status() == Status::kOk);
    CHECK(ctl.add_tasks(sched) == Status::kOk);
    CHECK(sched.start() == Status::kOk);
  }
  void tick(int n = 1) {
    for (int k = 0; k < n; ++k) {
      clock.advance_ns(1000000);
      (void)sched.tick();
      drives.advance(params.control_period_s);
    }
  }
  void run_until_state(ControllerState s, int max_ticks) {
    for (int k = 0; k < max_ticks && ctl.state() != s; ++k) tick();
  }
};

}  // namespace

TEST_GROUP(Controller){};

TEST(Controller, FliesAMotionToTheEndWithIdealDrives) {
  Rig rig;
  CHECK(rig.ctl.load_motion(rig.motion).status() == Status::kOk);
  CHECK(rig.ctl.start() == Status::kOk);
  rig.tick();
  CHECK(rig.ctl.state() == ControllerState::kEnabling);
  rig.run_until_state(ControllerState::kRunning, 200);
  CHECK(rig.ctl.state() == ControllerState::kRunning);
  double max_err = 0.0;
  for (int k = 0; k < 3000 && rig.ctl.state() == ControllerState::kRunning; ++k) {
    rig.tick();
    const ControllerTelemetry& t = rig.ctl.telemetry();
    if (t.segment > 0) max_err = std::max(max_err, (t.alpha_d_rad - t.alpha_rad).cwiseAbs().maxCoeff());
  }
  CHECK(rig.ctl.state() == ControllerState::kDone);
  CHECK(rig.ctl.finished());
  // Ideal integrating drives: what is left is the feed-forward lead against a one-tick delay.
  std::printf("\n  controller on ideal drives: max joint error %.3g rad\n", max_err);
  CHECK(max_err < 5e-4);  // measured 2.9e-4 rad, about 0.1 mm at the tool
  // Done: holding the last point.
  const Vec3 end = *rig.kin.inverse(rig.motion.segment(1).end());
  rig.tick(50);
  CHECK((rig.drives.alpha_ - end).cwiseAbs().maxCoeff() < 1e-4);
}

TEST(Controller, RejectedMotionNeverEnablesTheDrives) {
  Rig rig;
  static Motion bad;
  const Vec3 w[2] = {{0.0, 0.0, 0.75}, {0.0, 0.0, 0.95}};
  CHECK(bad.build(w, 2, 2.0, 40.0).status() == Status::kOk);
  const Error e = rig.ctl.load_motion(bad);
  CHECK(e.code == Status::kOutsideWorkspace);
  LONGS_EQUAL(1, e.index);
  CHECK(rig.ctl.start() == Status::kNotReady);
  rig.tick(100);
  CHECK(!rig.drives.ever_enabled);
  CHECK(rig.ctl.state() == ControllerState::kIdle);
}

TEST(Controller, RobotAwayFromTheMotionStartDoesNotStart) {
  Rig rig(Vec3(0.05, 0.0, 0.75));
  CHECK(rig.ctl.load_motion(rig.motion).status() == Status::kOk);
  CHECK(rig.ctl.start() == Status::kOk);
  rig.run_until_state(ControllerState::kStopped, 300);
  CHECK(rig.ctl.state() == ControllerState::kStopped);
  CHECK(rig.ctl.telemetry().stop_reason == StopReason::kStartMismatch);
  CHECK(!rig.drives.written.back().enable);
}

TEST(Controller, AFaultedDriveIsNeverEnabled) {
  Rig rig;
  rig.drives.fault_axis3 = DriveFault::kConfiguration;
  CHECK(rig.ctl.load_motion(rig.motion).status() == Status::kOk);
  CHECK(rig.ctl.start() == Status::kOk);
  rig.tick(50);
  CHECK(rig.ctl.state() == ControllerState::kStopped);
  CHECK(rig.ctl.telemetry().stop_reason == StopReason::kConfiguration);
  LONGS_EQUAL(3, rig.ctl.telemetry().stop_arm);
  CHECK(!rig.drives.ever_enabled);
}

TEST(Controller, NoFeedbackAfterStartAbandonsTheStart) {
  Rig rig;
  rig.drives.drop_feedback_axis2 = true;  // axis 2 never reports
  CHECK(rig.ctl.load_motion(rig.motion).status() == Status::kOk);
  CHECK(rig.ctl.start() == Status::kOk);
  rig.tick(static_cast<int>(ControllerConfig{}.start_timeout_s / rig.params.control_period_s) - 5);
  CHECK(rig.ctl.state() == ControllerState::kIdle);  // still waiting, within the timeout
  rig.tick(10);
  CHECK(rig.ctl.state() == ControllerState::kStopped);
  CHECK(rig.ctl.telemetry().stop_reason == StopReason::kFeedbackLost);
  CHECK(!rig.drives.ever_enabled);
}

TEST(Controller, EnablingHoldsWhereTheRobotStandsThenApproachesTheStart) {
  // The robot stands 4 mm from the motion's start (say, sagged while the drives came up).
  Rig rig(Vec3(0.0, 0.0, 0.754));
  CHECK(rig.ctl.load_motion(rig.motion).status() == Status::kOk);
  CHECK(rig.ctl.start() == Status::kOk);
  const Vec3 from = rig.drives.alpha_;
  const Vec3 to = *rig.kin.inverse(Vec3(0.0, 0.0, 0.75));
  double max_ref = 0.0;
  for (int k = 0; k < 400 && rig.ctl.state() != ControllerState::kRunning; ++k) {
    rig.tick();
    const ControllerTelemetry& t = rig.ctl.telemetry();
    max_ref = std::max(max_ref, t.velocity_ref_rad_s.cwiseAbs().maxCoeff());
    // The held pose moves from where the robot stood towards the start, never beyond.
    for (int i = 0; i < 3; ++i) CHECK((t.alpha_d_rad[i] - from[i]) * (to[i] - from[i]) >= -1e-12);
  }
  CHECK(rig.ctl.state() == ControllerState::kRunning);
  // No jolt: the references stay near the approach rate (plus the static torque term of the PD drive).
  const double static_term = rig.ctl.telemetry().tau_d_Nm.cwiseAbs().maxCoeff() / 30.0;
  CHECK(max_ref < ControllerConfig{}.approach_rate_rad_s + static_term + 0.05);
  CHECK((rig.drives.alpha_ - to).cwiseAbs().maxCoeff() < 1e-3);
}

TEST(Controller, AFaultWhileTheDrivesComeUpStopsWithoutEnablingTheOthers) {
  Rig rig;
  rig.drives.enable_delay = 20;  // the drives take 20 ticks to come up
  CHECK(rig.ctl.load_motion(rig.motion).status() == Status::kOk);
  CHECK(rig.ctl.start() == Status::kOk);
  rig.tick(5);
  CHECK(rig.ctl.state() == ControllerState::kEnabling);
  rig.drives.fault_axis3 = DriveFault::kDriveFault;
  rig.tick(1);
  CHECK(rig.ctl.state() == ControllerState::kStopped);
  const std::size_t at_fault = rig.drives.written.size();
  rig.tick(40);
  for (std::size_t k = at_fault; k < rig.drives.written.size(); ++k) CHECK(!rig.drives.written[k].enable);
  CHECK(!rig.drives.enabled());
}

TEST(Controller, AStopRampThatReachesAJointLimitBrakesAtOnce) {
  Rig rig;
  CHECK(rig.ctl.load_motion(rig.motion).status() == Status::kOk);
  CHECK(rig.ctl.start() == Status::kOk);
  rig.run_until_state(ControllerState::kRunning, 200);
  rig.tick(60);
  rig.ctl.request_stop(StopReason::kOperatorStop);
  rig.tick(1);
  CHECK(rig.ctl.state() == ControllerState::kStopping);
  CHECK(!rig.ctl.telemetry().velocity_ref_rad_s.isZero());
  rig.drives.alpha_[1] = rig.params.limits.joint_max_rad + 0.1;  // arm 2 measured past its limit
  rig.tick(1);
  CHECK(rig.ctl.telemetry().velocity_ref_rad_s.isZero());
  rig.tick(2);
  CHECK(rig.ctl.state() == ControllerState::kStopped);
}

TEST(Controller, DrivesThatNeverEnableTimeOut) {
  Rig rig;
  rig.drives.enable_delay = 100000;
  CHECK(rig.ctl.load_motion(rig.motion).status() == Status::kOk);
  CHECK(rig.ctl.start() == Status::kOk);
  rig.run_until_state(ControllerState::kStopped, 2000);
  CHECK(rig.ctl.telemetry().stop_reason == StopReason::kEnableTimeout);
}

namespace {

/// Runs into the motion, applies `fault`, and checks the controlled stop:
/// the references ramp down at the configured deceleration, then disable.
void check_controlled_stop(void (*fault)(Rig&), StopReason expected, std::int16_t arm) {
  Rig rig;
  CHECK(rig.ctl.load_motion(rig.motion).status() == Status::kOk);
  CHECK(rig.ctl.start() == Status::kOk);
  rig.run_until_state(ControllerState::kRunning, 200);
  rig.tick(60);  // mid-segment, moving fast
  const double speed_before = rig.ctl.telemetry().velocity_ref_rad_s.cwiseAbs().maxCoeff();
  CHECK(speed_before > 0.5);
  fault(rig);
  rig.run_until_state(ControllerState::kStopping, 20);
  CHECK(rig.ctl.state() == ControllerState::kStopping);
  CHECK(rig.ctl.telemetry().stop_reason == expected);
  LONGS_EQUAL(arm, rig.ctl.telemetry().stop_arm);
  // Ramp: every tick each reference shrinks by decel * period, until zero; enabled meanwhile.
  const double step = ControllerConfig{}.stop_decel_rad_s2 * rig.params.control_period_s;
  Vec3 prev = rig.ctl.telemetry().velocity_ref_rad_s;
  int ticks = 0;
  while (rig.ctl.state() == ControllerState::kStopping && ticks < 1000) {
    rig.tick();
    const Vec3 now = rig.ctl.telemetry().velocity_ref_rad_s;
    for (int i = 0; i < 3; ++i) {
      CHECK(std::fabs(now[i]) <= std::fabs(prev[i]) + 1e-12);
      CHECK(std::fabs(prev[i]) - std::fabs(now[i]) <= step + 1e-12);
    }
    prev = now;
    ++ticks;
  }
  CHECK(rig.ctl.state() == ControllerState::kStopped);
  CHECK(ticks >= static_cast<int>(speed_before / step) - 1);
  rig.tick(3);
  CHECK(!rig.drives.written.back().enable);
  CHECK(rig.ctl.telemetry().velocity_ref_rad_s.isZero());
}

}  // namespace

TEST(Controller, DriveFaultStopsTheRobot) {
  check_controlled_stop([](Rig& r) { r.drives.fault_axis3 = DriveFault::kDriveFault; }, StopReason::kDriveFault, 3);
}

TEST(Controller, HeartbeatLossStopsTheRobot) {
  check_controlled_stop([](Rig& r) { r.drives.fault_axis3 = DriveFault::kHeartbeatLost; }, StopReason::kHeartbeatLost, 3);
}

TEST(Controller, MissingFeedbackStopsTheRobot) {
  check_controlled_stop([](Rig& r) { r.drives.drop_feedback_axis2 = true; }, StopReason::kFeedbackLost, 2);
}

TEST(Controller, BusOffStopsTheRobot) {
  check_controlled_stop([](Rig& r) { r.drives.fault_axis3 = DriveFault::kBusOff; }, StopReason::kBusOff, 0);
}

TEST(Controller, FollowingErrorStopsTheRobot) {
  check_controlled_stop([](Rig& r) { r.drives.alpha_[0] += 0.2; }, StopReason::kFollowingError, 1);
}

TEST(Controller, OperatorStop) {
  check_controlled_stop([](Rig& r) { r.ctl.request_stop(StopReason::kOperatorStop); }, StopReason::kOperatorStop, 0);
}

TEST(Controller, BadConfigurationIsRefused) {
  ScriptedDrives drives(Vec3::Zero());
  Controller ctl;
  ControllerConfig cfg;
  cfg.gains.kp_per_s = -1.0;
  CHECK(ctl.configure(RobotParams{}, cfg, drives).status() == Status::kInvalidArgument);
  cfg = ControllerConfig{};
  cfg.feedforward_lead_periods = NAN;
  CHECK(ctl.configure(RobotParams{}, cfg, drives).status() == Status::kInvalidArgument);
  for (double rate : {0.0, 1e-9, 50.0}) {
    cfg = ControllerConfig{};
    cfg.approach_rate_rad_s = rate;
    CHECK(ctl.configure(RobotParams{}, cfg, drives).status() == Status::kInvalidArgument);
  }
  for (double timeout : {0.0, -1.0, 1e9}) {
    cfg = ControllerConfig{};
    cfg.start_timeout_s = timeout;
    CHECK(ctl.configure(RobotParams{}, cfg, drives).status() == Status::kInvalidArgument);
  }
  cfg = ControllerConfig{};
  cfg.start_tolerance_m = 0.02;  // wider than the approach tolerance
  CHECK(ctl.configure(RobotParams{}, cfg, drives).status() == Status::kInvalidArgument);
  RobotParams p;
  p.geometry.arm_length_m = -0.4;
  const Error e = ctl.configure(p, ControllerConfig{}, drives);
  CHECK(e.code == Status::kInvalidArgument);
  STRCMP_CONTAINS("arm_length_m", e.what);
  CHECK(ctl.start() == Status::kNotReady);
}

TEST(Controller, TelemetryTaskPublishesOneRecordPerTick) {
  Rig rig;
  CHECK(rig.ctl.load_motion(rig.motion).status() == Status::kOk);
  CHECK(rig.ctl.start() == Status::kOk);
  rig.tick(10);
  TelemetryBuffer& ring = rig.ctl.telemetry_buffer();
  LONGS_EQUAL(10, ring.size());
  TelemetryRecord r;
  for (std::uint64_t k = 0; k < 10; ++k) {  // the scheduler counts ticks from 0
    CHECK(ring.pop(r));
    LONGS_EQUAL(k, r.telemetry.tick);  // oldest first, in tick order
  }
  CHECK(!ring.pop(r));
  // A consumer that stops draining loses the newest records, counted; the tick goes on.
  rig.tick(static_cast<int>(TelemetryBuffer::capacity()) + 5);
  LONGS_EQUAL(TelemetryBuffer::capacity(), ring.size());
  LONGS_EQUAL(5, ring.dropped());
  CHECK(ring.pop(r));
  LONGS_EQUAL(10, r.telemetry.tick);
}
