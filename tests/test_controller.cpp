// The controller's units and their composition against a scripted drive port:
// the feedback estimator, the sequencer's modes, the approach (a straight
// Cartesian segment), the stop along the path (on the line, never faster,
// within v0^2 / (2 D)), the brakes, and each reason for a stop.
#include <array>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <limits>
#include <vector>

#include <Eigen/Geometry>

#include "controller/controller.hpp"
#include "controller/feedback_estimator.hpp"
#include "scheduler/clock.hpp"
#include "scheduler/scheduler.hpp"

#include <CppUTest/TestHarness.h>

using namespace robotenis;

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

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
  bool axis1_drops_out = false;     // drive 1 reports it left Operation Enabled
  Vec3 obey = Vec3::Ones();         // how much of its command each drive makes
  Vec3 drift_rad_s = Vec3::Zero();  // a rate each arm has whatever it is told
  std::vector<DriveCommand> written;

  void advance(double period) {
    for (int i = 0; i < 3; ++i) {
      alpha_[i] += (enabled() ? obey[i] * due_[static_cast<std::size_t>(i)] : 0.0) * period + drift_rad_s[i] * period;
    }
  }
  bool enabled() const { return enable_cmd_ && enabled_for_ >= enable_delay; }

 private:
  Status DoRead(std::uint64_t, DriveFeedback& out) override {
    for (int i = 0; i < 3; ++i) {
      AxisFeedback& a = out.axis[static_cast<std::size_t>(i)];
      a.position_rad = alpha_[i];
      a.fresh = !(drop_feedback_axis2 && i == 1);
      a.enabled = enabled() && !(axis1_drops_out && i == 0);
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
  void run_until_mode(SequencerMode m, int max_ticks) {
    for (int k = 0; k < max_ticks && ctl.mode() != m; ++k) tick();
  }
  Vec3 tool() const { return *kin.forward(drives.alpha_); }
};

/// Distance of p from the line through a and b.
double off_line(const Vec3& p, const Vec3& a, const Vec3& b) { return (p - a).cross((b - a).normalized()).norm(); }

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
  const Vec3 end = *rig.kin.inverse(rig.motion.segment(1).end());
  rig.tick(50);
  const double end_err = (rig.drives.alpha_ - end).cwiseAbs().maxCoeff();
  std::printf("\n  controller on ideal drives: max joint error %.3g rad, %.3g rad from the end when done", max_err,
              end_err);
  CHECK(max_err < 2.4e-4);  // measured 2.17e-4 rad, about 0.08 mm at the tool
  CHECK(end_err < 1e-12);   // done: holding the last point
}

TEST(Controller, SequencerWalksItsModesInOrder) {
  // 4 mm from the motion's start: idle, enabling, approach, holding, motion, done.
  Rig rig(Vec3(0.0, 0.0, 0.754));
  CHECK(rig.ctl.load_motion(rig.motion).status() == Status::kOk);
  CHECK(rig.ctl.start() == Status::kOk);
  std::vector<SequencerMode> seen{rig.ctl.mode()};
  for (int k = 0; k < 6000 && rig.ctl.mode() != SequencerMode::kDone; ++k) {
    rig.tick();
    if (rig.ctl.mode() != seen.back()) seen.push_back(rig.ctl.mode());
  }
  const std::vector<SequencerMode> expected{SequencerMode::kIdle,    SequencerMode::kEnabling, SequencerMode::kApproach,
                                            SequencerMode::kHolding, SequencerMode::kMotion,   SequencerMode::kDone};
  LONGS_EQUAL(expected.size(), seen.size());
  for (std::size_t i = 0; i < expected.size(); ++i) STRCMP_EQUAL(to_string(expected[i]), to_string(seen[i]));
  // The public state is the coarser view of the same modes.
  CHECK(rig.ctl.state() == ControllerState::kDone);
  // Done, stopped on request: the pose held, then the drives disabled.
  rig.ctl.request_stop(StopReason::kFinished);
  CHECK(rig.ctl.state() == ControllerState::kStopping);        // at once, from the sequencer
  CHECK(rig.ctl.telemetry().state == ControllerState::kDone);  // the snapshot is the last tick's
  std::vector<StopPhase> phases{rig.ctl.signals().stop_phase};
  const Vec3 end = rig.motion.segment(1).end();
  for (int k = 0; k < 200 && rig.ctl.state() != ControllerState::kStopped; ++k) {
    rig.tick();
    if (rig.ctl.signals().stop_phase != phases.back()) phases.push_back(rig.ctl.signals().stop_phase);
    if (rig.ctl.state() == ControllerState::kStopping) CHECK((rig.ctl.telemetry().desired.p_m - end).norm() == 0.0);
  }
  const std::vector<StopPhase> expected_phases{StopPhase::kPath, StopPhase::kSettle, StopPhase::kDisable,
                                               StopPhase::kNone};
  LONGS_EQUAL(expected_phases.size(), phases.size());
  for (std::size_t i = 0; i < phases.size(); ++i) CHECK(phases[i] == expected_phases[i]);
  CHECK(rig.ctl.state() == ControllerState::kStopped);
  CHECK(!rig.drives.written.back().enable);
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
  CHECK(!rig.drives.ever_enabled);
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
  const int timeout_ticks = static_cast<int>(ControllerConfig{}.start_timeout_s / rig.params.control_period_s);
  rig.tick(timeout_ticks - 1);
  CHECK(rig.ctl.state() == ControllerState::kIdle);  // still waiting, within the timeout
  rig.tick(2);
  CHECK(rig.ctl.state() == ControllerState::kStopped);
  CHECK(rig.ctl.telemetry().stop_reason == StopReason::kFeedbackLost);
  CHECK(!rig.drives.ever_enabled);
}

