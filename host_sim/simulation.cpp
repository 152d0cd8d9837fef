#include "host_sim/simulation.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <memory>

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

/// One run: the simulated robot, the controller stack on it, and the loop.
class Run {
 public:
  Run(const RobotParams& params, const MotionPath& motion, const SimOptions& options)
      : params_(params),
        motion_(motion),
        options_(options),
        clock_(options.wall_clock),
        tracking_(motion.segment_count()) {}

  /// Builds and starts everything; a rejected motion never enables the drives.
  Result<void> build() {
    ROBOTENIS_ASSIGN_OR_RETURN(robot_,
                               SimulatedRobot::make(params_, options_.plant, motion_.start_point(), options_.bus));
    stack_ = std::make_unique<ControllerStack>();
    ROBOTENIS_TRY(stack_->assemble(params_, options_.controller, robot_->port(), clock_));
    ROBOTENIS_TRY(stack_->load_motion(motion_));
    return stack_->start();
  }

  void fly(SimSummary& summary, std::vector<LogRow>* log);
  void report(SimSummary& summary);

 private:
  void observe(std::uint64_t tick, SimSummary& summary, std::vector<LogRow>* log);

  const RobotParams& params_;
  const MotionPath& motion_;
  const SimOptions& options_;
  LockstepClock clock_;
  Tracking tracking_;
  std::unique_ptr<SimulatedRobot> robot_;
  std::unique_ptr<ControllerStack> stack_;
  std::uint64_t ticks_ = 0;
  std::uint64_t wall_start_ns_ = 0, wall_end_ns_ = 0;
};

void Run::fly(SimSummary& summary, std::vector<LogRow>* log) {
  const double period = params_.control_period_s;
  const auto max_ticks = static_cast<std::uint64_t>(
      std::ceil((motion_.duration_s() + options_.controller.settle_s + options_.timeout_margin_s) / period));
  const std::uint64_t period_ns = stack_->period_ns();
  const std::uint64_t period_us = period_ns / 1000U;
  const auto fault_tick = static_cast<std::uint64_t>(std::llround(options_.fault.at_s / period));
  if (log != nullptr) {
    log->clear();
    log->reserve(static_cast<std::size_t>(max_ticks) + 1);
  }
  const Clock* wall = options_.wall_clock;
  if (options_.on_loop_start) options_.on_loop_start();
  wall_start_ns_ = wall != nullptr ? wall->now_ns() : 0;
  std::uint64_t tick = 0;
  for (; tick < max_ticks && !stack_->controller().finished(); ++tick) {
    clock_.begin_tick(tick * period_ns);
    robot_->begin_tick(tick * period_us);
    if (options_.fault.kind != BusFault::Kind::kNone && tick == fault_tick) robot_->inject(options_.fault, params_);
    // Task failures are counted in the scheduler's statistics; the tick itself cannot fail once started.
    (void)stack_->tick();  // read -> trajectory -> dynamics -> control -> write -> supervision -> telemetry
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
  if (log != nullptr)
    log->push_back(log_row(tick, params_.control_period_s, flying, tm, truth));  // reserved: no allocation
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
}

}  // namespace

Result<void> run_simulation(const RobotParams& params, const MotionPath& motion, const SimOptions& options,
                            SimSummary& summary, std::vector<LogRow>* log) {
  summary = SimSummary{};
  summary.control = to_string(options.controller.gains.form);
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

Result<void> write_log_csv(const std::string& path, const std::vector<LogRow>& log) {
  FILE* f = std::fopen(path.c_str(), "w");
  if (f == nullptr) return make_error(Status::kIoError, "cannot write '%s'", path.c_str());
  std::fputs(
      "t,motion_t,state,segment,xd,yd,zd,x,y,z,vx,vy,vz,ax,ay,az,alpha_d1,alpha_d2,alpha_d3,alpha1,alpha2,alpha3,"
      "alpha_dot1,alpha_dot2,alpha_dot3,alpha_dot_d1,alpha_dot_d2,alpha_dot_d3,alpha_dot_true1,alpha_dot_true2,"
      "alpha_dot_true3,tau_d1,tau_d2,tau_d3,vel_ref1,vel_ref2,vel_ref3,torque1,torque2,torque3\n",
      f);
  for (const LogRow& r : log) {
    std::fprintf(f, "%.6f,%.6f,%u,%u", r.t_s, r.motion_time_s, r.state, r.segment);
    for (const auto* v :
         {&r.p_d_m, &r.p_m, &r.v_m_s, &r.a_m_s2, &r.alpha_d_rad, &r.alpha_rad, &r.alpha_dot_rad_s, &r.alpha_dot_d_rad_s,
          &r.alpha_dot_true_rad_s, &r.tau_d_Nm, &r.velocity_ref_rad_s, &r.drive_torque_Nm}) {
      std::fprintf(f, ",%.9g,%.9g,%.9g", (*v)[0], (*v)[1], (*v)[2]);
    }
    std::fputc('\n', f);
  }
  const bool ok = std::ferror(f) == 0;
  if (std::fclose(f) != 0 || !ok) return make_error(Status::kIoError, "cannot write '%s'", path.c_str());
  return {};
}

}  // namespace robotenis::host_sim
