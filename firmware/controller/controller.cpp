#include "controller/controller.hpp"

#include <cmath>

namespace robotenis {
namespace {

std::uint64_t tick_time_us(const TickContext& tick) { return tick.tick * (tick.period_ns / 1000U); }

}  // namespace

const char* to_string(ControllerState s) {
  switch (s) {
    case ControllerState::kIdle: return "idle";
    case ControllerState::kEnabling: return "enabling";
    case ControllerState::kRunning: return "running";
    case ControllerState::kDone: return "done";
    case ControllerState::kStopping: return "stopping";
    case ControllerState::kStopped: return "stopped";
  }
  return "unknown";
}

Result<void> Controller::configure(const RobotParams& params, const ControllerConfig& config, DrivePort& drives) {
  const Error pe = validate(params);
  if (pe.code != Status::kOk) return pe;
  if (!std::isfinite(config.feedforward_lead_periods) || config.feedforward_lead_periods < 0.0 ||
      config.feedforward_lead_periods > 10.0) {
    return Error{Status::kInvalidArgument, 0, "feed-forward lead must be in [0, 10] control periods",
                 config.feedforward_lead_periods, 10.0};
  }
  if (!std::isfinite(config.approach_rate_rad_s) || config.approach_rate_rad_s < 0.01 ||
      config.approach_rate_rad_s > 5.0) {
    return Error{Status::kInvalidArgument, 0, "approach rate must be in [0.01, 5] rad/s", config.approach_rate_rad_s, 5.0};
  }
  if (!std::isfinite(config.start_timeout_s) || config.start_timeout_s <= 0.0 || config.start_timeout_s > 60.0) {
    return Error{Status::kInvalidArgument, 0, "start timeout must be in (0, 60] s", config.start_timeout_s, 60.0};
  }
  if (!std::isfinite(config.stop_decel_rad_s2) || config.stop_decel_rad_s2 <= 0.0) {
    return Error{Status::kInvalidArgument, 0, "stop deceleration must be > 0 [rad/s^2]", config.stop_decel_rad_s2, 0.0};
  }
  if (!std::isfinite(config.enable_settle_s) || config.enable_settle_s < 0.0 || config.enable_settle_s > 10.0) {
    return Error{Status::kInvalidArgument, 0, "enable settle time must be in [0, 10] s", config.enable_settle_s, 10.0};
  }
  if (!std::isfinite(config.start_tolerance_m) || !std::isfinite(config.approach_tolerance_m) ||
      config.start_tolerance_m <= 0.0 || config.approach_tolerance_m < config.start_tolerance_m) {
    return Error{Status::kInvalidArgument, 0, "start tolerances must satisfy 0 < start <= approach [m]",
                 config.start_tolerance_m, config.approach_tolerance_m};
  }
  if (!std::isfinite(config.settle_s) || config.settle_s < 0.0) {
    return Error{Status::kInvalidArgument, 0, "settle time must be >= 0 [s]", config.settle_s, 0.0};
  }
  ControlGains gains = config.gains;
  gains.velocity_gain_Nms_per_rad = params.drive.velocity_gain_Nms_per_rad;
  gains.velocity_limit_rad_s = params.drive.velocity_limit_rad_s;
  const Result<ControlLaw> law = ControlLaw::make(gains);
  if (!law.ok()) return law.error();
  params_ = params;
  config_ = config;
  config_.gains = gains;
  kin_ = DeltaKinematics(params);
  dyn_ = InverseDynamics(params, config.model);
  law_ = *law;
  supervisor_ = Supervisor(config.supervision, params.limits);
  drives_ = &drives;
  motion_ = nullptr;
  telemetry_ = ControllerTelemetry{};
  counters_ = ControllerCounters{};
  have_previous_ = false;
  ticks_since_fresh_ = {};
  idle_wait_ticks_ = 0;
  segment_hint_ = 0;
  start_requested_ = false;
  configured_ = true;
  return Error{};
}

Result<void> Controller::load_motion(const Motion& motion) {
  if (!configured_) return Error{Status::kNotReady, 0, "controller is not configured"};
  if (state() != ControllerState::kIdle) return Error{Status::kNotReady, 0, "a motion can only be loaded while idle"};
  const Error e = validate_motion(motion, kin_);
  if (e.code != Status::kOk) {
    motion_ = nullptr;
    return e;
  }
  motion_ = &motion;
  return Error{};
}

Status Controller::start() {
  if (!configured_ || motion_ == nullptr || state() != ControllerState::kIdle) return Status::kNotReady;
  start_requested_ = true;
  return Status::kOk;
}

void Controller::request_stop(StopReason reason) { enter_stop(reason, 0); }

void Controller::enter_stop(StopReason reason, std::int16_t arm) {
  switch (state()) {
    case ControllerState::kEnabling:
      if (enabled_ticks_ == 0) {
        // Not every drive holds yet: nothing to ramp down, and no drive may come up now.
        telemetry_.velocity_ref_rad_s = Vec3::Zero();
        telemetry_.enable = false;
        telemetry_.state = ControllerState::kStopped;
      } else {
        telemetry_.state = ControllerState::kStopping;
      }
      break;
    case ControllerState::kRunning:
    case ControllerState::kDone:
      telemetry_.state = ControllerState::kStopping;
      break;
    case ControllerState::kIdle:
      telemetry_.state = ControllerState::kStopped;
      break;
    case ControllerState::kStopping:
    case ControllerState::kStopped:
      return;  // the first reason stands
  }
  start_requested_ = false;
  telemetry_.stop_reason = reason;
  telemetry_.stop_arm = arm;
}

Status Controller::add_tasks(Scheduler& s) {
  struct Entry {
    const char* name;
    Status (Controller::*fn)(const TickContext&);
  };
  static constexpr Entry kTasks[] = {
      {"read", &Controller::task_read},         {"trajectory", &Controller::task_trajectory},
      {"dynamics", &Controller::task_dynamics}, {"control", &Controller::task_control},
      {"write", &Controller::task_write},       {"supervision", &Controller::task_supervision},
      {"telemetry", &Controller::task_telemetry},
  };
  // One trampoline per task; the member pointer is chosen at compile time.
  static constexpr TaskFn kFns[] = {
      [](void* c, const TickContext& t) { return (static_cast<Controller*>(c)->*kTasks[0].fn)(t); },
      [](void* c, const TickContext& t) { return (static_cast<Controller*>(c)->*kTasks[1].fn)(t); },
      [](void* c, const TickContext& t) { return (static_cast<Controller*>(c)->*kTasks[2].fn)(t); },
      [](void* c, const TickContext& t) { return (static_cast<Controller*>(c)->*kTasks[3].fn)(t); },
      [](void* c, const TickContext& t) { return (static_cast<Controller*>(c)->*kTasks[4].fn)(t); },
      [](void* c, const TickContext& t) { return (static_cast<Controller*>(c)->*kTasks[5].fn)(t); },
      [](void* c, const TickContext& t) { return (static_cast<Controller*>(c)->*kTasks[6].fn)(t); },
  };
  static_assert(sizeof kTasks / sizeof kTasks[0] == sizeof kFns / sizeof kFns[0], "one trampoline per task");
  for (std::size_t i = 0; i < sizeof kTasks / sizeof kTasks[0]; ++i) {
    const Result<std::size_t> r = s.add_task(kTasks[i].name, kFns[i], this);
    if (!r.ok()) return r.status();
  }
  return Status::kOk;
}

Status Controller::task_read(const TickContext& tick) {
  telemetry_.tick = tick.tick;
  if (drives_ == nullptr) return Status::kNotReady;
  const Status st = drives_->read(tick_time_us(tick), feedback_);
  bool all_fresh = true;
  for (int i = 0; i < kNumArms; ++i) {
    const auto k = static_cast<std::size_t>(i);
    const AxisFeedback& a = feedback_.axis[k];
    ++ticks_since_fresh_[k];
    if (a.fresh && std::isfinite(a.position_rad)) {
      // The rate over the whole gap since the last sample, however many ticks it spans.
      if (have_previous_) {
        telemetry_.alpha_dot_rad_s[i] =
            (a.position_rad - last_fresh_alpha_rad_[i]) / (static_cast<double>(ticks_since_fresh_[k]) * period_s());
      }
      telemetry_.alpha_rad[i] = a.position_rad;
      last_fresh_alpha_rad_[i] = a.position_rad;
      ticks_since_fresh_[k] = 0;
    } else {
      // A missing sample: carry the angle on (the supervisor stops the robot if
      // samples stay missing). Following a motion, at the rate the motion asks
      // for over the last tick, which a tracking robot has; else at the last rate.
      all_fresh = false;
      ++counters_.stale_feedback;
      const double rate =
          state() == ControllerState::kRunning ? rate_over_next_tick_[i] : telemetry_.alpha_dot_rad_s[i];
      telemetry_.alpha_rad[i] += rate * period_s();
      telemetry_.alpha_dot_rad_s[i] = rate;
    }
  }
  have_previous_ = have_previous_ || all_fresh;
  return st;
}

Status Controller::task_trajectory(const TickContext& tick) {
  if (state() == ControllerState::kRunning && motion_ != nullptr) {
    const double t = static_cast<double>(tick.tick - start_tick_) * period_s();
    telemetry_.motion_time_s = t;
    segment_hint_ = motion_->segment_at(t, segment_hint_);
    telemetry_.segment = t <= motion_->duration_s() ? segment_hint_ + 1 : 0;
    telemetry_.desired = motion_->eval(t, segment_hint_);
    lead_sample_ = motion_->eval(t + config_.feedforward_lead_periods * period_s(), segment_hint_);
  } else {
    telemetry_.segment = 0;
  }
  return Status::kOk;
}

Status Controller::task_dynamics(const TickContext&) {
  if (state() != ControllerState::kRunning) {
    // Holding (or idle, or approaching the start): the static torque of the held pose.
    telemetry_.alpha_d_rad = hold_alpha_rad_;
    telemetry_.alpha_dot_d_rad_s = hold_rate_rad_s_;
    alpha_dot_d_at_estimate_ = Vec3::Zero();
    telemetry_.tau_d_Nm = hold_tau_Nm_;
    return Status::kOk;
  }
  const CartesianSample& now = telemetry_.desired;
  const Result<JointMotion> joint = kin_.inverse_motion(now.p_m, now.v_m_s, now.a_m_s2);
  const Result<JointMotion> lead = kin_.inverse_motion(lead_sample_.p_m, lead_sample_.v_m_s, lead_sample_.a_m_s2);
  if (!joint.ok() || !lead.ok()) {
    ++counters_.kinematics_failures;  // cannot happen on a validated motion; stop if it does
    enter_stop(StopReason::kJointLimit, joint.ok() ? lead.error().arm : joint.error().arm);
    return Status::kUnreachable;
  }
  const Result<DynamicsResult> d =
      dyn_.compute(kin_.pose_terms(lead_sample_.p_m, lead->alpha_rad), *lead, lead_sample_.v_m_s, lead_sample_.a_m_s2);
  telemetry_.alpha_d_rad = joint->alpha_rad;
  // The rate estimate is the mean over the last tick, i.e. half a tick old.
  alpha_dot_d_at_estimate_ = joint->alpha_dot_rad_s - 0.5 * period_s() * joint->alpha_ddot_rad_s2;
  // ... and the desired rate over the coming tick, for carrying on a missing sample.
  rate_over_next_tick_ = joint->alpha_dot_rad_s + 0.5 * period_s() * joint->alpha_ddot_rad_s2;
  telemetry_.alpha_dot_d_rad_s = lead->alpha_dot_rad_s;
  if (d.ok()) {
    telemetry_.tau_d_Nm = d->tau_Nm;
  } else {
    ++counters_.dynamics_failures;  // keep the last torque for this tick
  }
  return d.status();
}

Status Controller::task_control(const TickContext&) {
  switch (state()) {
    case ControllerState::kIdle:
    case ControllerState::kStopped:
      telemetry_.velocity_ref_rad_s = Vec3::Zero();
      telemetry_.enable = false;
      return Status::kOk;
    case ControllerState::kStopping: {
      // Decelerate every axis's reference to zero; then disable.
      const double step = config_.stop_decel_rad_s2 * period_s();
      bool all_zero = true;
      for (int i = 0; i < kNumArms; ++i) {
        double& v = telemetry_.velocity_ref_rad_s[i];
        v = std::fabs(v) <= step ? 0.0 : v - std::copysign(step, v);
        all_zero = all_zero && v == 0.0;
      }
      telemetry_.enable = !all_zero;
      if (all_zero) telemetry_.state = ControllerState::kStopped;
      return Status::kOk;
    }
    case ControllerState::kEnabling:
    case ControllerState::kRunning:
    case ControllerState::kDone:
      break;
  }
  ControlInput in;
  in.alpha_d_rad = telemetry_.alpha_d_rad;
  in.alpha_dot_d_rad_s = alpha_dot_d_at_estimate_;
  in.alpha_dot_ff_rad_s = telemetry_.alpha_dot_d_rad_s;
  in.tau_d_Nm = telemetry_.tau_d_Nm;
  in.alpha_rad = telemetry_.alpha_rad;
  in.alpha_dot_rad_s = telemetry_.alpha_dot_rad_s;
  const ControlOutput out = law_.update(in);
  telemetry_.velocity_ref_rad_s = out.velocity_ref_rad_s;
  for (std::size_t i = 0; i < kNumArms; ++i) counters_.clamped_ticks[i] += out.clamped[i] ? 1U : 0U;
  telemetry_.enable = true;
  return Status::kOk;
}

Status Controller::task_write(const TickContext& tick) {
  if (drives_ == nullptr) return Status::kNotReady;
  DriveCommand cmd;
  for (int i = 0; i < kNumArms; ++i) cmd.velocity_rad_s[static_cast<std::size_t>(i)] = telemetry_.velocity_ref_rad_s[i];
  cmd.enable = telemetry_.enable;
  const Status st = drives_->write(tick_time_us(tick), cmd);
  if (st != Status::kOk) ++counters_.write_failures;
  return st;
}

Status Controller::task_telemetry(const TickContext&) {
  TelemetryRecord r;
  r.telemetry = telemetry_;
  r.counters = counters_;
  return telemetry_buffer_.push(r) ? Status::kOk : Status::kCapacityExceeded;  // a drop is counted by the ring
}

Status Controller::task_supervision(const TickContext& tick) {
  const ControllerState s = state();
  const bool expect_enabled = s == ControllerState::kRunning || s == ControllerState::kDone;
  const SupervisorVerdict fb = supervisor_.check_feedback(feedback_, expect_enabled);
  const bool active = s == ControllerState::kEnabling || s == ControllerState::kRunning || s == ControllerState::kDone;
  if (active && fb.reason != StopReason::kNone) {
    enter_stop(fb.reason, fb.arm);
    return Status::kOk;
  }
  switch (s) {
    case ControllerState::kIdle: {
      if (!start_requested_) break;
      // A drive that reports a fault is never enabled.
      for (int i = 0; i < kNumArms; ++i) {
        const DriveFault f = feedback_.axis[static_cast<std::size_t>(i)].fault;
        if (f != DriveFault::kNone) {
          enter_stop(stop_reason_of(f), f == DriveFault::kBusOff ? 0 : static_cast<std::int16_t>(i + 1));
          return Status::kOk;
        }
      }
      if (have_previous_ && fb.reason != StopReason::kNone) {
        enter_stop(fb.reason, fb.arm);  // an axis fell silent again before anything was enabled
        break;
      }
      if (!have_previous_) {
        // Waiting for the drives' first feedback (a CAN bus takes ~20 ticks to come up).
        if (static_cast<double>(++idle_wait_ticks_) * period_s() > config_.start_timeout_s) {
          enter_stop(StopReason::kFeedbackLost, 0);
        }
        break;
      }
      // The robot must stand near the motion's start before anything is enabled.
      const Vec3 start = motion_->segment(0).start();
      const Result<Vec3> p = kin_.forward(telemetry_.alpha_rad);
      if (!p.ok() || (*p - start).norm() > config_.approach_tolerance_m) {
        enter_stop(StopReason::kStartMismatch, 0);  // from idle: stopped, never enabled
        break;
      }
      // Enable holding where the robot stands, with the static torque of the start.
      const Result<Vec3> a = kin_.inverse(start);
      const Result<DynamicsResult> d = dyn_.compute(kin_, start, Vec3::Zero(), Vec3::Zero());
      approach_to_rad_ = a.ok() ? *a : telemetry_.alpha_rad;
      hold_alpha_rad_ = telemetry_.alpha_rad;
      hold_rate_rad_s_ = Vec3::Zero();
      hold_tau_Nm_ = d.ok() ? d->tau_Nm : Vec3::Zero();
      enabling_ticks_ = 0;
      enabled_ticks_ = 0;
      telemetry_.state = ControllerState::kEnabling;
      break;
    }
    case ControllerState::kEnabling: {
      bool all_enabled = true;
      for (const AxisFeedback& a : feedback_.axis) all_enabled = all_enabled && a.enabled;
      if (!all_enabled) {
        // Free arms move while the drives come up: follow them, so that enabling does not jolt.
        enabled_ticks_ = 0;
        hold_alpha_rad_ = telemetry_.alpha_rad;
        const SupervisorVerdict v = supervisor_.check_enabling(++enabling_ticks_);
        if (v.reason != StopReason::kNone) enter_stop(v.reason, v.arm);
        break;
      }
      if (enabled_ticks_ > 0) {
        // Holding and approaching are supervised like the motion itself.
        const SupervisorVerdict v = supervisor_.check_tracking(hold_alpha_rad_, telemetry_.alpha_rad);
        if (v.reason != StopReason::kNone) {
          enter_stop(v.reason, v.arm);
          break;
        }
      }
      if (++enabled_ticks_ == 1) {
        // Every drive holds: now move to the motion's start at the approach rate.
        approach_from_rad_ = telemetry_.alpha_rad;
        const double dist = (approach_to_rad_ - approach_from_rad_).cwiseAbs().maxCoeff();
        approach_ticks_ = static_cast<std::uint32_t>(std::ceil(dist / (config_.approach_rate_rad_s * period_s()))) + 1U;
      }
      if (enabled_ticks_ <= approach_ticks_) {
        const double u = static_cast<double>(enabled_ticks_) / static_cast<double>(approach_ticks_);
        hold_alpha_rad_ = approach_from_rad_ + u * (approach_to_rad_ - approach_from_rad_);
        hold_rate_rad_s_ = enabled_ticks_ < approach_ticks_
                               ? Vec3((approach_to_rad_ - approach_from_rad_) / (approach_ticks_ * period_s()))
                               : Vec3::Zero();
        break;
      }
      hold_rate_rad_s_ = Vec3::Zero();
      if (static_cast<double>(enabled_ticks_ - approach_ticks_) * period_s() < config_.enable_settle_s) break;
      const Result<Vec3> p = kin_.forward(telemetry_.alpha_rad);
      const Vec3 start = motion_->segment(0).start();
      if (!p.ok() || (*p - start).norm() > config_.start_tolerance_m) {
        enter_stop(StopReason::kStartMismatch, 0);
        break;
      }
      start_tick_ = tick.tick + 1;
      segment_hint_ = 0;
      telemetry_.state = ControllerState::kRunning;
      break;
    }
    case ControllerState::kRunning: {
      const SupervisorVerdict v = supervisor_.check_tracking(telemetry_.alpha_d_rad, telemetry_.alpha_rad);
      if (v.reason != StopReason::kNone) {
        enter_stop(v.reason, v.arm);
        break;
      }
      if (telemetry_.motion_time_s >= motion_->duration_s() + config_.settle_s) {
        const Vec3 end = motion_->segment(motion_->segment_count() - 1).end();
        const Result<Vec3> a = kin_.inverse(end);
        const Result<DynamicsResult> d = dyn_.compute(kin_, end, Vec3::Zero(), Vec3::Zero());
        hold_alpha_rad_ = a.ok() ? *a : telemetry_.alpha_rad;
        hold_tau_Nm_ = d.ok() ? d->tau_Nm : hold_tau_Nm_;
        telemetry_.state = ControllerState::kDone;
      }
      break;
    }
    case ControllerState::kStopping: {
      // The ramp is open loop; should it carry an arm past its limits (a measured
      // angle, not one carried on over a missing sample), brake at once: every
      // reference to zero, which the drives' velocity loops hold until disabled.
      bool measured = true;
      for (std::uint32_t n : ticks_since_fresh_) measured = measured && n == 0;
      const SupervisorVerdict v = supervisor_.check_tracking(telemetry_.alpha_rad, telemetry_.alpha_rad);
      if (measured && v.reason == StopReason::kJointLimit) telemetry_.velocity_ref_rad_s = Vec3::Zero();
      break;
    }
    case ControllerState::kDone:
    case ControllerState::kStopped:
      break;
  }
  return Status::kOk;
}

}  // namespace robotenis