TEST(Controller, TheApproachIsAStraightSegmentToTheStart) {
  // The robot stands 4 mm from the motion's start (say, sagged while the drives came up).
  const Vec3 stood(0.0, 0.0, 0.754);
  Rig rig(stood);
  const Vec3 start = rig.motion.segment(0).start();
  CHECK(rig.ctl.load_motion(rig.motion).status() == Status::kOk);
  CHECK(rig.ctl.start() == Status::kOk);
  rig.run_until_mode(SequencerMode::kApproach, 50);
  const ControllerConfig cfg;
  const Segment expected = *Segment::make(stood, start, cfg.approach_speed_m_s, cfg.approach_accel_m_s2);
  double max_off = 0.0, max_speed = 0.0, max_ref = 0.0, max_from_segment = 0.0;
  int ticks = 0;
  double last_to_go = (start - stood).norm();
  while (rig.ctl.mode() == SequencerMode::kApproach && ticks < 1000) {
    rig.tick();
    const TickSignals& s = rig.ctl.signals();
    max_off = std::max(max_off, off_line(s.desired.p_m, stood, start));
    max_speed = std::max(max_speed, s.desired.v_m_s.norm());
    max_ref = std::max(max_ref, s.velocity_ref_rad_s.cwiseAbs().maxCoeff());
    // Along the segment of the trajectory library, evaluated at the path time.
    max_from_segment = std::max(max_from_segment, (s.desired.p_m - expected.eval(s.path_time_s).p_m).norm());
    const double to_go = (start - s.desired.p_m).norm();
    CHECK(to_go <= last_to_go);  // always towards the start
    last_to_go = to_go;
    ++ticks;
  }
  std::printf("\n  approach: %d ticks (segment %.4f s), peak %.4f m/s, off the line %.2g m, peak reference %.3f rad/s",
              ticks, expected.duration_s(), max_speed, max_off, max_ref);
  CHECK(rig.ctl.mode() == SequencerMode::kHolding);
  LONGS_EQUAL(static_cast<long>(std::ceil(expected.duration_s() / rig.params.control_period_s)) + 1, ticks);
  CHECK(max_off < 1e-15);
  CHECK(max_from_segment < 1e-9);  // the stood pose is FK of the measured angles
  CHECK(max_speed <= cfg.approach_speed_m_s);
  // No jolt: the references stay at the rate of a few cm/s at the tool (the PD drive has no static torque term).
  CHECK(max_ref < 0.08);  // measured 0.071 rad/s
  rig.run_until_state(ControllerState::kRunning, 200);
  CHECK(rig.ctl.state() == ControllerState::kRunning);
  CHECK((rig.tool() - start).norm() < 1e-6);
}

