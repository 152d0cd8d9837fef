#include "host_sim/fault_matrix.hpp"

#include <algorithm>
#include <cmath>

namespace robotenis::host_sim {

std::string uncontrolled_reason(BusFault::Kind injected, const StopReport& report) {
  if (report.outcome != "uncontrolled") return "";
  using K = BusFault::Kind;
  switch (injected) {
    case K::kTorqueLost:
    case K::kTorqueSaturated:
    case K::kEmcy:
    case K::kDriveFault:
    case K::kBusOff: return report.fault_injected ? kReasonDriveNotObeying : kReasonStopFailed;
    default: return kReasonStopFailed;
  }
}

const char* reason_text(const std::string& reason) {
  if (reason == kReasonDriveNotObeying) {
    return "a drive no longer obeys (torque lost or limited, in Fault, or the bus off): physics, not the stop, "
           "decides where the platform goes";
  }
  if (reason == kReasonStopFailed) return "the stop did not keep the robot inside its limits and at rest";
  return "";
}

namespace {

/// A cell of `fault` on `drive` at `phase` from the run's summary: how it ended, as the plant saw it.
MatrixCell cell_of(const SimSummary& s, const std::string& fault, int drive, const std::string& phase,
                   std::uint64_t injection_tick) {
  MatrixCell c;
  c.fault = fault;
  c.drive = drive;
  c.phase = phase;
  c.injection_tick = injection_tick;
  c.stop = s.stop;
  c.stop_reason = s.stop_reason;
  c.peak_torque_Nm = std::max({s.peak_torque_Nm[0], s.peak_torque_Nm[1], s.peak_torque_Nm[2]});
  c.max_position_error_mm = s.max_position_error_mm;
  c.outcome = s.stop.outcome;
  c.reason = s.stop.reason;
  return c;
}

struct Phase {
  const char* name;
  std::uint64_t fault_tick;
  bool operator_stop;  // an operator stop at the peak-speed tick first
};

Result<MatrixCell> run_cell(const RobotParams& params, const MotionPath& motion, const SimOptions& base,
                            const FaultKindInfo* kind, int drive, const Phase& phase, std::uint64_t stop_tick) {
  SimOptions o = base;
  o.record_log = false;
  o.bus = SimBus::kCan;
  o.fault = BusFault{};
  const double period = params.control_period_s;
  if (kind != nullptr) {
    o.fault.kind = kind->kind;
    o.fault.axis = drive > 0 ? drive : 1;
    o.fault.at_s = static_cast<double>(phase.fault_tick) * period;
  }
  o.operator_stop_at_s = phase.operator_stop ? static_cast<double>(stop_tick) * period : -1.0;
  SimSummary s;
  ROBOTENIS_TRY(run_simulation(params, motion, o, s, nullptr));
  return cell_of(s, kind != nullptr ? kind->name : "operator-stop", drive, phase.name,
                 kind != nullptr ? phase.fault_tick : stop_tick);
}

/// The target mode's stream for the target-stream-stop cells: four targets
/// around the ready point, each sent 0.4 s before its arrival.
/// (A function, not a constant: the matrix may run during another file's static initialisation.)
Vec3 stream_ready_m() { return {0.0, 0.0, 0.75}; }

std::vector<SimTarget> fault_stream() {
  struct Row {
    double t_send, t_arrive;
    Vec3 p, v;
  };
  const Row rows[] = {
      {0.2, 0.6, {0.10, 0.05, 0.72}, {0.5, 0.0, 0.0}},
      {0.8, 1.2, {-0.10, -0.05, 0.80}, {-0.5, 0.3, 0.0}},
      {1.4, 1.8, {0.05, -0.10, 0.70}, {0.0, -0.5, 0.2}},
      {2.0, 2.4, {0.0, 0.10, 0.78}, {0.3, 0.3, 0.0}},
  };
  std::vector<SimTarget> stream;
  std::uint32_t id = 1;
  for (const Row& r : rows) stream.push_back({r.t_send, TargetRequest{id++, r.p, r.t_arrive, r.v}});
  return stream;
}

/// The platform within this of the ready point at the end: the stream's cell continued to rest there. [m]
constexpr double kAtReady_m = 1e-3;

Result<MatrixCell> run_stream_cell(const RobotParams& params, const SimOptions& base, const FaultKindInfo& kind,
                                   const StreamPhase& phase) {
  SimOptions o = base;
  o.record_log = false;
  o.bus = SimBus::kCan;
  o.fault = BusFault{};
  o.fault.kind = kind.kind;
  o.fault.at_s = phase.stop_s;
  o.operator_stop_at_s = -1.0;
  SimSummary s;
  ROBOTENIS_TRY(run_target_simulation(params, stream_ready_m(), fault_stream(), o, s, nullptr));
  MatrixCell c = cell_of(s, kind.name, 0, phase.name,
                         static_cast<std::uint64_t>(std::llround(phase.stop_s / params.control_period_s)));
  const Vec3 end(s.stop.final_p_m[0], s.stop.final_p_m[1], s.stop.final_p_m[2]);
  if (c.outcome == "continued" && (end - stream_ready_m()).norm() > kAtReady_m) {
    c.outcome = "uncontrolled";
    c.reason = kReasonStopFailed;
    c.stop.why = "the run ended " + std::to_string(1000.0 * (end - stream_ready_m()).norm()) +
                 " mm from the ready point, not at rest there";
  }
  return c;
}

}  // namespace

const StreamPhase* stream_phases(std::size_t& count) {
  static const StreamPhase kPhases[] = {
      {"before-first", 0.1},  // nothing sent: the robot holds at the ready point
      {"mid-plan", 1.5},      // the third target accepted, the robot on its way to it; the fourth never comes
      {"way-back", 1.9},      // the third target met, the robot on its way back to the ready point
  };
  count = sizeof kPhases / sizeof kPhases[0];
  return kPhases;
}

Result<FaultMatrix> run_fault_matrix(const RobotParams& params, const MotionPath& motion, const SimOptions& base,
                                     const std::function<void(const MatrixCell&)>& progress) {
  SimOptions nominal = base;
  nominal.record_log = false;
  nominal.bus = SimBus::kCan;
  nominal.fault = BusFault{};
  nominal.operator_stop_at_s = -1.0;
  SimSummary s;
  ROBOTENIS_TRY(run_simulation(params, motion, nominal, s, nullptr));
  if (!s.completed) {
    return make_error(Status::kFault, "the nominal run over CAN did not complete (%s): no phase to place faults in",
                      s.stop_reason.c_str());
  }
  FaultMatrix m;
  m.instants = s.instants;
  m.nominal_peak_speed_mps = s.peak_speed_mps;
  const RunInstants& in = s.instants;
  const Phase phases[] = {
      {"bring-up", (in.enabling_tick + in.approach_tick) / 2, false},
      {"approach", (in.approach_tick + in.motion_tick) / 2, false},
      {"peak-speed", in.peak_speed_tick, false},
      {"peak-torque", in.peak_torque_tick, false},
      {"during-stop", in.peak_speed_tick + kDuringStopDelayTicks, true},
  };
  const std::uint64_t stop_tick = in.peak_speed_tick;
  auto add = [&](const MatrixCell& c) {
    m.cells.push_back(c);
    if (progress) progress(c);
  };
  ROBOTENIS_ASSIGN_OR_RETURN(MatrixCell baseline,
                             run_cell(params, motion, base, nullptr, 0, {"peak-speed", stop_tick, true}, stop_tick));
  add(baseline);
  std::size_t n = 0;
  const FaultKindInfo* kinds = fault_kinds(n);
  for (std::size_t k = 0; k < n; ++k) {
    if (kinds[k].kind == BusFault::Kind::kTargetStreamStop) {
      std::size_t np = 0;
      const StreamPhase* sp = stream_phases(np);
      for (std::size_t i = 0; i < np; ++i) {
        ROBOTENIS_ASSIGN_OR_RETURN(MatrixCell c, run_stream_cell(params, base, kinds[k], sp[i]));
        add(c);
      }
      continue;
    }
    if (kinds[k].not_applicable != nullptr) {
      MatrixCell c;
      c.fault = kinds[k].name;
      c.phase = "-";
      c.not_applicable = kinds[k].not_applicable;
      c.outcome = "not_applicable";
      add(c);
      continue;
    }
    const int drives = kinds[k].bus_wide ? 1 : kNumArms;
    for (int d = 1; d <= drives; ++d) {
      for (const Phase& p : phases) {
        ROBOTENIS_ASSIGN_OR_RETURN(MatrixCell c,
                                   run_cell(params, motion, base, &kinds[k], kinds[k].bus_wide ? 0 : d, p, stop_tick));
        add(c);
      }
    }
  }
  return m;
}

}  // namespace robotenis::host_sim
