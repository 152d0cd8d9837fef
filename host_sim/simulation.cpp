#include "host_sim/simulation.hpp"

#include <sys/stat.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <limits>
#include <memory>

#include "host_sim/fault_matrix.hpp"
#include "system/controller_stack.hpp"

namespace robotenis::host_sim {
namespace {

std::array<double, 3> arr(const Eigen::Vector3d& v) { return {v.x(), v.y(), v.z()}; }

/// The scheduler's clock in the simulation: the simulated time of the tick,
/// plus the wall time spent since the tick began. Tick intervals are then the
/// control period exactly (lock step with the plant), while the execution
/// times of the tasks, and so the overruns, are real measurements.
class LockstepClock final : public Clock {
 public:
  explicit LockstepClock(const Clock* wall) : wall_(wall) {}
  void begin_tick(std::uint64_t sim_ns) {
    sim_ns_ = sim_ns;
    wall_origin_ns_ = wall_now();
  }

 private:
  std::uint64_t wall_now() const { return wall_ != nullptr ? wall_->now_ns() : 0; }
  std::uint64_t DoNowNs() const override { return sim_ns_ + (wall_now() - wall_origin_ns_); }
  const Clock* wall_;
  std::uint64_t sim_ns_ = 0;
  std::uint64_t wall_origin_ns_ = 0;
};

/// The position error over the motion and per segment (sizes fixed before the loop).
class Tracking {
 public:
  explicit Tracking(int segments)
      : segments_(static_cast<std::size_t>(segments)), sq_(segments_.size(), 0.0), n_(segments_.size(), 0) {}

  void add(int segment, double err_mm) {
    const auto s = static_cast<std::size_t>(segment - 1);
    segments_[s].max_mm = std::max(segments_[s].max_mm, err_mm);
    sq_[s] += err_mm * err_mm;
    ++n_[s];
    max_mm_ = std::max(max_mm_, err_mm);
    total_sq_ += err_mm * err_mm;
    ++total_n_;
  }

  void report(SimSummary& s) {
    s.max_position_error_mm = max_mm_;
    s.rms_position_error_mm = rms(total_sq_, total_n_);
    for (std::size_t k = 0; k < segments_.size(); ++k) segments_[k].rms_mm = rms(sq_[k], n_[k]);
    s.segments = segments_;
  }

 private:
  static double rms(double sq, std::uint64_t n) { return n > 0 ? std::sqrt(sq / static_cast<double>(n)) : 0.0; }
  std::vector<SegmentError> segments_;
  std::vector<double> sq_;
  std::vector<std::uint64_t> n_;
  double max_mm_ = 0.0;
  double total_sq_ = 0.0;
  std::uint64_t total_n_ = 0;
};

/// The largest distance of `p` outside the workspace box. [m]
double outside_box_m(const Limits& l, const Vec3& p) {
  double sq = 0.0;
  for (int k = 0; k < 3; ++k) {
    const auto i = static_cast<std::size_t>(k);
    const double d = std::max({0.0, l.workspace_min_m[i] - p(k), p(k) - l.workspace_max_m[i]});
    sq += d * d;
  }
  return std::sqrt(sq);
}

/// What a stop did, tick by tick, from the plant's truth. The platform's
/// motion is measured by its displacement from one tick to the next (a held
/// brake stops it even though the integrator's velocity is kept).
class StopTracker {
 public:
  void observe(std::uint64_t tick, double period, const Limits& limits, const ControllerTelemetry& tm,
               const PlantTruth& truth, bool all_disabled) {
    r_.workspace_excursion_mm = std::max(r_.workspace_excursion_mm, 1000.0 * outside_box_m(limits, truth.p_m));
    for (double a : truth.alpha_rad) {
      r_.joint_excursion_rad = std::max({r_.joint_excursion_rad, limits.joint_min_rad - a, a - limits.joint_max_rad});
    }
    const double moved_m = have_prev_ ? (truth.p_m - prev_p_).norm() : 0.0;
    prev_p_ = truth.p_m;
    have_prev_ = true;
    if (!r_.detected && (tm.state == ControllerState::kStopping || tm.state == ControllerState::kStopped)) {
      r_.detected = true;
      r_.detected_tick = tick;
      r_.speed_at_detection_mps = truth.v_mps.norm();
      moving_tick_ = tick;
    }
    if (!r_.detected) return;
    if (all_disabled && !disabled_seen_) {
      disabled_seen_ = true;
      r_.speed_at_disable_mps = truth.v_mps.norm();  // what the brakes had to hold (or the arms were left with)
    }
    for (double t : truth.drive_torque_Nm) r_.peak_stop_torque_Nm = std::max(r_.peak_stop_torque_Nm, std::fabs(t));
    if (tick > r_.detected_tick) distance_m_ += moved_m;
    if (moved_m >= kStandstillMps * period) {
      moving_tick_ = tick;  // the platform moved over the tick before this one
      r_.stop_distance_mm = 1000.0 * distance_m_;
    }
    last_tick_ = tick;
  }