TEST(Controller, AFaultWhileTheDrivesComeUpStopsWithoutEnablingTheOthers) {
  Rig rig;
  rig.drives.enable_delay = 20;  // the drives take 20 ticks to come up
  CHECK(rig.ctl.load_motion(rig.motion).status() == Status::kOk);
  CHECK(rig.ctl.start() == Status::kOk);
  rig.tick(5);
  CHECK(rig.ctl.state() == ControllerState::kEnabling);
  rig.drives.fault_axis3 = DriveFault::kDriveFault;
  rig.tick(1);  // the fault is seen by this tick's supervision, after its write
  const std::size_t at_fault = rig.drives.written.size();
  rig.tick(1);
  CHECK(rig.ctl.state() == ControllerState::kStopped);  // the next command disabled every drive
  rig.tick(40);
  for (std::size_t k = at_fault; k < rig.drives.written.size(); ++k) CHECK(!rig.drives.written[k].enable);
  CHECK(!rig.drives.enabled());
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

/// Flies into the motion until `t_stop` along it, calls `fault`, and checks the
/// stop along the path: the desired position on the segment's line, its speed
/// never growing, no jump at the switch, at rest within v0^2 / (2 D), then the
/// drives disabled. Returns the stop's figures.
struct StopFigures {
  double v0 = 0.0;        // desired speed on the last tick before the stop
  double distance = 0.0;  // from the switch to rest, along the path
  int ticks_to_rest = 0;
  double max_tool_error = 0.0;  // measured against desired tool position during the stop
};

StopFigures check_path_stop(Rig& rig, double t_stop, void (*fault)(Rig&), StopReason expected, std::int16_t arm) {
  CHECK(rig.ctl.load_motion(rig.motion).status() == Status::kOk);
  CHECK(rig.ctl.start() == Status::kOk);
  rig.run_until_state(ControllerState::kRunning, 200);
  while (rig.ctl.signals().motion_time_s < t_stop) rig.tick();
  const int seg = rig.ctl.signals().segment - 1;
  const Vec3 a = rig.motion.segment(seg).start(), b = rig.motion.segment(seg).end();
  fault(rig);
  for (int k = 0; k < 10 && rig.ctl.state() == ControllerState::kRunning; ++k) rig.tick();
  const TickSignals prev = rig.ctl.signals();  // the last tick that flew the motion
  CHECK(rig.ctl.state() == ControllerState::kStopping);
  CHECK(rig.ctl.signals().stop_reason == expected);
  LONGS_EQUAL(arm, rig.ctl.signals().stop_arm);
  StopFigures f;
  f.v0 = prev.desired.v_m_s.norm();
  const double decel = ControllerConfig{}.stop_decel_m_s2;
  const double dt = rig.params.control_period_s;
  rig.tick();  // the first tick of the stop
  const TickSignals& s = rig.ctl.signals();
  // No jump at the switch: the speed drops by D dt, the position is the path's own next point.
  CHECK(s.desired.v_m_s.norm() <= f.v0);
  CHECK(f.v0 - s.desired.v_m_s.norm() <= decel * dt * 1.001);
  const CartesianSample& d = prev.desired;
  const Vec3 taylor = d.p_m + dt * (d.v_m_s + dt * (0.5 * d.a_m_s2 + dt / 6.0 * d.j_m_s3));
  CHECK((s.desired.p_m - taylor).norm() < 1e-8);
  const Vec3 switch_p = s.desired.p_m;
  double speed = s.desired.v_m_s.norm();
  while (rig.ctl.signals().stop_phase == StopPhase::kPath && f.ticks_to_rest < 1000) {
    rig.tick();
    const TickSignals& t = rig.ctl.signals();
    CHECK(off_line(t.desired.p_m, a, b) < 1e-12);
    CHECK(t.desired.v_m_s.norm() <= speed);
    speed = t.desired.v_m_s.norm();
    f.max_tool_error = std::max(f.max_tool_error, (*rig.kin.forward(t.alpha_rad) - t.desired.p_m).norm());
    ++f.ticks_to_rest;
  }
  f.distance = (rig.ctl.signals().desired.p_m - switch_p).norm();
  CHECK(f.distance <= f.v0 * f.v0 / (2.0 * decel));
  CHECK(static_cast<double>(f.ticks_to_rest) <= f.v0 / (decel * dt) + 1.0);
  // An arm without fresh feedback is held by its drive until the brake timeout before the disable.
  rig.run_until_state(ControllerState::kStopped, 700);
  CHECK(rig.ctl.state() == ControllerState::kStopped);
  rig.tick(3);
  CHECK(!rig.drives.written.back().enable);
  CHECK(rig.ctl.telemetry().velocity_ref_rad_s.isZero());
  return f;
}

void check_controlled_stop(void (*fault)(Rig&), StopReason expected, std::int16_t arm) {
  Rig rig;
  (void)check_path_stop(rig, 0.06, fault, expected, arm);  // mid-segment, moving fast
}

}  // namespace

