#include "controller/sequencer.hpp"

#include <cmath>
#include <cstdint>

namespace robotenis {
namespace {
// "Nearly still" after a stop: five times the settle rate (0.1 rad/s, ~40 mm/s at the tool by default).
constexpr double kNearlyStillFactor = 5.0;
// A measured joint rate above this times the drives' velocity limit is implausible.
constexpr double kPlausibleRateFactor = 1.5;
}  // namespace

Sequencer::Sequencer(const RobotParams& params, const ControllerConfig& config)
    : config_(config),
      kin_(params),
      supervisor_(config.supervision, params.limits),
      planner_(params, config.stop_decel_m_s2, config.workspace_margin_m),
      monitor_(params, config.workspace_margin_m),
      period_(params.control_period_s) {}

ControllerState Sequencer::state() const {
  switch (mode_) {
    case SequencerMode::kIdle: return ControllerState::kIdle;
    case SequencerMode::kEnabling:
    case SequencerMode::kApproach:
    case SequencerMode::kHolding: return ControllerState::kEnabling;
    case SequencerMode::kMotion: return ControllerState::kRunning;
    case SequencerMode::kDone: return ControllerState::kDone;
    case SequencerMode::kStopping: return ControllerState::kStopping;
    case SequencerMode::kStopped: return ControllerState::kStopped;
  }
  return ControllerState::kStopped;
}

Status Sequencer::request_start() {
  if (motion_ == nullptr || mode_ != SequencerMode::kIdle) return Status::kNotReady;
  targets_ = false;
  start_requested_ = true;
  return Status::kOk;
}

Status Sequencer::request_start_targets(const Vec3& ready_m) {
  if (mode_ != SequencerMode::kIdle) return Status::kNotReady;
  targets_ = true;
  finish_targets_ = false;
  ready_ = ready_m;
  start_requested_ = true;
  return Status::kOk;
}

void Sequencer::set_target_path(const MotionPath* path, std::uint64_t start_tick, TickSignals& pins) {
  if (mode_ != SequencerMode::kMotion || plan_.kind != ReferenceKind::kTargets || plan_.stop) return;
  plan_.path = path;
  plan_.start_tick = start_tick;
  publish(pins);
}

Vec3 Sequencer::start_point() const { return targets_ ? ready_ : motion_->start_point(); }

bool Sequencer::active() const {
  return mode_ == SequencerMode::kEnabling || mode_ == SequencerMode::kApproach || mode_ == SequencerMode::kHolding ||
         mode_ == SequencerMode::kMotion || mode_ == SequencerMode::kDone;
}

void Sequencer::enter(SequencerMode m) {
  mode_ = m;
  mode_ticks_ = 0;
}

void Sequencer::hold_at(Vec3 p_m) {
  plan_ = ReferencePlan{};
  plan_.kind = ReferenceKind::kHold;
  plan_.hold_p_m = p_m;
}

bool Sequencer::check(const SupervisorVerdict& v, TickSignals& pins) {
  if (v.reason == StopReason::kNone) return false;
  request_stop(v.reason, v.arm, pins);
  return true;
}

void Sequencer::request_stop(StopReason reason, std::int16_t arm, TickSignals& pins) {
  if (mode_ == SequencerMode::kStopping || mode_ == SequencerMode::kStopped) return;  // the first reason stands
  const SequencerMode from = mode_;
  start_requested_ = false;
  reason_ = reason;
  arm_ = arm;
  enter(SequencerMode::kStopping);
  if (from == SequencerMode::kIdle) {
    mode_ = SequencerMode::kStopped;  // nothing was ever enabled
    phase_ = StopPhase::kNone;
    plan_ = ReferencePlan{};
  } else if (from == SequencerMode::kEnabling) {
    phase_ = StopPhase::kDisable;  // not every drive holds yet: none may come up now
    plan_ = ReferencePlan{};
  } else if (reason == StopReason::kKinematics || reason == StopReason::kFollowingError) {
    // No reference can be computed, or the arms are not where the reference is
    // (closing the loop would yank them back at the velocity limit): stop from
    // where they are, as measured, closed loop. Without a measurement, brake.
    if (!reanchor(pins)) {
      phase_ = StopPhase::kBrake;
      plan_ = ReferencePlan{};
    }
  } else if (reason == StopReason::kDriveNotFollowing) {
    // A drive in Operation Enabled that does not deliver its torque cannot be
    // made to let go of its arm alone (the enable is the robot's): every drive
    // is disabled and the holding brakes take every arm. Measured in the
    // simulated dynamics: the other drives decelerating along the path with the
    // arm free carried the platform up to 800 mm out of the box; the brakes
    // alone stop it inside. At speed that is the brakes' stop, and flagged.
    phase_ = StopPhase::kDisable;
    plan_ = ReferencePlan{};
    pins.counters.stop_may_leave_workspace = true;
  } else if (reason == StopReason::kDriveFault || reason == StopReason::kDriveDisabled) {
    // A drive that faulted (or left Operation Enabled) has let its arm go, and its
    // holding brake takes that arm. The other drives decelerate along the path
    // being flown (measured with the brakes in the simulated dynamics, 4 m/s:
    // standstill after 160-187 mm inside the box, where disabling every drive at
    // once left the platform to the brakes at 4 m/s). The stop is flagged: one
    // arm is the brake's, not the controller's.
    phase_ = StopPhase::kPath;
    plan_.stop = true;
    pins.counters.stop_may_leave_workspace = true;
  } else {
    phase_ = StopPhase::kPath;  // decelerate along the path being flown (a hold is at rest)
    plan_.stop = true;
    // With the bus off no command reaches a drive: the drives' own reaction decides; a drive
    // that does not follow its reference leaves its arm to the others. An implausible encoder's
    // arm is carried on at the desired rate (FeedbackEstimator): the path is the stop's reference.
    if (reason == StopReason::kBusOff) pins.counters.stop_may_leave_workspace = true;
  }
  publish(pins);
}

bool Sequencer::reanchor(TickSignals& pins) {
  if (!pins.all_measured) return false;
  // A rate the drives cannot make is no measurement of the motion (an encoder
  // jump, a frame from another time): nothing to re-anchor on.
  const double fastest = kPlausibleRateFactor * kin_.params().drive.velocity_limit_rad_s;
  if (!(pins.alpha_dot_rad_s.cwiseAbs().maxCoeff() <= fastest)) return false;
  const Result<Vec3> p = kin_.forward(pins.alpha_rad);
  if (!p.ok()) return false;
  const Vec3 v = kin_.cartesian_velocity(kin_.pose_terms(*p, pins.alpha_rad), pins.alpha_dot_rad_s);
  if (!v.allFinite()) return false;
  const StopPlanner::Plan stop = planner_.plan(*p, v);
  plan_ = ReferencePlan{};
  plan_.kind = ReferenceKind::kRamp;
  plan_.ramp = stop.ramp;
  plan_.start_tick = pins.tick;  // the anchor is this tick's measurement
  plan_.stop = true;
  phase_ = StopPhase::kPath;
  pins.counters.stop_decel_m_s2 = stop.ramp.decel_m_s2;
  pins.counters.stop_may_leave_workspace = pins.counters.stop_may_leave_workspace || !stop.fits;
  return true;
}

void Sequencer::supervise_excursion(TickSignals& pins) {
  if (mode_ == SequencerMode::kIdle || !pins.have_feedback) return;
  if (!pins.all_measured || !monitor_.update(pins.alpha_rad)) {
    ++pins.counters.excursion_unknown_ticks;
    return;
  }
  pins.counters.max_workspace_excursion_m = monitor_.max_workspace_excursion_m();
  pins.counters.max_joint_excursion_rad = monitor_.max_joint_excursion_rad();
  pins.counters.limit_touched = monitor_.limit_touched();
}

void Sequencer::update(TickSignals& pins) {
  note_feedback(pins);
  supervise_excursion(pins);
  const bool expect_enabled = mode_ == SequencerMode::kApproach || mode_ == SequencerMode::kHolding ||
                              mode_ == SequencerMode::kMotion || mode_ == SequencerMode::kDone;
  const SupervisorVerdict fb = supervisor_.check_feedback(pins.feedback, expect_enabled);
  ++mode_ticks_;
  if (active() && check(fb, pins)) return;
  if (active() && check(pins.feedback_verdict, pins)) return;  // an implausible encoder, a drive not following
  if (active() && !pins.kinematics_ok) {
    request_stop(StopReason::kKinematics, pins.kinematics_arm, pins);
    return;
  }
  switch (mode_) {
    case SequencerMode::kIdle: on_idle(pins, fb); break;
    case SequencerMode::kEnabling: on_enabling(pins); break;
    case SequencerMode::kApproach: on_approach(pins); break;
    case SequencerMode::kHolding: on_holding(pins); break;
    case SequencerMode::kMotion: on_motion(pins); break;
    case SequencerMode::kStopping: on_stopping(pins); break;
    case SequencerMode::kStopped: on_stopped(pins); break;
    case SequencerMode::kDone: break;
  }
  publish(pins);
}

void Sequencer::on_idle(TickSignals& pins, const SupervisorVerdict& feedback) {
  if (!start_requested_) return;
  // A drive that reports a fault is never enabled.
  for (int i = 0; i < kNumArms; ++i) {
    const DriveFault f = pins.feedback.axis[static_cast<std::size_t>(i)].fault;
    if (f != DriveFault::kNone) {
      request_stop(stop_reason_of(f), static_cast<std::int16_t>(f == DriveFault::kBusOff ? 0 : i + 1), pins);
      return;
    }
  }
  if (pins.have_feedback) {
    if (check(feedback, pins)) return;  // an axis fell silent again before anything was enabled
  } else {
    // Waiting for the drives' first feedback (a CAN bus takes ~20 ticks to come up).
    if (static_cast<double>(++idle_wait_ticks_) * period_ > config_.start_timeout_s) {
      request_stop(StopReason::kFeedbackLost, 0, pins);
    }
    return;
  }
  // The robot must stand near the motion's start before anything is enabled.
  const Result<Vec3> p = kin_.forward(pins.alpha_rad);
  if (!p.ok() || (*p - start_point()).norm() > config_.approach_tolerance_m) {
    request_stop(StopReason::kStartMismatch, 0, pins);  // from idle: stopped, never enabled
    return;
  }
  enabling_ticks_ = 0;
  hold_at(*p);  // enable holding where the robot stands
  enter(SequencerMode::kEnabling);
}

void Sequencer::on_enabling(TickSignals& pins) {
  bool all_enabled = true;
  for (const AxisFeedback& a : pins.feedback.axis) all_enabled = all_enabled && a.enabled;
  if (!all_enabled) {
    // Free arms move while the drives come up: follow them, so that enabling does not jolt.
    const Result<Vec3> p = kin_.forward(pins.alpha_rad);
    if (p.ok()) hold_at(*p);
    (void)check(supervisor_.check_enabling(++enabling_ticks_), pins);  // a stop is all there is to do
    return;
  }
  // Every drive holds: move to the motion's start along a straight segment.
  const Vec3 start = start_point();
  const Result<Segment> seg =
      Segment::make(plan_.hold_p_m, start, config_.approach_speed_m_s, config_.approach_accel_m_s2);
  if (!seg.ok()) {
    hold_at(start);  // standing on it already (a segment of zero length)
    enter(SequencerMode::kHolding);
    return;
  }
  plan_ = ReferencePlan{};
  plan_.kind = ReferenceKind::kApproach;
  plan_.approach = *seg;
  plan_.start_tick = pins.tick + 1;
  enter(SequencerMode::kApproach);
}

void Sequencer::on_approach(TickSignals& pins) {
  // The approach is supervised like the motion itself.
  if (check(supervisor_.check_tracking(pins.alpha_d_rad, pins.alpha_rad), pins)) return;
  if (pins.path_time_s >= plan_.approach.duration_s()) {
    hold_at(plan_.approach.end());
    enter(SequencerMode::kHolding);
  }
}

void Sequencer::on_holding(TickSignals& pins) {
  if (check(supervisor_.check_tracking(pins.alpha_d_rad, pins.alpha_rad), pins)) return;
  if (elapsed_s() < config_.enable_settle_s) return;
  const Result<Vec3> p = kin_.forward(pins.alpha_rad);
  if (!p.ok() || (*p - start_point()).norm() > config_.start_tolerance_m) {
    request_stop(StopReason::kStartMismatch, 0, pins);
    return;
  }
  plan_ = ReferencePlan{};
  plan_.kind = targets_ ? ReferenceKind::kTargets : ReferenceKind::kMotion;
  plan_.hold_p_m = ready_;
  plan_.start_tick = pins.tick + 1;
  plan_.origin_tick = pins.tick + 1;  // the target clock's 0 (the controller sets the plan's path now)
  enter(SequencerMode::kMotion);
}

void Sequencer::on_motion(TickSignals& pins) {
  if (check(supervisor_.check_tracking(pins.alpha_d_rad, pins.alpha_rad), pins)) return;
  if (targets_) {
    // Taking targets until told to finish; then done once the plan in force has come to rest.
    if (finish_targets_ && plan_.path != nullptr && pins.path_time_s >= plan_.path->duration_s()) {
      hold_at(ready_);
      enter(SequencerMode::kDone);
    }
    return;
  }
  if (pins.motion_time_s >= motion_->duration_s() + config_.settle_s) {
    hold_at(motion_->end_point());
    enter(SequencerMode::kDone);
  }
}

void Sequencer::on_stopping(TickSignals& pins) {
  const auto next = [this](StopPhase p) {
    phase_ = p;
    mode_ticks_ = 0;
    if (p == StopPhase::kBrake || p == StopPhase::kDisable) plan_ = ReferencePlan{};
  };
  switch (phase_) {
    case StopPhase::kPath:
    case StopPhase::kSettle: {
      // A measured angle (not one carried on over a missing sample) past the joint limits: brake at once.
      if (pins.all_measured && supervisor_.check_joint_limits(pins.alpha_rad).reason != StopReason::kNone) {
        next(StopPhase::kBrake);
      } else if (pins.feedback_verdict.reason == StopReason::kDriveNotFollowing) {
        next(StopPhase::kDisable);  // a drive stopped obeying during the stop: to the brakes, as in request_stop
        pins.counters.stop_may_leave_workspace = true;
      } else if (phase_ == StopPhase::kPath) {
        if (pins.path_at_rest) next(StopPhase::kSettle);
      } else {
        // Disabled once still; after stop_settle_s once nearly still; never
        // while moving (a robot that lags its stop), but after brake_timeout_s at the latest.
        const double rate = pins.alpha_dot_rad_s.cwiseAbs().maxCoeff();
        // An arm without a trusted encoder (carried on at the desired rate) is not seen to be
        // still: its drive's own loop holds it at rest until brake_timeout_s (with the bus off
        // no command reaches the drives: nothing to wait for).
        const bool seen = pins.all_measured || reason_ == StopReason::kBusOff;
        const bool still = seen && rate <= config_.stop_settle_rate_rad_s;
        const bool nearly = seen && rate <= kNearlyStillFactor * config_.stop_settle_rate_rad_s;
        if (still || (nearly && elapsed_s() >= config_.stop_settle_s) || elapsed_s() >= config_.brake_timeout_s) {
          next(StopPhase::kDisable);
        }
      }
      break;
    }
    case StopPhase::kBrake: {
      // The drives' own loops brake the arms to rest; disabled once still, never while moving.
      const bool still =
          pins.all_measured && pins.alpha_dot_rad_s.cwiseAbs().maxCoeff() <= config_.stop_settle_rate_rad_s;
      if (still || elapsed_s() >= config_.brake_timeout_s) next(StopPhase::kDisable);
      break;
    }
    case StopPhase::kDisable:
      if (!pins.enable) {  // this tick's command disabled the drives
        enter(SequencerMode::kStopped);
        phase_ = StopPhase::kNone;
      }
      break;
    case StopPhase::kNone: break;
  }
}

void Sequencer::publish(TickSignals& pins) const {
  pins.mode = mode_;
  pins.stop_phase = phase_;
  pins.state = state();
  pins.plan = plan_;
  DriveOutput out = DriveOutput::kClosedLoop;
  if (mode_ == SequencerMode::kIdle || mode_ == SequencerMode::kStopped || phase_ == StopPhase::kDisable) {
    out = DriveOutput::kDisabled;
  } else if (phase_ == StopPhase::kBrake) {
    out = DriveOutput::kBrake;
  }
  pins.drive_output = out;
  pins.following_path = out == DriveOutput::kClosedLoop && plan_.kind != ReferenceKind::kNone;
  pins.stop_reason = reason_;
  pins.stop_arm = arm_;
}

const char* to_string(ResetState s) {
  switch (s) {
    case ResetState::kNone: return "none";
    case ResetState::kResetting: return "resetting";
    case ResetState::kRecovered: return "recovered";
    case ResetState::kFailed: return "failed";
  }
  return "unknown";
}

Result<void> Sequencer::check_approach(const Vec3& from_m) const {
  const Vec3 to = start_point();
  // Where the robot stands may lie in the stop's margin outside the workspace
  // box: the line back must be reachable with every joint within its limits.
  for (int k = 0; k <= kApproachCheckPoints; ++k) {
    const Vec3 p = from_m + (to - from_m) * (static_cast<double>(k) / kApproachCheckPoints);
    const Result<Vec3> alpha = kin_.inverse(p);
    const Result<void> limits = alpha.ok() ? kin_.check_joint_limits(*alpha) : Result<void>{};
    if (!alpha.ok() || !limits.ok()) {
      const Error& e = alpha.ok() ? limits.error() : alpha.error();
      return make_error(
          Status::kOutsideWorkspace,
          "no straight approach from (%.3f, %.3f, %.3f) m to the motion's start: %s at (%.3f, %.3f, %.3f) m",
          from_m.x(), from_m.y(), from_m.z(), e.context[0] != '\0' ? e.context.data() : e.what, p.x(), p.y(), p.z());
    }
  }
  return {};
}

Result<void> Sequencer::request_reset(const TickSignals& pins) {
  if (motion_ == nullptr && !targets_) return make_error(Status::kNotReady, "reset refused: no motion loaded");
  if (mode_ != SequencerMode::kStopped) {
    return make_error(Status::kNotReady, "reset refused: the robot is not stopped (mode %s)", to_string(mode_));
  }
  if (reset_.state == ResetState::kResetting) return make_error(Status::kNotReady, "reset refused: a reset is running");
  for (int i = 0; i < kNumArms; ++i) {
    const AxisFeedback& a = pins.feedback.axis[static_cast<std::size_t>(i)];
    const std::uint32_t silent = silent_ticks_[static_cast<std::size_t>(i)];
    if (a.fault != DriveFault::kNone && silent > config_.supervision.feedback_timeout_ticks) {
      Error e = make_error(Status::kUnavailable, "reset refused: drive %d reports %s and sent no feedback for %u ticks",
                           i + 1, to_string(a.fault), static_cast<unsigned>(silent));
      e.arm = static_cast<std::int16_t>(a.fault == DriveFault::kBusOff ? 0 : i + 1);
      return e;
    }
  }
  const Result<Vec3> p = kin_.forward(pins.alpha_rad);
  if (!p.ok()) return make_error(Status::kOutsideWorkspace, "reset refused: the arm angles give no platform position");
  const Result<void> approach = check_approach(*p);
  if (!approach.ok()) return with_context(approach.error(), "reset refused");
  reset_.state = ResetState::kResetting;
  reset_.arm = 0;
  reset_.fault = DriveFault::kNone;
  reset_.ticks = 0;
  reset_ticks_ = 0;
  clean_ticks_ = 0;
  return {};
}

namespace {
constexpr std::uint32_t kSilentMax = 0xFFFFFFFFU;
}  // namespace

void Sequencer::note_feedback(const TickSignals& pins) {
  for (std::size_t i = 0; i < kNumArms; ++i) {
    std::uint32_t& n = silent_ticks_[i];
    n = pins.feedback.axis[i].fresh ? 0U : (n < kSilentMax ? n + 1U : n);
  }
}

void Sequencer::finish_reset(TickSignals& pins, const Vec3& p_m) {
  pins.fault_reset = false;
  reset_.state = ResetState::kRecovered;
  reset_.ticks = reset_ticks_;
  ++reset_.resets;
  reason_ = StopReason::kNone;
  arm_ = 0;
  phase_ = StopPhase::kNone;
  supervisor_.reset();
  idle_wait_ticks_ = 0;
  enabling_ticks_ = 0;
  hold_at(p_m);  // enable holding where the robot stands; on_enabling then plans the approach
  enter(SequencerMode::kEnabling);
}

void Sequencer::on_stopped(TickSignals& pins) {
  if (reset_.state != ResetState::kResetting) {
    pins.fault_reset = false;
    return;
  }
  pins.fault_reset = true;
  ++reset_ticks_;
  std::int16_t arm = -1;
  DriveFault fault = DriveFault::kNone;
  for (int i = 0; i < kNumArms && arm < 0; ++i) {
    const DriveFault f = pins.feedback.axis[static_cast<std::size_t>(i)].fault;
    if (f != DriveFault::kNone) {
      arm = static_cast<std::int16_t>(f == DriveFault::kBusOff ? 0 : i + 1);
      fault = f;
    }
  }
  clean_ticks_ = arm < 0 ? clean_ticks_ + 1 : 0;
  if (clean_ticks_ >= kResetCleanTicks && pins.have_feedback) {
    const Result<Vec3> p = kin_.forward(pins.alpha_rad);
    if (p.ok()) {
      finish_reset(pins, *p);
      return;
    }
  }
  if (static_cast<double>(reset_ticks_) * period_ >= kResetTimeout_s) {
    pins.fault_reset = false;
    reset_.state = ResetState::kFailed;
    reset_.arm = arm < 0 ? std::int16_t{0} : arm;
    reset_.fault = fault;
    reset_.ticks = reset_ticks_;
  }
}

}  // namespace robotenis