  bool detected() const { return r_.detected; }
  std::uint64_t detected_tick() const { return r_.detected_tick; }
  /// The platform has not moved for `ticks` ticks since the stop began.
  bool still_for(std::uint64_t ticks) const { return r_.detected && last_tick_ >= moving_tick_ + ticks; }

  void injected(std::uint64_t tick) {
    r_.fault_injected = true;
    r_.injection_tick = tick;
  }

  StopReport report(double period, bool completed, bool drives_disabled) {
    r_.limit_touched = r_.workspace_excursion_mm > 0.0 || r_.joint_excursion_rad > 0.0;
    if (r_.detected) {
      r_.standstill = still_for(kStillTicks);
      const std::uint64_t end = r_.standstill ? moving_tick_ : last_tick_;
      r_.stop_time_s = static_cast<double>(end - r_.detected_tick) * period;
      if (!r_.standstill) r_.stop_distance_mm = 1000.0 * distance_m_;
    }
    r_.why = verdict(completed, drives_disabled);
    r_.outcome = !r_.why.empty() ? "uncontrolled" : (completed ? "continued" : "controlled_stop");
    return r_;
  }

  /// Ticks without motion that make a standstill.
  static constexpr std::uint64_t kStillTicks = 10;

 private:
  /// Why the run is uncontrolled, or "".
  std::string verdict(bool completed, bool drives_disabled) const {
    char why[160];
    if (r_.limit_touched) {
      (void)std::snprintf(why, sizeof why, "limit touched: %.1f mm outside the workspace, %.2f deg past a joint limit",
                          r_.workspace_excursion_mm, r_.joint_excursion_rad * 180.0 / 3.14159265358979323846);
      return why;
    }
    if (completed) return "";
    if (!r_.detected) return "the run timed out without a stop";
    if (!drives_disabled) return "a drive was still enabled at the end";
    if (r_.speed_at_disable_mps > kDisableSpeedMps) {
      (void)std::snprintf(why, sizeof why, "the drives were disabled with the platform at %.3f m/s",
                          r_.speed_at_disable_mps);
      return why;
    }
    if (!r_.standstill) return "the platform was still moving at the end";
    return "";
  }