TEST(Controller, StopAlongThePathFrom4mps) {
  // A 0.5 m segment at 4 m/s; stopped in its middle, at its peak speed.
  const Vec3 a(-0.25, 0.0, 0.75), b(0.25, 0.0, 0.75);
  Rig rig(a);
  const Vec3 w[2] = {a, b};
  CHECK(rig.motion.build(w, 2, 4.0, 98.1).status() == Status::kOk);
  const double decel = ControllerConfig{}.stop_decel_m_s2;
  const StopFigures f = check_path_stop(
      rig, 0.5 * rig.motion.duration_s(), [](Rig& r) { r.ctl.request_stop(StopReason::kOperatorStop); },
      StopReason::kOperatorStop, 0);
  const double bound = f.v0 * f.v0 / (2.0 * decel);
  std::printf(
      "\n  stop from %.3f m/s at %.0f m/s^2: %.1f mm in %d ms (bound %.1f mm, %.0f ms); ideal drives "
      "%.3f mm from the desired position",
      f.v0, decel, 1000.0 * f.distance, f.ticks_to_rest, 1000.0 * bound, 1000.0 * f.v0 / decel,
      1000.0 * f.max_tool_error);
  CHECK(f.v0 > 3.99);
  CHECK(f.distance > bound - 1.5 * f.v0 * rig.params.control_period_s);  // the bound is what it uses
  CHECK(f.max_tool_error < 1.4e-4);  // measured 0.125 mm: the step in acceleration at the switch, a tick late
}

namespace {

/// The faulted drive lets its arm go to its holding brake; the others
/// decelerate along the path (still enabled, closed loop) and the run says
/// the stop was not the controller's alone.
void check_leaves_its_arm_to_the_brake(void (*cause)(Rig&), StopReason expected, std::int16_t arm) {
  Rig rig;
  CHECK(rig.ctl.load_motion(rig.motion).status() == Status::kOk);
  CHECK(rig.ctl.start() == Status::kOk);
  rig.run_until_state(ControllerState::kRunning, 200);
  rig.tick(60);
  CHECK_FALSE(rig.ctl.counters().stop_may_leave_workspace);
  cause(rig);
  rig.tick(1);  // seen by this tick's supervision, after its write
  CHECK(rig.ctl.telemetry().stop_reason == expected);
  LONGS_EQUAL(arm, rig.ctl.telemetry().stop_arm);
  CHECK(rig.ctl.telemetry().stop_phase == StopPhase::kPath);
  const std::size_t at_fault = rig.drives.written.size();
  rig.tick(3);
  for (std::size_t k = at_fault; k < rig.drives.written.size(); ++k) CHECK(rig.drives.written[k].enable);
  rig.run_until_state(ControllerState::kStopped, 1000);
  CHECK(rig.ctl.state() == ControllerState::kStopped);
  CHECK(rig.ctl.counters().stop_may_leave_workspace);
}

}  // namespace

TEST(Controller, ADriveFaultLeavesItsArmToTheBrakeAndTheOthersStopAlongThePath) {
  check_leaves_its_arm_to_the_brake([](Rig& r) { r.drives.fault_axis3 = DriveFault::kDriveFault; },
                                    StopReason::kDriveFault, 3);
}

TEST(Controller, ADriveThatLeavesOperationEnabledLeavesItsArmToTheBrake) {
  check_leaves_its_arm_to_the_brake([](Rig& r) { r.drives.axis1_drops_out = true; }, StopReason::kDriveDisabled, 1);
}

TEST(Controller, HeartbeatLossStopsTheRobot) {
  check_controlled_stop([](Rig& r) { r.drives.fault_axis3 = DriveFault::kHeartbeatLost; }, StopReason::kHeartbeatLost,
                        3);
}

TEST(Controller, MissingFeedbackStopsTheRobot) {
  check_controlled_stop([](Rig& r) { r.drives.drop_feedback_axis2 = true; }, StopReason::kFeedbackLost, 2);
}

