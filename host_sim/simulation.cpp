#include "host_sim/simulation.hpp"

#include <chrono>
#include <cmath>
#include <cstdio>
#include <memory>
#include <sstream>

#include "drivers/can/memory_bus.hpp"
#include "drivers/canopen/cia402_master.hpp"
#include "host_sim/canopen/simulated_drive_bus.hpp"
#include "host_sim/direct_drives.hpp"
#include "platform/linux/monotonic_clock.hpp"
#include "scheduler/scheduler.hpp"

namespace robotenis::host_sim {
namespace {

constexpr double kG = 9.80665;

std::array<double, 3> arr(const Eigen::Vector3d& v) { return {v.x(), v.y(), v.z()}; }

/// The drives between the controller and the plant: in-process, or the whole
/// CAN stack. advance() integrates the plant over one tick.
class SimDrives {
 public:
  SimDrives(Plant& plant, const RobotParams& params, SimBus bus) {
    if (bus == SimBus::kDirect) {
      direct_ = std::make_unique<DirectDrives>(plant);
    } else {
      memory_bus_ = std::make_unique<can::MemoryBus>(64, 64);
      master_endpoint_ = &memory_bus_->attach();
      master_ = std::make_unique<canopen::Cia402Master>(*master_endpoint_);
      nodes_ = std::make_unique<SimulatedDriveBus>(*memory_bus_, plant, params);
      nodes_->set_brakes(true);  // the arms are held while the drives come up, as a robot's brakes hold them
    }
  }
  Result<void> configure(const RobotParams& params) {
    if (master_) return master_->configure(params);
    return {};
  }
  DrivePort& port() {
    if (direct_) return *direct_;
    return *master_;
  }
  void begin_tick(std::uint64_t now_us) {
    if (memory_bus_) memory_bus_->set_time_us(now_us);
  }
  void advance(std::uint64_t now_us) {
    if (direct_) {
      direct_->advance_one_tick();
    } else {
      nodes_->advance_one_tick(now_us);
    }
  }
  void inject(const BusFault& f, const RobotParams& params) {
    if (!memory_bus_ || f.axis < 1 || f.axis > kNumArms) return;
    const std::uint32_t node = params.can.node_ids[static_cast<std::size_t>(f.axis - 1)];
    can::FaultRule rule;
    rule.mask = 0x7FF;
    switch (f.kind) {
      case BusFault::Kind::kNone: return;
      case BusFault::Kind::kHeartbeatStop: rule.id = 0x700 + node; break;
      case BusFault::Kind::kTpdoStop: rule.id = 0x180 + node; break;
      case BusFault::Kind::kCorruptTpdo:
        rule.id = 0x180 + node;
        rule.action = can::FaultAction::kCorruptDlc;
        rule.count = 2;
        break;
      case BusFault::Kind::kEmcy: nodes_->node(f.axis - 1).inject_fault(0x2310); return;  // over-current
      case BusFault::Kind::kBusOff: memory_bus_->force_bus_off(true); return;
    }
    (void)memory_bus_->add_fault(rule);
  }
  /// After the controller's write: this cycle's bus load, once the bus is up.
  void sample_load() {
    if (!master_ || !master_->operational()) return;
    load_sum_ += master_->stats().last_cycle_load;
    ++load_n_;
  }
  void report(SimSummary& s) const {
    if (!master_) return;
    const canopen::MasterStats& m = master_->stats();
    s.bus = "can";
    s.bus_load_percent = load_n_ > 0 ? 100.0 * load_sum_ / static_cast<double>(load_n_) : 0.0;
    s.bus_load_max_percent = 100.0 * m.max_operational_load;
    s.bus_frames_sent = m.frames_sent;
    s.bus_frames_received = m.frames_received;
    // Frames the controller's CAN endpoint refused (bad DLC) and frames the master could not decode.
    s.bus_malformed = m.malformed_frames + master_endpoint_->counters().malformed;
    s.bus_missed_tpdo = m.missed_tpdo;
    s.bus_sdo_transfers = m.sdo_transfers;
  }
  bool all_disabled() const {
    if (direct_) return !direct_->due_command().enable;
    for (int i = 0; i < kNumArms; ++i) {
      if (nodes_->node(i).enabled()) return false;
    }
    return true;
  }