  StopReport r_{};
  Vec3 prev_p_ = Vec3::Zero();
  bool have_prev_ = false;
  bool disabled_seen_ = false;
  double distance_m_ = 0.0;
  std::uint64_t moving_tick_ = 0, last_tick_ = 0;
};

LogRow log_row(std::uint64_t tick, double period, bool flying, const ControllerTelemetry& tm, const PlantTruth& truth) {
  LogRow r{};
  r.t_s = static_cast<double>(tick) * period;
  r.motion_time_s = tm.motion_time_s;
  r.state = static_cast<std::uint8_t>(tm.state);
  r.segment = static_cast<std::uint8_t>(flying ? tm.segment : 0);
  r.p_d_m = arr(flying ? tm.desired.p_m : truth.p_m);
  r.p_m = arr(truth.p_m);
  r.v_m_s = arr(truth.v_mps);
  r.a_m_s2 = arr(truth.a_mps2);
  r.alpha_d_rad = arr(tm.alpha_d_rad);
  r.alpha_rad = arr(tm.alpha_rad);
  r.alpha_dot_rad_s = arr(tm.alpha_dot_rad_s);
  r.alpha_dot_d_rad_s = arr(tm.alpha_dot_d_rad_s);
  r.alpha_dot_true_rad_s = truth.alpha_dot_rad_s;
  r.tau_d_Nm = arr(tm.tau_d_Nm);
  r.velocity_ref_rad_s = arr(tm.velocity_ref_rad_s);
  r.drive_torque_Nm = truth.drive_torque_Nm;
  return r;
}

/// The replay of a target stream: each target into the inbox at its t_send on
/// the motion clock, the controller's decisions read back, each met target's
/// arrival measured on the plant (its truth interpolated to t_arrive between
/// the two ticks around it, cubic Hermite in position and velocity).
class TargetReplay final : public TargetSource {
 public:
  /// No target is sent from `stop_s` on (the motion clock): a stream that stops.
  TargetReplay(const std::vector<SimTarget>& targets, double period, double stop_s)
      : targets_(targets), outcomes_(targets.size()), period_(period), stop_s_(stop_s) {
    for (TargetOutcome& o : outcomes_) o.status = "pending";
  }

  /// Before the tick: what is due by its motion time into the inbox.
  void before_tick(const TickView& view, Controller& controller) override {
    now_s_ = view.motion_time_s;
    if (!view.ready) return;
    while (next_ < targets_.size() && targets_[next_].t_send_s <= now_s_ + kTimeEpsilon_s) {
      if (targets_[next_].t_send_s >= stop_s_) {
        outcomes_[next_].status = "unsent";  // the stream stopped before it
        outcomes_[next_].reason = "the stream stopped";
      } else if (!controller.target_inbox().push(targets_[next_].request)) {
        decide(next_, "rejected", to_string(TargetRejection::kQueueFull), now_s_);
      }
      ++next_;
    }
  }

  /// After the tick: the decisions taken, into the outcomes and the log row.
  void after_tick(const TickView& view, const ControllerTelemetry& tm, Controller& controller, LogRow* row) override {
    (void)tm;
    const PlantTruth& truth = view.truth;
    TargetEvent e;
    while (controller.target_events().pop(e)) {
      if (e.id < 1 || e.id > outcomes_.size()) continue;
      const std::size_t i = e.id - 1;
      if (row != nullptr && (row->target_verdict == 0 || e.verdict != TargetVerdict::kSuperseded)) {
        row->target_id = e.id;
        row->target_verdict = static_cast<std::uint8_t>(1 + static_cast<int>(e.verdict));
        row->target_reason = static_cast<std::uint8_t>(e.reason);
      }
      switch (e.verdict) {
        case TargetVerdict::kAccepted: decide(i, "accepted", "", e.motion_time_s); break;
        case TargetVerdict::kRejected: decide(i, "rejected", to_string(e.reason), e.motion_time_s); break;
        case TargetVerdict::kSuperseded:
          outcomes_[i].status = "superseded";
          last_s_ = std::max(last_s_, e.motion_time_s);
          break;
        case TargetVerdict::kMet: arrived(i, truth); break;
      }
    }
    prev_p_ = truth.p_m;
    prev_v_ = truth.v_mps;
  }

  /// Every target sent and settled, and 1 s past the last arrival or rejection.
  bool over() const override {
    if (next_ < targets_.size()) return false;
    for (const TargetOutcome& o : outcomes_) {
      if (o.status == "pending" || o.status == "accepted") return false;
    }
    return now_s_ >= last_s_ + kAfterLast_s - kTimeEpsilon_s;
  }

  /// The latest motion time the stream needs.
  double horizon_s() const override {
    double t = 0.0;
    for (const SimTarget& x : targets_) t = std::max({t, x.t_send_s, x.request.t_arrive_s});
    return t + kAfterLast_s;
  }

