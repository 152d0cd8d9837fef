#include "controller/controller.hpp"

namespace robotenis {
namespace {

constexpr std::uint64_t kNsPerUs = 1000U;
// An arrival time within this of a tick's motion time is reached at that tick.
constexpr double kArrivalEpsilon_s = 1e-9;

std::uint64_t tick_time_us(const TickContext& tick) { return tick.tick * (tick.period_ns / kNsPerUs); }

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

const char* to_string(SequencerMode m) {
  switch (m) {
    case SequencerMode::kIdle: return "idle";
    case SequencerMode::kEnabling: return "enabling";
    case SequencerMode::kApproach: return "approach";
    case SequencerMode::kHolding: return "holding";
    case SequencerMode::kMotion: return "motion";
    case SequencerMode::kDone: return "done";
    case SequencerMode::kStopping: return "stopping";
    case SequencerMode::kStopped: return "stopped";
  }
  return "unknown";
}

Result<void> Controller::configure(const RobotParams& params, const ControllerConfig& config, DrivePort& drives) {
  ROBOTENIS_TRY(validate(params));
  ROBOTENIS_TRY(validate(config));
  ROBOTENIS_ASSIGN_OR_RETURN(law_, ControlLaw::make(config.gains, params.drive));
  if (config.refuse_unstable_gains) {
    ROBOTENIS_ASSIGN_OR_RETURN(const LoopStability loop, make_loop_stability(params, config.loop_robustness));
    ROBOTENIS_TRY(loop.check(config.gains));
  }
  const double period = params.control_period_s;
  params_ = params;
  torque_margin_ = config.torque_margin;
  estimator_ = FeedbackEstimator(period, params.drive, config.supervision);
  trajectory_ = ReferenceGenerator(period, config.feedforward_lead_periods * period, config.stop_decel_m_s2);
  dynamics_ = JointReference(params, config.model);
  gear_ = GearCompliance(params.drive.gear_stiffness_Nm_per_rad, period);
  drive_integral_ =
      DriveIntegral(params.drive.velocity_integral_gain_Nm_per_rad, period, config.feedforward_lead_periods);
  sequencer_ = Sequencer(params, config);
  planner_ = TargetPlanner(params, config.targets);
  pending_ = Pending{};
  drives_ = &drives;
  motion_ = nullptr;
  pins_ = TickSignals{};
  snapshot_ = TelemetryRecord{};
  configured_ = true;
  return {};
}

Result<void> Controller::load_motion(const MotionPath& motion) {
  if (!configured_) return Error{Status::kNotReady, 0, "controller is not configured"};
  if (state() != ControllerState::kIdle) return Error{Status::kNotReady, 0, "a motion can only be loaded while idle"};
  motion_ = nullptr;
  trajectory_.set_motion(nullptr);
  sequencer_.set_motion(nullptr);
  MotionCheckOptions check;
  check.torque_margin = torque_margin_;
  ROBOTENIS_TRY(validate_path(motion, DeltaKinematics(params_), check));
  motion_ = &motion;
  trajectory_.set_motion(motion_);
  sequencer_.set_motion(motion_);
  return {};
}

Status Controller::start() { return configured_ ? sequencer_.request_start() : Status::kNotReady; }

Result<void> Controller::start_targets(const Vec3& ready_m) {
  if (!configured_) return Error{Status::kNotReady, 0, "controller is not configured"};
  if (state() != ControllerState::kIdle) return Error{Status::kNotReady, 0, "targets can only be started while idle"};
  const Result<Vec3> alpha = DeltaKinematics(params_).inverse_checked(ready_m);
  if (!alpha.ok()) return with_context(alpha.error(), "ready point");
  motion_ = nullptr;
  trajectory_.set_motion(nullptr);
  sequencer_.set_motion(nullptr);
  ready_ = ready_m;
  finishing_targets_ = false;
  pending_ = Pending{};
  return sequencer_.request_start_targets(ready_m);
}

void Controller::finish_targets() {
  finishing_targets_ = true;
  sequencer_.finish_targets();
}

void Controller::request_stop(StopReason reason) { sequencer_.request_stop(reason, 0, pins_); }

Result<void> Controller::reset() {
  if (!configured_) return Error{Status::kNotReady, 0, "controller is not configured"};
  return sequencer_.request_reset(pins_);
}

Status Controller::add_tasks(Scheduler& s) {
  struct Entry {
    const char* name;
    TaskFn fn;
  };
  // One trampoline per task; the member function is chosen at compile time.
  static constexpr Entry kTasks[] = {
      {"read", [](void* c, const TickContext& t) { return static_cast<Controller*>(c)->task_read(t); }},
      {"trajectory", [](void* c, const TickContext& t) { return static_cast<Controller*>(c)->task_trajectory(t); }},
      {"dynamics", [](void* c, const TickContext& t) { return static_cast<Controller*>(c)->task_dynamics(t); }},
      {"control", [](void* c, const TickContext& t) { return static_cast<Controller*>(c)->task_control(t); }},
      {"write", [](void* c, const TickContext& t) { return static_cast<Controller*>(c)->task_write(t); }},
      {"supervision", [](void* c, const TickContext& t) { return static_cast<Controller*>(c)->task_supervision(t); }},
      {"targets", [](void* c, const TickContext& t) { return static_cast<Controller*>(c)->task_targets(t); }},
      {"telemetry", [](void* c, const TickContext& t) { return static_cast<Controller*>(c)->task_telemetry(t); }},
  };
  for (const Entry& e : kTasks) {
    const Result<std::size_t> r = s.add_task(e.name, e.fn, this);
    if (!r.ok()) return r.status();
  }
  return Status::kOk;
}

Status Controller::task_read(const TickContext& tick) {
  pins_.tick = tick.tick;
  pins_.tick_time_us = tick.time_ns / kNsPerUs;
  if (drives_ == nullptr) return Status::kNotReady;
  const Status st = drives_->read(tick_time_us(tick), pins_.feedback);
  estimator_.update(pins_);
  return st;
}

Status Controller::task_trajectory(const TickContext&) {
  trajectory_.update(pins_);
  return Status::kOk;
}

Status Controller::task_dynamics(const TickContext&) { return dynamics_.update(pins_); }

Status Controller::task_control(const TickContext&) {
  pins_.clamped = {};
  pins_.enable = pins_.drive_output != DriveOutput::kDisabled;
  if (drive_integral_.active()) {
    std::array<bool, kNumArms> up{};
    for (std::size_t i = 0; i < kNumArms; ++i) up[i] = pins_.feedback.axis[i].enabled;
    drive_integral_.update(up, pins_.alpha_rad, pins_.alpha_dot_rad_s);
  }
  if (pins_.drive_output != DriveOutput::kClosedLoop) {
    pins_.velocity_ref_rad_s = Vec3::Zero();  // disabled, or braking: the drives' loops hold zero
    drive_integral_.sent(pins_.velocity_ref_rad_s);
    gear_.update(false, pins_.tau_d_Nm);
    return Status::kOk;
  }
  ControlInput in;
  in.alpha_d_rad = pins_.alpha_d_rad;
  in.alpha_dot_d_rad_s = pins_.alpha_dot_d_at_estimate_rad_s;
  in.alpha_dot_ff_rad_s = pins_.alpha_dot_d_rad_s;
  // A PI drive's integral delivers part of the torque: the feed-forward asks for the rest.
  in.tau_d_Nm = drive_integral_.active() ? Vec3(pins_.tau_d_Nm - drive_integral_.torque_Nm()) : pins_.tau_d_Nm;
  in.alpha_rad = pins_.alpha_rad;
  in.alpha_dot_rad_s = pins_.alpha_dot_rad_s;
  if (gear_.active()) {
    // The motor's reference: the arm's plus the gear's wind-up under the feed-forward torque.
    gear_.update(true, pins_.tau_d_Nm);
    in.alpha_d_rad += gear_.windup_rad();
    in.alpha_dot_d_rad_s += gear_.windup_rate_rad_s();
    in.alpha_dot_ff_rad_s += gear_.windup_rate_rad_s();
  }
  const ControlOutput out = law_.update(in);
  pins_.velocity_ref_rad_s = out.velocity_ref_rad_s;
  drive_integral_.sent(pins_.velocity_ref_rad_s);
  pins_.clamped = out.clamped;
  for (std::size_t i = 0; i < kNumArms; ++i) pins_.counters.clamped_ticks[i] += out.clamped[i] ? 1U : 0U;
  return Status::kOk;
}

Status Controller::task_write(const TickContext& tick) {
  if (drives_ == nullptr) return Status::kNotReady;
  DriveCommand cmd;
  for (int i = 0; i < kNumArms; ++i) cmd.velocity_rad_s[static_cast<std::size_t>(i)] = pins_.velocity_ref_rad_s[i];
  cmd.enable = pins_.enable;
  cmd.fault_reset = pins_.fault_reset && !pins_.enable;
  const Status st = drives_->write(tick_time_us(tick), cmd);
  if (st != Status::kOk) ++pins_.counters.write_failures;
  return st;
}

Status Controller::task_supervision(const TickContext&) {
  sequencer_.update(pins_);
  return Status::kOk;
}

void Controller::decide(std::uint32_t id, TargetVerdict verdict, TargetRejection reason) {
  TargetEvent e;
  e.id = id;
  e.verdict = verdict;
  e.reason = reason;
  e.tick = pins_.tick;
  e.motion_time_s = planner_.motion_time_s(pins_.tick);
  (void)target_events_.push(e);  // a full queue counts the refusal (target_events().refused())
}

void Controller::take_target(const TargetRequest& target) {
  const bool flying = pins_.mode == SequencerMode::kMotion && pins_.plan.kind == ReferenceKind::kTargets &&
                      pins_.plan.path != nullptr && !pins_.plan.stop;
  if (!flying || finishing_targets_) {
    decide(target.id, TargetVerdict::kRejected, TargetRejection::kNotReady);
    return;
  }
  const TargetRejection r = planner_.plan(target, pins_.tick);
  if (r != TargetRejection::kNone) {
    decide(target.id, TargetVerdict::kRejected, r);  // the plan in force goes on
    return;
  }
  if (pending_.active) decide(pending_.id, TargetVerdict::kSuperseded, TargetRejection::kNone);
  pending_ = Pending{true, target.id, target.t_arrive_s};
  sequencer_.set_target_path(&planner_.in_force(), planner_.in_force_start_tick(), pins_);
  decide(target.id, TargetVerdict::kAccepted, TargetRejection::kNone);
}

Status Controller::task_targets(const TickContext&) {
  const bool targets = pins_.mode == SequencerMode::kMotion && pins_.plan.kind == ReferenceKind::kTargets;
  if (targets && pins_.plan.path == nullptr) {
    // The first tick ready: the plan in force rests at the ready point, the motion clock starts.
    planner_.begin(ready_, pins_.plan.origin_tick);
    pending_ = Pending{};
    sequencer_.set_target_path(&planner_.in_force(), planner_.in_force_start_tick(), pins_);
  }
  if (!targets) pending_.active = false;  // stopped, or done: it will not arrive as planned
  if (pending_.active && planner_.motion_time_s(pins_.tick) >= pending_.t_arrive_s - kArrivalEpsilon_s) {
    decide(pending_.id, TargetVerdict::kMet, TargetRejection::kNone);
    pending_.active = false;
  }
  // Newest wins: of the targets waiting, only the last one is planned (one plan a
  // tick, bounded); those before it are superseded without being planned.
  TargetRequest newest;
  TargetRequest next;
  bool have = false;
  while (target_inbox_.pop(next)) {
    if (have) decide(newest.id, TargetVerdict::kSuperseded, TargetRejection::kNone);
    newest = next;
    have = true;
  }
  if (have) take_target(newest);
  return Status::kOk;
}

Status Controller::task_telemetry(const TickContext&) {
  ControllerTelemetry& t = snapshot_.telemetry;
  t.tick = pins_.tick;
  t.motion_time_s = pins_.motion_time_s;
  t.state = pins_.state;
  t.mode = pins_.mode;
  t.stop_phase = pins_.stop_phase;
  t.stop_reason = pins_.stop_reason;
  t.stop_arm = pins_.stop_arm;
  t.segment = pins_.segment;
  t.desired = pins_.desired;
  t.alpha_d_rad = pins_.alpha_d_rad;
  t.alpha_dot_d_rad_s = pins_.alpha_dot_d_rad_s;
  t.tau_d_Nm = pins_.tau_d_Nm;
  t.alpha_rad = pins_.alpha_rad;
  t.alpha_dot_rad_s = pins_.alpha_dot_rad_s;
  t.velocity_ref_rad_s = pins_.velocity_ref_rad_s;
  t.enable = pins_.enable;
  snapshot_.counters = pins_.counters;
  return telemetry_buffer_.push(snapshot_) ? Status::kOk : Status::kCapacityExceeded;  // a drop is counted by the ring
}

}  // namespace robotenis