 private:
  std::unique_ptr<DirectDrives> direct_;
  std::unique_ptr<can::MemoryBus> memory_bus_;
  can::MemoryBus::Endpoint* master_endpoint_ = nullptr;
  std::unique_ptr<canopen::Cia402Master> master_;
  std::unique_ptr<SimulatedDriveBus> nodes_;
  double load_sum_ = 0.0;
  std::uint64_t load_n_ = 0;
};

/// The scheduler's clock in the simulation: the simulated time of the tick,
/// plus the real time spent since the tick began. Tick intervals are then the
/// control period exactly (lock step with the plant), while the execution
/// times of the tasks, and so the overruns, are real measurements.
class LockstepClock final : public Clock {
 public:
  void begin_tick(std::uint64_t sim_ns) {
    sim_ns_ = sim_ns;
    host_origin_ns_ = platform::monotonic_now_ns();
  }

 private:
  std::uint64_t DoNowNs() const override { return sim_ns_ + (platform::monotonic_now_ns() - host_origin_ns_); }
  std::uint64_t sim_ns_ = 0;
  std::uint64_t host_origin_ns_ = 0;
};

}  // namespace

bool parse_bus_fault(const std::string& text, BusFault::Kind& out) {
  if (text == "heartbeat") out = BusFault::Kind::kHeartbeatStop;
  else if (text == "tpdo") out = BusFault::Kind::kTpdoStop;
  else if (text == "emcy") out = BusFault::Kind::kEmcy;
  else if (text == "bus-off") out = BusFault::Kind::kBusOff;
  else if (text == "corrupt-tpdo") out = BusFault::Kind::kCorruptTpdo;
  else return false;
  return true;
}

Result<void> run_simulation(const RobotParams& params, const Motion& motion, const SimOptions& options,
                     SimSummary& summary, std::vector<LogRow>* log) {
  summary = SimSummary{};
  summary.control = to_string(options.controller.gains.form);
  summary.model = to_string(options.controller.model);
  summary.motion_duration_s = motion.duration_s();
  summary.period_s = params.control_period_s;

  // Everything is built and allocated here, before the first tick.
  auto plant = std::make_unique<Plant>();
  const Error pe = plant->configure(params, options.plant);
  if (pe.code != Status::kOk) return pe;
  const Error re = plant->reset(motion.segment(0).start());
  if (re.code != Status::kOk) return re;
  auto drives = std::make_unique<SimDrives>(*plant, params, options.bus);
  const Error de = drives->configure(params);
  if (de.code != Status::kOk) return de;
  auto controller = std::make_unique<Controller>();
  const Error ce = controller->configure(params, options.controller, drives->port());
  if (ce.code != Status::kOk) return ce;
  const Error me = controller->load_motion(motion);
  if (me.code != Status::kOk) return me;  // rejected: the drives were never enabled

  LockstepClock clock;
  SchedulerConfig sc;
  sc.period_ns = static_cast<std::uint64_t>(std::llround(params.control_period_s * 1e9));
  auto scheduler = std::make_unique<Scheduler>(clock, sc);
  if (controller->add_tasks(*scheduler) != Status::kOk || scheduler->start() != Status::kOk) {
    return Error{Status::kNotReady, 0, "the scheduler refused the controller's tasks"};
  }
  if (controller->start() != Status::kOk) return Error{Status::kNotReady, 0, "the controller did not start"};

  const double period = params.control_period_s;
  const auto max_ticks = static_cast<std::uint64_t>(
      std::ceil((motion.duration_s() + options.controller.settle_s + options.timeout_margin_s) / period));
  const auto period_us = static_cast<std::uint64_t>(std::llround(period * 1e6));
  const auto fault_tick = static_cast<std::uint64_t>(std::llround(options.fault.at_s / period));
  if (log != nullptr) {
    log->clear();
    log->reserve(static_cast<std::size_t>(max_ticks) + 1);
  }
  const int segments = motion.segment_count();
  std::vector<double> seg_sq(static_cast<std::size_t>(segments), 0.0);
  std::vector<std::uint64_t> seg_n(static_cast<std::size_t>(segments), 0);
  summary.segments.assign(static_cast<std::size_t>(segments), SegmentError{});
  double total_sq = 0.0;
  std::uint64_t total_n = 0;

  const auto wall_start = std::chrono::steady_clock::now();
  std::uint64_t tick = 0;
  for (; tick < max_ticks && !controller->finished(); ++tick) {
    clock.begin_tick(tick * sc.period_ns);
    drives->begin_tick(tick * period_us);
    if (options.fault.kind != BusFault::Kind::kNone && tick == fault_tick) drives->inject(options.fault, params);
    (void)scheduler->tick();  // read -> trajectory -> dynamics -> control -> write -> supervision
    drives->sample_load();
    // This tick's record, as the telemetry task published it.
    TelemetryRecord record;
    if (!controller->telemetry_buffer().pop(record)) record.telemetry = controller->telemetry();
    const ControllerTelemetry& tm = record.telemetry;
    const PlantTruth& truth = plant->truth();  // the state at this tick's start
    // The tick on which supervision switches to kRunning has not planned yet: segment 0.
    const bool flying = tm.state == ControllerState::kRunning && tm.segment > 0;
    if (flying) {
      const double err_mm = 1000.0 * (truth.p_m - tm.desired.p_m).norm();
      const auto s = static_cast<std::size_t>(tm.segment - 1);
      SegmentError& se = summary.segments[s];
      se.max_mm = std::max(se.max_mm, err_mm);
      seg_sq[s] += err_mm * err_mm;
      ++seg_n[s];
      summary.max_position_error_mm = std::max(summary.max_position_error_mm, err_mm);
      total_sq += err_mm * err_mm;
      ++total_n;
      summary.peak_speed_mps = std::max(summary.peak_speed_mps, truth.v_mps.norm());
      summary.peak_accel_g = std::max(summary.peak_accel_g, truth.a_mps2.norm() / kG);
    }
    for (std::size_t i = 0; i < 3; ++i) {
      summary.peak_torque_Nm[i] = std::max(summary.peak_torque_Nm[i], std::fabs(truth.drive_torque_Nm[i]));
      if (tm.state == ControllerState::kEnabling) {
        summary.peak_enabling_torque_Nm = std::max(summary.peak_enabling_torque_Nm, std::fabs(truth.drive_torque_Nm[i]));
      }
    }
    if (log != nullptr) {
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
      log->push_back(r);  // capacity reserved above: no allocation here
    }
    drives->advance(tick * period_us);  // the plant integrates this period with the command now due
  }
  const auto wall_end = std::chrono::steady_clock::now();

  summary.ticks = tick;
  summary.simulated_s = static_cast<double>(tick) * period;
  summary.wall_s = std::chrono::duration<double>(wall_end - wall_start).count();
  summary.realtime_factor = summary.wall_s > 0.0 ? summary.simulated_s / summary.wall_s : 0.0;
  summary.rms_position_error_mm = total_n > 0 ? std::sqrt(total_sq / static_cast<double>(total_n)) : 0.0;
  for (std::size_t s = 0; s < seg_sq.size(); ++s) {
    summary.segments[s].rms_mm = seg_n[s] > 0 ? std::sqrt(seg_sq[s] / static_cast<double>(seg_n[s])) : 0.0;
  }
  summary.saturated_ticks = plant->stats().torque_saturated_ticks;
  summary.clamped_ticks = controller->counters().clamped_ticks;
  summary.overruns = scheduler->stats().overruns;
  for (std::size_t i = 0; i < scheduler->task_count(); ++i) {
    const TaskStats* ts = scheduler->task_stats(i);
    summary.tasks.push_back({scheduler->task_name(i), static_cast<double>(ts->exec.min_ns) / 1000.0,
                             static_cast<double>(ts->exec.mean_ns()) / 1000.0,
                             static_cast<double>(ts->exec.max_ns) / 1000.0});
  }
  drives->report(summary);
  const ControllerTelemetry& tm = controller->telemetry();
  summary.completed = tm.state == ControllerState::kDone;
  summary.drives_disabled_at_end = drives->all_disabled();
  if (!summary.completed) {
    summary.stop_reason = tm.stop_reason != StopReason::kNone ? to_string(tm.stop_reason) : "timed out";
    if (tm.stop_arm != 0) summary.stop_reason += " (arm " + std::to_string(tm.stop_arm) + ")";
  }
  return Error{};
}

bool write_log_csv(const std::string& path, const std::vector<LogRow>& log) {
  FILE* f = std::fopen(path.c_str(), "w");
  if (f == nullptr) return false;
  std::fputs(
      "t,motion_t,state,segment,xd,yd,zd,x,y,z,vx,vy,vz,ax,ay,az,alpha_d1,alpha_d2,alpha_d3,alpha1,alpha2,alpha3,"
      "alpha_dot1,alpha_dot2,alpha_dot3,alpha_dot_d1,alpha_dot_d2,alpha_dot_d3,alpha_dot_true1,alpha_dot_true2,"
      "alpha_dot_true3,tau_d1,tau_d2,tau_d3,vel_ref1,vel_ref2,vel_ref3,torque1,torque2,torque3\n",
      f);
  for (const LogRow& r : log) {
    std::fprintf(f, "%.6f,%.6f,%u,%u", r.t_s, r.motion_time_s, r.state, r.segment);
    for (const auto* v : {&r.p_d_m, &r.p_m, &r.v_m_s, &r.a_m_s2, &r.alpha_d_rad, &r.alpha_rad, &r.alpha_dot_rad_s,
                          &r.alpha_dot_d_rad_s, &r.alpha_dot_true_rad_s, &r.tau_d_Nm, &r.velocity_ref_rad_s,
                          &r.drive_torque_Nm}) {
      std::fprintf(f, ",%.9g,%.9g,%.9g", (*v)[0], (*v)[1], (*v)[2]);
    }
    std::fputc('\n', f);
  }
  const bool ok = std::ferror(f) == 0;
  return std::fclose(f) == 0 && ok;
}

std::string summary_json(const SimSummary& s) {
  std::ostringstream o;
  o.precision(9);
  auto arr3 = [&](const auto& a) {
    o << "[" << a[0] << ", " << a[1] << ", " << a[2] << "]";
  };
  o << "{\"control\": \"" << s.control << "\", \"model\": \"" << s.model << "\", \"completed\": "
    << (s.completed ? "true" : "false") << ", \"stop_reason\": \"" << s.stop_reason << "\""
    << ", \"motion_duration_s\": " << s.motion_duration_s << ", \"max_position_error_mm\": " << s.max_position_error_mm
    << ", \"rms_position_error_mm\": " << s.rms_position_error_mm << ", \"peak_speed_mps\": " << s.peak_speed_mps
    << ", \"peak_accel_g\": " << s.peak_accel_g << ", \"peak_enabling_torque_Nm\": " << s.peak_enabling_torque_Nm
    << ", \"peak_torque_Nm\": ";
  arr3(s.peak_torque_Nm);
  o << ", \"saturated_ticks\": ";
  arr3(s.saturated_ticks);
  o << ", \"velocity_clamped_ticks\": ";
  arr3(s.clamped_ticks);
  o << ", \"overruns\": " << s.overruns << ", \"ticks\": " << s.ticks << ", \"realtime_factor\": " << s.realtime_factor
    << ", \"segments\": [";
  for (std::size_t i = 0; i < s.segments.size(); ++i) {
    o << (i ? ", " : "") << "{\"max_mm\": " << s.segments[i].max_mm << ", \"rms_mm\": " << s.segments[i].rms_mm << "}";
  }
  o << "], \"bus\": \"" << s.bus << "\"";
  if (s.bus == "can") {
    o << ", \"bus_load_percent\": " << s.bus_load_percent << ", \"bus_load_max_percent\": " << s.bus_load_max_percent
      << ", \"bus_frames_sent\": " << s.bus_frames_sent
      << ", \"bus_frames_received\": " << s.bus_frames_received << ", \"bus_malformed_frames\": " << s.bus_malformed
      << ", \"bus_missed_tpdo\": " << s.bus_missed_tpdo << ", \"bus_sdo_transfers\": " << s.bus_sdo_transfers;
  }
  o << ", \"tasks\": [";
  for (std::size_t i = 0; i < s.tasks.size(); ++i) {
    o << (i ? ", " : "") << "{\"name\": \"" << s.tasks[i].name << "\", \"min_us\": " << s.tasks[i].min_us
      << ", \"mean_us\": " << s.tasks[i].mean_us << ", \"max_us\": " << s.tasks[i].max_us << "}";
  }
  o << "]}";
  return o.str();
}

}  // namespace robotenis::host_sim