TEST(Controller, BusOffStopsTheRobot) {
  check_controlled_stop([](Rig& r) { r.drives.fault_axis3 = DriveFault::kBusOff; }, StopReason::kBusOff, 0);
}

TEST(Controller, OperatorStop) {
  check_controlled_stop([](Rig& r) { r.ctl.request_stop(StopReason::kOperatorStop); }, StopReason::kOperatorStop, 0);
}

namespace {

/// After `cause`, the commands brake (every reference zero, drives enabled)
/// until the measured arms are still, then disable, and the robot is stopped.
/// Returns the ticks braked.
int check_brakes_until_still(Rig& rig, StopReason expected) {
  const std::size_t before = rig.drives.written.size();
  rig.tick(1);  // the cause is seen by this tick's supervision, after its write
  CHECK(rig.ctl.telemetry().stop_reason == expected);
  CHECK(rig.ctl.telemetry().stop_phase == StopPhase::kBrake);
  int braked = 0;
  for (int k = 0; k < 1000 && rig.ctl.state() != ControllerState::kStopped; ++k) {
    rig.tick(1);
    const DriveCommand& cmd = rig.drives.written.back();
    if (!cmd.enable) break;
    for (double v : cmd.velocity_rad_s) CHECK(v == 0.0);
    ++braked;
  }
  rig.tick(1);
  CHECK(!rig.drives.written.back().enable);
  CHECK(rig.ctl.state() == ControllerState::kStopped);
  CHECK(rig.drives.written.size() > before + 2);
  return braked;
}

}  // namespace

namespace {
/// The brake behind the plausibility checks: ideal drives whose angle is set
/// by hand teleport, which the checks would (rightly) take for a bad encoder.
ControllerConfig unchecked_config() {
  ControllerConfig c = Rig::pd_config();
  c.supervision.check_plausibility = false;
  return c;
}
}  // namespace

TEST(Controller, AJointLimitBreachDuringAStopBrakesUntilStill) {
  Rig rig(Vec3(0.0, 0.0, 0.75), unchecked_config());
  CHECK(rig.ctl.load_motion(rig.motion).status() == Status::kOk);
  CHECK(rig.ctl.start() == Status::kOk);
  rig.run_until_state(ControllerState::kRunning, 200);
  rig.tick(60);
  rig.ctl.request_stop(StopReason::kOperatorStop);
  rig.tick(1);
  CHECK(rig.ctl.state() == ControllerState::kStopping);
  CHECK(!rig.ctl.telemetry().velocity_ref_rad_s.isZero());
  rig.drives.alpha_[1] = rig.params.limits.joint_max_rad + 0.1;  // arm 2 measured past its limit
  // Ideal drives stop at once: still on the tick after the first zero command.
  CHECK(check_brakes_until_still(rig, StopReason::kOperatorStop) <= 3);
  CHECK(rig.ctl.counters().limit_touched);  // the firmware's own supervision saw the arm past its limit
  DOUBLES_EQUAL(0.1, rig.ctl.counters().max_joint_excursion_rad, 1e-9);
}

TEST(Controller, AFollowingErrorFromAJumpBrakes) {
  // The arm is measured 0.2 rad away in one tick: a rate no drive makes, so
  // there is no state to stop from; the drives' loops brake it to rest.
  Rig rig(Vec3(0.0, 0.0, 0.75), unchecked_config());
  CHECK(rig.ctl.load_motion(rig.motion).status() == Status::kOk);
  CHECK(rig.ctl.start() == Status::kOk);
  rig.run_until_state(ControllerState::kRunning, 200);
  rig.tick(60);
  rig.drives.alpha_[0] += 0.2;
  CHECK(check_brakes_until_still(rig, StopReason::kFollowingError) <= 3);
  LONGS_EQUAL(1, rig.ctl.telemetry().stop_arm);
}