  void report(SimSummary& s) override {
    for (TargetOutcome& o : outcomes_) {
      if (o.status == "pending") {
        o.status = "rejected";  // never sent, or never decided: the run had stopped taking targets
        o.reason = to_string(TargetRejection::kNotReady);
      }
      s.targets_met += o.status == "met" ? 1U : 0U;
      s.targets_rejected += o.status == "rejected" ? 1U : 0U;
      s.targets_superseded += o.status == "superseded" ? 1U : 0U;
    }
    s.targets = outcomes_;
  }

  static constexpr double kAfterLast_s = 1.0;

 private:
  static constexpr double kTimeEpsilon_s = 1e-9;

  void decide(std::size_t i, const char* status, const char* reason, double at_s) {
    outcomes_[i].status = status;
    outcomes_[i].reason = reason;
    outcomes_[i].decided_at_s = at_s;
    last_s_ = std::max(last_s_, at_s);
  }

  void arrived(std::size_t i, const PlantTruth& truth) {
    const TargetRequest& r = targets_[i].request;
    // The met tick's motion time t1 is the first at or after t_arrive; the tick before is at t1 - period.
    const double t1 = std::ceil(r.t_arrive_s / period_ - kTimeEpsilon_s) * period_;
    const double u = std::clamp(1.0 - (t1 - r.t_arrive_s) / period_, 0.0, 1.0);
    const double h = period_;
    const double u2 = u * u;
    const double u3 = u2 * u;
    const Vec3 p = (2 * u3 - 3 * u2 + 1) * prev_p_ + (u3 - 2 * u2 + u) * h * prev_v_ + (-2 * u3 + 3 * u2) * truth.p_m +
                   (u3 - u2) * h * truth.v_mps;
    const Vec3 v = (6 * u2 - 6 * u) / h * prev_p_ + (3 * u2 - 4 * u + 1) * prev_v_ + (-6 * u2 + 6 * u) / h * truth.p_m +
                   (3 * u2 - 2 * u) * truth.v_mps;
    TargetOutcome& o = outcomes_[i];
    o.status = "met";
    o.arrival_position_error_mm = 1000.0 * (p - r.p_m).norm();
    o.arrival_velocity_error_mps = (v - r.v_m_s).norm();
    last_s_ = std::max(last_s_, r.t_arrive_s);
  }

  const std::vector<SimTarget>& targets_;
  std::vector<TargetOutcome> outcomes_;
  double period_;
  double stop_s_;
  double now_s_ = 0.0;
  std::size_t next_ = 0;
  double last_s_ = 0.0;
  Vec3 prev_p_ = Vec3::Zero();
  Vec3 prev_v_ = Vec3::Zero();
};

/// One run: the simulated robot, the controller stack on it, and the loop.
/// A motion (`motion`), or a target stream (`replay`, from `ready_m`).
class Run {
 public:
  Run(const RobotParams& params, const MotionPath& motion, const SimOptions& options)
      : params_(params),
        motion_(&motion),
        options_(options),
        clock_(options.wall_clock),
        tracking_(motion.segment_count()) {}
  Run(const RobotParams& params, const Vec3& ready_m, TargetSource& source, const SimOptions& options)
      : params_(params),
        ready_(ready_m),
        options_(options),
        clock_(options.wall_clock),
        tracking_(kTargetPlanPieces),
        source_(&source) {}

  /// Builds and starts everything; a rejected motion never enables the drives.
  Result<void> build() {
    const Vec3 start = motion_ != nullptr ? motion_->start_point() : ready_;
    ROBOTENIS_ASSIGN_OR_RETURN(robot_, SimulatedRobot::make(params_, options_.plant, start, options_.bus));
    stack_ = std::make_unique<ControllerStack>();
    const RobotParams& model = options_.model_robot ? *options_.model_robot : params_;
    ROBOTENIS_TRY(stack_->assemble(model, options_.controller, robot_->port(), clock_));
    if (motion_ == nullptr) {
      ROBOTENIS_TRY(source_->attach(*stack_));
      return stack_->start_targets(ready_);
    }
    ROBOTENIS_TRY(stack_->load_motion(*motion_));
    return stack_->start();
  }