TEST(Controller, AnEncoderJumpIsCaughtOnItsTickAndTheStopIgnoresTheBadEncoder) {
  // 0.2 rad in one tick, where the drive can move at most 15 rad/s x 1 ms: the
  // sample is refused on the tick it arrives, the arm carried on at the desired
  // rate, and the stop runs along the path (no brake, no re-anchoring on it).
  Rig rig;
  CHECK(rig.ctl.load_motion(rig.motion).status() == Status::kOk);
  CHECK(rig.ctl.start() == Status::kOk);
  rig.run_until_state(ControllerState::kRunning, 200);
  rig.tick(60);
  const double before = rig.ctl.signals().alpha_rad[0];
  rig.drives.alpha_[0] += 0.2;
  rig.tick(1);
  CHECK(rig.ctl.telemetry().stop_reason == StopReason::kEncoderImplausible);
  LONGS_EQUAL(1, rig.ctl.telemetry().stop_arm);
  CHECK(rig.ctl.telemetry().stop_phase == StopPhase::kPath);
  // The estimate moved by what the arm can move in a tick, not by the jump.
  CHECK(std::fabs(rig.ctl.signals().alpha_rad[0] - before) <= 15.0 * rig.params.control_period_s);
  rig.run_until_state(ControllerState::kStopped, 1000);
  CHECK(rig.ctl.state() == ControllerState::kStopped);
}

TEST(Controller, TheBrakeNeverDisablesMovingArms) {
  // Arm 2 keeps moving at 0.5 rad/s whatever it is told: the brake holds the
  // drives enabled for the brake timeout, then disables them.
  Rig rig(Vec3(0.0, 0.0, 0.75), unchecked_config());
  CHECK(rig.ctl.load_motion(rig.motion).status() == Status::kOk);
  CHECK(rig.ctl.start() == Status::kOk);
  rig.run_until_state(ControllerState::kRunning, 200);
  rig.tick(60);
  rig.drives.alpha_[0] += 0.2;
  rig.drives.drift_rad_s[1] = 0.5;
  const int braked = check_brakes_until_still(rig, StopReason::kFollowingError);
  const int timeout = static_cast<int>(std::lround(ControllerConfig{}.brake_timeout_s / rig.params.control_period_s));
  CHECK(braked >= timeout - 1 && braked <= timeout + 1);
}

namespace {

/// Flies until the cause stops the robot, and checks the stop from the measured state: the
/// first stop sample one tick along the measured velocity from the measured
/// pose (no jump back to the path), never a reference at the velocity limit,
/// at rest within the box, then disabled.
void check_stop_from_measured_state(Rig& rig, StopReason expected) {
  const double dt = rig.params.control_period_s;
  for (int k = 0; k < 2000 && rig.ctl.state() == ControllerState::kRunning; ++k) rig.tick();
  CHECK(rig.ctl.state() == ControllerState::kStopping);
  CHECK(rig.ctl.telemetry().stop_reason == expected);
  const TickSignals anchor = rig.ctl.signals();  // the tick that saw the cause
  CHECK(anchor.plan.kind == ReferenceKind::kRamp);
  CHECK(anchor.stop_phase == StopPhase::kPath);
  const Vec3 p0 = *rig.kin.forward(anchor.alpha_rad);
  const Vec3 v0 = rig.kin.cartesian_velocity(rig.kin.pose_terms(p0, anchor.alpha_rad), anchor.alpha_dot_rad_s);
  rig.tick();
  const TickSignals& first = rig.ctl.signals();
  CHECK((first.desired.p_m - p0).norm() <= v0.norm() * dt * 1.0001 + 1e-12);
  CHECK(first.desired.v_m_s.norm() <= v0.norm());
  CHECK(rig.ctl.counters().stop_decel_m_s2 >= ControllerConfig{}.stop_decel_m_s2);
  int ticks = 0;
  for (; ticks < 1000 && rig.ctl.state() == ControllerState::kStopping; ++ticks) {
    rig.tick();
    for (bool c : rig.ctl.signals().clamped) CHECK_FALSE(c);
  }
  CHECK(rig.ctl.state() == ControllerState::kStopped);
  const Vec3 rest = rig.tool();
  const double travelled = (rest - p0).norm();
  std::printf("\n  stop from the measured state at %.3f m/s: %.1f mm in %d ticks", v0.norm(), 1e3 * travelled, ticks);
  CHECK(travelled <= v0.norm() * v0.norm() / (2.0 * ControllerConfig{}.stop_decel_m_s2) + 0.005);
  CHECK(rig.ctl.counters().max_workspace_excursion_m == 0.0);
  CHECK_FALSE(rig.ctl.counters().limit_touched);
}

}  // namespace

TEST(Controller, AFollowingErrorStopsFromTheMeasuredState) {
  // A tight following-error limit, so that the weak arm trips it while the
  // platform moves at speed.
  ControllerConfig cfg = Rig::pd_config();
  cfg.supervision.following_error_rad = 0.002;
  Rig rig(Vec3(0.0, 0.0, 0.75), cfg);
  rig.drives.obey[0] = 0.3;
  CHECK(rig.ctl.load_motion(rig.motion).status() == Status::kOk);
  CHECK(rig.ctl.start() == Status::kOk);
  rig.run_until_state(ControllerState::kRunning, 200);
  check_stop_from_measured_state(rig, StopReason::kFollowingError);
}

TEST(Controller, AnUnreachableDesiredPoseIsAKinematicsStop) {
  Rig rig;
  CHECK(rig.ctl.load_motion(rig.motion).status() == Status::kOk);
  CHECK(rig.ctl.start() == Status::kOk);
  rig.run_until_state(ControllerState::kRunning, 200);
  rig.tick(60);
  // The motion (which must outlive the run) changed under the controller to one it cannot reach.
  const Vec3 far[2] = {{5.0, 0.0, 0.75}, {6.0, 0.0, 0.75}};
  CHECK(rig.motion.build(far, 2, 2.0, 40.0).status() == Status::kOk);
  check_stop_from_measured_state(rig, StopReason::kKinematics);
  STRCMP_EQUAL("unreachable desired pose", to_string(rig.ctl.telemetry().stop_reason));
  CHECK(rig.ctl.counters().kinematics_failures >= 1);
}

TEST(Controller, AStopWhileApproachingDeceleratesAlongTheApproach) {
  const Vec3 stood(0.0, 0.0, 0.758);
  Rig rig(stood);
  const Vec3 start = rig.motion.segment(0).start();
  CHECK(rig.ctl.load_motion(rig.motion).status() == Status::kOk);
  CHECK(rig.ctl.start() == Status::kOk);
  rig.run_until_mode(SequencerMode::kApproach, 50);
  rig.tick(150);  // about mid-way
  const double v0 = rig.ctl.signals().desired.v_m_s.norm();
  CHECK(v0 > 0.01);
  rig.ctl.request_stop(StopReason::kOperatorStop);
  double speed = v0;
  for (int k = 0; k < 200 && rig.ctl.state() == ControllerState::kStopping; ++k) {
    rig.tick();
    const TickSignals& s = rig.ctl.signals();
    if (s.stop_phase != StopPhase::kPath) continue;
    CHECK(off_line(s.desired.p_m, stood, start) < 1e-15);
    CHECK(s.desired.v_m_s.norm() <= speed);
    speed = s.desired.v_m_s.norm();
  }
  CHECK(rig.ctl.state() == ControllerState::kStopped);
  CHECK(!rig.drives.written.back().enable);
}