  void fly(SimSummary& summary, std::vector<LogRow>* log);
  void report(SimSummary& summary);

 private:
  void observe(std::uint64_t tick, SimSummary& summary, std::vector<LogRow>* log);
  TickView view(std::uint64_t tick) const {
    const bool ready = ready_seen_ && tick >= origin_tick_;
    const double t = ready ? static_cast<double>(tick - origin_tick_) * params_.control_period_s : 0.0;
    return TickView{tick, static_cast<double>(tick) * params_.control_period_s, ready, t, robot_->plant().truth()};
  }
  void note_instants(std::uint64_t tick, const ControllerTelemetry& tm, const PlantTruth& truth,
                     const SimSummary& summary);

  const RobotParams& params_;
  const MotionPath* motion_ = nullptr;
  Vec3 ready_ = Vec3::Zero();
  const SimOptions& options_;
  LockstepClock clock_;
  Tracking tracking_;
  std::unique_ptr<SimulatedRobot> robot_;
  std::unique_ptr<ControllerStack> stack_;
  TargetSource* source_ = nullptr;
  // The target mode's motion clock: it starts at the tick after the one whose telemetry first shows the mode flying.
  bool ready_seen_ = false;
  std::uint64_t origin_tick_ = 0;
  bool finishing_ = false;
  StopTracker stop_;
  RunInstants instants_{};
  double peak_motion_torque_ = 0.0;
  bool seen_enabling_ = false, seen_approach_ = false, seen_motion_ = false;
  std::uint64_t ticks_ = 0;
  std::uint64_t wall_start_ns_ = 0, wall_end_ns_ = 0;
};

void Run::fly(SimSummary& summary, std::vector<LogRow>* log) {
  const double period = params_.control_period_s;
  // The target mode: the stream's last time, plus the time to get ready.
  constexpr double kReadyAllowance_s = 2.0;
  const double length_s = motion_ != nullptr ? motion_->duration_s() : source_->horizon_s() + kReadyAllowance_s;
  const auto max_ticks = static_cast<std::uint64_t>(
      std::ceil((length_s + options_.controller.settle_s + options_.timeout_margin_s) / period));
  const std::uint64_t period_ns = stack_->period_ns();
  const std::uint64_t period_us = period_ns / 1000U;
  const bool faulty = options_.fault.kind != BusFault::Kind::kNone && robot_->over_can();
  const auto fault_tick = static_cast<std::uint64_t>(std::llround(options_.fault.at_s / period));
  const bool overrun = faulty && options_.fault.kind == BusFault::Kind::kTickOverrun;
  const bool operator_stop = options_.operator_stop_at_s >= 0.0;
  const auto stop_tick = static_cast<std::uint64_t>(std::llround(std::max(0.0, options_.operator_stop_at_s) / period));
  const auto window_ticks = static_cast<std::uint64_t>(std::ceil(options_.stop_window_s / period));
  if (log != nullptr) {
    log->clear();
    log->reserve(static_cast<std::size_t>(max_ticks) + 1);
  }
  const Clock* wall = options_.wall_clock;
  if (options_.on_loop_start) options_.on_loop_start();
  wall_start_ns_ = wall != nullptr ? wall->now_ns() : 0;
  std::uint64_t tick = 0;
  // After a stop the run goes on until the platform stands still (the
  // controller idle): what the plant does once the drives are off is measured too.
  for (; tick < max_ticks; ++tick) {
    const ControllerState state = stack_->controller().state();
    if (state == ControllerState::kDone) break;
    if (state == ControllerState::kStopped && stop_.still_for(StopTracker::kStillTicks)) break;
    if (stop_.detected() && tick > stop_.detected_tick() + window_ticks) break;
    clock_.begin_tick(tick * period_ns);
    robot_->begin_tick(tick * period_us);
    if (faulty && tick == fault_tick) {
      robot_->inject(options_.fault, params_);
      stop_.injected(tick);
    }
    if (operator_stop && tick == stop_tick) stack_->controller().request_stop(StopReason::kOperatorStop);
    if (source_ != nullptr) {
      source_->before_tick(view(tick), stack_->controller());
      if (!finishing_ && source_->over()) {
        stack_->controller().finish_targets();
        finishing_ = true;
      }
    }
    // A late tick: the controller does not run for kOverrunPeriods periods, the plant and the drives do.
    const bool late = overrun && tick >= fault_tick && tick < fault_tick + kOverrunPeriods;
    // Task failures are counted in the scheduler's statistics; the tick itself cannot fail once started.
    if (!late) (void)stack_->tick();  // read -> trajectory -> dynamics -> control -> write -> supervision -> telemetry
    robot_->sample_load();
    observe(tick, summary, log);
    robot_->advance(tick * period_us);  // the plant integrates this period with the command now due
  }
  wall_end_ns_ = wall != nullptr ? wall->now_ns() : 0;
  if (options_.on_loop_end) options_.on_loop_end();
  ticks_ = tick;
}

void Run::observe(std::uint64_t tick, SimSummary& summary, std::vector<LogRow>* log) {
  Controller& controller = stack_->controller();
  // This tick's record, as the telemetry task published it.
  TelemetryRecord record;
  if (!controller.telemetry_buffer().pop(record)) record.telemetry = controller.telemetry();
  const ControllerTelemetry& tm = record.telemetry;
  const PlantTruth& truth = robot_->plant().truth();  // the state at this tick's start
  // The tick on which the sequencer switches to kRunning has not planned yet: segment 0.
  const bool flying = tm.state == ControllerState::kRunning && tm.segment > 0;
  if (flying) {
    tracking_.add(tm.segment, 1000.0 * (truth.p_m - tm.desired.p_m).norm());
    summary.peak_speed_mps = std::max(summary.peak_speed_mps, truth.v_mps.norm());
    // In the robot's own g: 10 g is 10 x params.inertia.gravity_mps2, as --amax 98.1 means.
    summary.peak_accel_g = std::max(summary.peak_accel_g, truth.a_mps2.norm() / params_.inertia.gravity_mps2);
  }
  for (std::size_t i = 0; i < 3; ++i) {
    const double torque = std::fabs(truth.drive_torque_Nm[i]);
    summary.peak_torque_Nm[i] = std::max(summary.peak_torque_Nm[i], torque);
    if (tm.state == ControllerState::kEnabling) {
      summary.peak_enabling_torque_Nm = std::max(summary.peak_enabling_torque_Nm, torque);
    }
  }
  note_instants(tick, tm, truth, summary);
  stop_.observe(tick, params_.control_period_s, params_.limits, tm, truth, robot_->all_disabled());
  LogRow row = log_row(tick, params_.control_period_s, flying, tm, truth);
  if (source_ != nullptr) {
    if (!ready_seen_ && tm.mode == SequencerMode::kMotion) {
      ready_seen_ = true;
      origin_tick_ = tick + 1;
    }
    source_->after_tick(view(tick), tm, controller, &row);
  }
  if (log != nullptr) log->push_back(row);  // reserved: no allocation
}

void Run::note_instants(std::uint64_t tick, const ControllerTelemetry& tm, const PlantTruth& truth,
                        const SimSummary& summary) {
  if (!seen_enabling_ && tm.mode == SequencerMode::kEnabling) {
    seen_enabling_ = true;
    instants_.enabling_tick = tick;
  }
  if (!seen_approach_ && tm.mode == SequencerMode::kApproach) {
    seen_approach_ = true;
    instants_.approach_tick = tick;
  }
  if (tm.mode != SequencerMode::kMotion) return;
  if (!seen_motion_) {
    seen_motion_ = true;
    instants_.motion_tick = tick;
  }
  instants_.motion_end_tick = tick;
  if (truth.v_mps.norm() >= summary.peak_speed_mps) instants_.peak_speed_tick = tick;
  for (double t : truth.drive_torque_Nm) {
    if (std::fabs(t) > peak_motion_torque_) {
      peak_motion_torque_ = std::fabs(t);
      instants_.peak_torque_tick = tick;
    }
  }
}

void Run::report(SimSummary& summary) {
  const Controller& controller = stack_->controller();
  const Scheduler& scheduler = stack_->scheduler();
  summary.ticks = ticks_;
  summary.simulated_s = static_cast<double>(ticks_) * params_.control_period_s;
  summary.wall_s = static_cast<double>(wall_end_ns_ - wall_start_ns_) * 1e-9;
  summary.realtime_factor = summary.wall_s > 0.0 ? summary.simulated_s / summary.wall_s : 0.0;
  tracking_.report(summary);
  summary.saturated_ticks = robot_->plant().stats().torque_saturated_ticks;
  summary.clamped_ticks = controller.counters().clamped_ticks;
  summary.overruns = scheduler.stats().overruns;
  for (std::size_t i = 0; i < scheduler.task_count(); ++i) {
    const TaskStats* ts = scheduler.task_stats(i);
    summary.tasks.push_back({scheduler.task_name(i), static_cast<double>(ts->exec.min_ns) / 1000.0,
                             static_cast<double>(ts->exec.mean_ns()) / 1000.0,
                             static_cast<double>(ts->exec.max_ns) / 1000.0});
  }
  if (robot_->over_can()) {
    summary.bus = "can";
    summary.can = robot_->bus_report();
  }
  const ControllerTelemetry& tm = controller.telemetry();
  summary.completed = tm.state == ControllerState::kDone;
  summary.drives_disabled_at_end = robot_->all_disabled();
  if (!summary.completed) {
    summary.stop_reason = tm.stop_reason != StopReason::kNone ? to_string(tm.stop_reason) : "timed out";
    if (tm.stop_arm != 0) summary.stop_reason += " (arm " + std::to_string(tm.stop_arm) + ")";
  }
  summary.instants = instants_;
  if (source_ != nullptr) {
    source_->report(summary);
    summary.motion_duration_s = tm.motion_time_s;
    for (std::size_t i = 0; i < scheduler.task_count(); ++i) {
      if (std::string(scheduler.task_name(i)) == "targets") {
        summary.replan_us_max = static_cast<double>(scheduler.task_stats(i)->exec.max_ns) / 1000.0;
      }
    }
  }
  summary.stop = stop_.report(params_.control_period_s, summary.completed, summary.drives_disabled_at_end);
  summary.stop.drive_states = robot_->drive_states();
  const Vec3& p_end = robot_->plant().truth().p_m;
  summary.stop.final_p_m = {p_end.x(), p_end.y(), p_end.z()};
  summary.stop.reason = uncontrolled_reason(options_.fault.kind, summary.stop);
}

}  // namespace

Result<void> run_simulation(const RobotParams& params, const MotionPath& motion, const SimOptions& options,
                            SimSummary& summary, std::vector<LogRow>* log) {
  summary = SimSummary{};
  summary.control = to_string(options.controller.gains.form);
  summary.kp_per_s = options.controller.gains.kp_per_s;
  summary.kd = options.controller.gains.kd;
  summary.model = to_string(options.controller.model);
  summary.motion_duration_s = motion.duration_s();
  summary.period_s = params.control_period_s;
  if (motion.segment_count() < 1) return make_error(Status::kInvalidArgument, "the motion has no segment");
  // Everything is built and allocated here, before the first tick.
  auto run = std::make_unique<Run>(params, motion, options);
  ROBOTENIS_TRY(run->build());
  run->fly(summary, log);
  run->report(summary);
  return {};
}

Result<void> run_target_simulation(const RobotParams& params, const Vec3& ready_m, TargetSource& source,
                                   const SimOptions& options, SimSummary& summary, std::vector<LogRow>* log) {
  summary = SimSummary{};
  summary.control = to_string(options.controller.gains.form);
  summary.kp_per_s = options.controller.gains.kp_per_s;
  summary.kd = options.controller.gains.kd;
  summary.model = to_string(options.controller.model);
  summary.period_s = params.control_period_s;
  auto run = std::make_unique<Run>(params, ready_m, source, options);
  ROBOTENIS_TRY(run->build());
  run->fly(summary, log);
  run->report(summary);
  return {};
}

Result<void> run_target_simulation(const RobotParams& params, const Vec3& ready_m,
                                   const std::vector<SimTarget>& targets, const SimOptions& options,
                                   SimSummary& summary, std::vector<LogRow>* log) {
  if (targets.empty()) {
    summary = SimSummary{};
    return make_error(Status::kInvalidArgument, "the target stream is empty");
  }
  const bool stream_stops = options.fault.kind == BusFault::Kind::kTargetStreamStop;
  TargetReplay replay(targets, params.control_period_s,
                      stream_stops ? options.fault.at_s : std::numeric_limits<double>::infinity());
  return run_target_simulation(params, ready_m, replay, options, summary, log);
}

bool replaceable_file(const std::string& path) {
  struct stat st {};
  if (::lstat(path.c_str(), &st) != 0) return errno == ENOENT;
  return S_ISREG(st.st_mode);  // not a symbolic link (/dev/stdout), a device or a pipe
}

Result<void> write_file_whole(const std::string& path, const std::function<void(FILE*)>& write) {
  const std::string tmp = replaceable_file(path) ? path + ".tmp" : path;
  FILE* f = std::fopen(tmp.c_str(), "w");
  if (f == nullptr) return make_error(Status::kIoError, "cannot write '%s'", path.c_str());
  write(f);
  const bool ok = std::ferror(f) == 0;
  if (std::fclose(f) != 0 || !ok || (tmp != path && std::rename(tmp.c_str(), path.c_str()) != 0)) {
    if (tmp != path) (void)std::remove(tmp.c_str());
    return make_error(Status::kIoError, "cannot write '%s'", path.c_str());
  }
  return {};
}

Result<void> write_log_csv(const std::string& path, const std::vector<LogRow>& log, bool targets) {
  return write_file_whole(path, [&log, targets](FILE* f) {
    std::fputs(
        "t,motion_t,state,segment,xd,yd,zd,x,y,z,vx,vy,vz,ax,ay,az,alpha_d1,alpha_d2,alpha_d3,alpha1,alpha2,alpha3,"
        "alpha_dot1,alpha_dot2,alpha_dot3,alpha_dot_d1,alpha_dot_d2,alpha_dot_d3,alpha_dot_true1,alpha_dot_true2,"
        "alpha_dot_true3,tau_d1,tau_d2,tau_d3,vel_ref1,vel_ref2,vel_ref3,torque1,torque2,torque3",
        f);
    std::fputs(targets ? ",target_id,target_verdict,target_reason\n" : "\n", f);
    for (const LogRow& r : log) {
      std::fprintf(f, "%.6f,%.6f,%u,%u", r.t_s, r.motion_time_s, r.state, r.segment);
      for (const auto* v :
           {&r.p_d_m, &r.p_m, &r.v_m_s, &r.a_m_s2, &r.alpha_d_rad, &r.alpha_rad, &r.alpha_dot_rad_s,
            &r.alpha_dot_d_rad_s, &r.alpha_dot_true_rad_s, &r.tau_d_Nm, &r.velocity_ref_rad_s, &r.drive_torque_Nm}) {
        std::fprintf(f, ",%.9g,%.9g,%.9g", (*v)[0], (*v)[1], (*v)[2]);
      }
      if (targets) std::fprintf(f, ",%u,%u,%u", r.target_id, r.target_verdict, r.target_reason);
      std::fputc('\n', f);
    }
  });
}

}  // namespace robotenis::host_sim