TEST(Controller, BadConfigurationIsRefused) {
  ScriptedDrives drives(Vec3::Zero());
  Controller ctl;
  ControllerConfig cfg;
  cfg.gains.kp_per_s = -1.0;
  CHECK(ctl.configure(RobotParams{}, cfg, drives).status() == Status::kInvalidArgument);
  cfg = ControllerConfig{};
  cfg.feedforward_lead_periods = kNaN;
  CHECK(ctl.configure(RobotParams{}, cfg, drives).status() == Status::kInvalidArgument);
  struct Case {
    double ControllerConfig::*field;
    double value;
    const char* what;
  };
  const Case cases[] = {
      {&ControllerConfig::approach_speed_m_s, 0.0, "approach speed"},
      {&ControllerConfig::approach_speed_m_s, 1e-9, "approach speed"},
      {&ControllerConfig::approach_speed_m_s, 50.0, "approach speed"},
      {&ControllerConfig::approach_accel_m_s2, 0.0, "approach acceleration"},
      {&ControllerConfig::approach_accel_m_s2, kNaN, "approach acceleration"},
      {&ControllerConfig::start_timeout_s, 0.0, "start timeout"},
      {&ControllerConfig::start_timeout_s, -1.0, "start timeout"},
      {&ControllerConfig::start_timeout_s, 1e9, "start timeout"},
      {&ControllerConfig::stop_decel_m_s2, 0.0, "stop deceleration"},
      {&ControllerConfig::stop_decel_m_s2, -50.0, "stop deceleration"},
      {&ControllerConfig::stop_decel_m_s2, 1e4, "stop deceleration"},
      {&ControllerConfig::stop_settle_s, -0.1, "stop settle time"},
      {&ControllerConfig::stop_settle_rate_rad_s, 0.0, "stop settle rate"},
      {&ControllerConfig::start_tolerance_m, 0.02, "start tolerances"},  // wider than the approach tolerance
  };
  for (const Case& c : cases) {
    cfg = ControllerConfig{};
    cfg.*c.field = c.value;
    const Result<void> r = ctl.configure(RobotParams{}, cfg, drives);
    CHECK(r.status() == Status::kInvalidArgument);
    STRCMP_CONTAINS(c.what, r.error().what);
  }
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

// ---- The feedback estimator on its own ----

TEST_GROUP(FeedbackEstimator){};

namespace {

void sample(TickSignals& pins, const Vec3& alpha, bool axis2_fresh = true) {
  for (int i = 0; i < 3; ++i) {
    AxisFeedback& a = pins.feedback.axis[static_cast<std::size_t>(i)];
    a.position_rad = alpha[i];
    a.fresh = i != 1 || axis2_fresh;
  }
}

}  // namespace

TEST(FeedbackEstimator, RateOverTheWholeGapSinceTheLastSample) {
  const double dt = 1e-3;
  FeedbackEstimator est(dt);
  TickSignals pins;
  sample(pins, Vec3(0.1, 0.2, 0.3));
  est.update(pins);
  CHECK(pins.have_feedback && pins.all_measured);
  CHECK(pins.alpha_dot_rad_s.isZero());  // no rate from one sample
  sample(pins, Vec3(0.101, 0.2, 0.3));
  est.update(pins);
  DOUBLES_EQUAL(1.0, pins.alpha_dot_rad_s[0], 1e-12);
  // Axis 2 misses two samples; not following a reference, it is carried on at its last rate (0).
  for (int k = 0; k < 2; ++k) {
    sample(pins, Vec3(0.102 + 0.001 * k, 0.2, 0.3), false);
    est.update(pins);
    CHECK(!pins.all_measured);
    DOUBLES_EQUAL(0.2, pins.alpha_rad[1], 0.0);
  }
  LONGS_EQUAL(2, pins.counters.stale_feedback);
  // Back after three ticks, 6 mrad further: 2 rad/s over the whole gap.
  sample(pins, Vec3(0.104, 0.206, 0.3));
  est.update(pins);
  CHECK(pins.all_measured);
  DOUBLES_EQUAL(2.0, pins.alpha_dot_rad_s[1], 1e-12);
  DOUBLES_EQUAL(0.206, pins.alpha_rad[1], 0.0);
}

TEST(FeedbackEstimator, AMissingSampleIsCarriedOnAtTheReferenceRateWhenFollowingOne) {
  const double dt = 1e-3;
  FeedbackEstimator est(dt);
  TickSignals pins;
  sample(pins, Vec3(0.1, 0.2, 0.3));
  est.update(pins);
  sample(pins, Vec3(0.1, 0.203, 0.3));
  est.update(pins);  // axis 2 at 3 rad/s
  pins.following_path = true;
  pins.rate_over_next_tick_rad_s = Vec3(0.0, 5.0, 0.0);
  sample(pins, Vec3(0.1, 0.0, 0.3), false);
  est.update(pins);
  DOUBLES_EQUAL(0.203 + 5.0 * dt, pins.alpha_rad[1], 1e-15);
  DOUBLES_EQUAL(5.0, pins.alpha_dot_rad_s[1], 0.0);
  // Not following: at the last rate (now 5 rad/s).
  pins.following_path = false;
  sample(pins, Vec3(0.1, 0.0, 0.3), false);
  est.update(pins);
  DOUBLES_EQUAL(0.203 + 10.0 * dt, pins.alpha_rad[1], 1e-15);
  // A sample that is not a number is a missing one.
  sample(pins, Vec3(0.1, kNaN, 0.3));
  est.update(pins);
  CHECK(!pins.all_measured);
  CHECK(std::isfinite(pins.alpha_rad[1]));
}

TEST(FeedbackEstimator, NoFeedbackUntilEveryAxisReported) {
  FeedbackEstimator est(1e-3);
  TickSignals pins;
  sample(pins, Vec3(0.1, 0.2, 0.3), false);
  est.update(pins);
  CHECK(!pins.have_feedback);
  sample(pins, Vec3(0.1, 0.2, 0.3));
  est.update(pins);
  CHECK(pins.have_feedback);
}
