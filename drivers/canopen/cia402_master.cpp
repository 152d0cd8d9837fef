#include "drivers/canopen/cia402_master.hpp"

#include <cmath>

#include "drivers/canopen/bus_load.hpp"

namespace robotenis::canopen {
namespace {

constexpr std::uint64_t kUsPerMs = 1000;
/// The heartbeat consumer timeout when none is given: this many producer periods.
constexpr std::uint64_t kHeartbeatTimeoutPeriods = 3;
// 0x60C2 gives the period as units x 10^index s, units 1..255, index -6..0.
constexpr int kInterpolationIndexMin = -6;
constexpr double kInterpolationUnitsMax = 255.0;
constexpr double kDecimalBase = 10.0;
/// Relative mismatch below which a period counts as represented exactly.
constexpr double kPeriodRelativeTolerance = 1e-9;

bool started_phase(NodePhase p) { return p == NodePhase::kStarting || p == NodePhase::kOperational; }

bool fault_state(PowerState p) { return p == PowerState::kFault || p == PowerState::kFaultReactionActive; }

/// Keeps the first failure of a sequence of sends.
struct FirstFailure {
  Status status = Status::kOk;
  void note(Status s) {
    if (s != Status::kOk && status == Status::kOk) {
      status = s;
    }
  }
};

}  // namespace

const char* to_string(NodePhase p) {
  switch (p) {
    case NodePhase::kUnconfigured: return "unconfigured";
    case NodePhase::kWaitBoot: return "waiting for boot-up";
    case NodePhase::kConfiguring: return "configuring";
    case NodePhase::kStarting: return "starting";
    case NodePhase::kOperational: return "operational";
    case NodePhase::kFailed: return "configuration failed";
    case NodePhase::kStopped: return "stopped";
  }
  return "unknown";
}

Status Cia402Master::CountingBus::DoSend(const can::Frame& frame) {
  const Status s = bus_.send(frame);
  if (s == Status::kOk) {
    ++owner_.stats_.frames_sent;
    ++owner_.cycle_frames_;
    owner_.cycle_bits_ += can::frame_bits_on_wire(frame);
  } else {
    ++owner_.stats_.tx_failed;
  }
  return s;
}

Result<void> Cia402Master::configure(const RobotParams& params, const MasterOptions& options) {
  configured_ = false;
  // The robot's parameters (node ids, bitrate, period, drive units) have one
  // check, validate(); the master adds only what is its own.
  ROBOTENIS_TRY(validate(params));
  if (units_.configure(params.drive) != Status::kOk) {
    return Error{Status::kInvalidArgument, 0, "drive gear ratio and encoder counts per revolution must be > 0"};
  }
  ROBOTENIS_TRY(choose_interpolation_period(params.control_period_s));
  std::uint64_t hb_timeout = 0;
  ROBOTENIS_ASSIGN_OR_RETURN(hb_timeout, check_options(options));

  params_ = params;
  options_ = options;
  heartbeat_timeout_us_ = hb_timeout;
  started_ = false;
  stopped_ = false;
  last_enable_ = false;
  sync_sent_ = false;
  stats_ = MasterStats{};
  cycle_frames_ = 0;
  cycle_bits_ = 0;
  for (std::size_t i = 0; i < kNumArms; ++i) {
    Node& n = nodes_[i];
    n = Node{};
    n.status.node_id = params.can.node_ids[i];
    n.sdo.configure(n.status.node_id, options.sdo_timeout_us);
    n.retries_left = options.sdo_retries;
    build_steps(n);
  }
  configured_ = true;
  return {};
}

Result<void> Cia402Master::choose_interpolation_period(double period_s) {
  for (int idx = 0; idx >= kInterpolationIndexMin; --idx) {
    const double units = period_s / std::pow(kDecimalBase, idx);
    const double r = std::nearbyint(units);
    if (r >= 1.0 && r <= kInterpolationUnitsMax && std::fabs(units - r) <= kPeriodRelativeTolerance * r) {
      interp_units_ = static_cast<std::uint8_t>(r);
      interp_index_ = static_cast<std::int8_t>(idx);
      return {};
    }
  }
  return Error{Status::kInvalidArgument, 0, "control period [s] is not n x 10^k s (n 1..255, k -6..0) for 0x60C2",
               period_s};
}

Result<std::uint64_t> Cia402Master::check_options(const MasterOptions& options) {
  if (options.heartbeat_producer_ms == 0) {
    return Error{Status::kInvalidArgument, 0, "heartbeat producer time [ms] must be > 0"};
  }
  const std::uint64_t producer_us = std::uint64_t{options.heartbeat_producer_ms} * kUsPerMs;
  const std::uint64_t hb_timeout =
      options.heartbeat_timeout_us > 0 ? options.heartbeat_timeout_us : kHeartbeatTimeoutPeriods * producer_us;
  if (hb_timeout <= producer_us) {
    return Error{Status::kInvalidArgument, 0, "heartbeat timeout [us] must exceed the producer time",
                 static_cast<double>(hb_timeout), static_cast<double>(producer_us)};
  }
  if (options.sdo_timeout_us == 0 || options.start_timeout_us == 0) {
    return Error{Status::kInvalidArgument, 0, "SDO and start timeouts [us] must be > 0"};
  }
  if (options.max_frames_per_read == 0) {
    return Error{Status::kInvalidArgument, 0, "max frames per read must be >= 1"};
  }
  Result<void> setup = check_setup(options.setup);
  if (!setup.ok()) return with_context(setup.error(), "drive set-up write %d", static_cast<int>(setup.error().index));
  return hb_timeout;
}

void Cia402Master::build_steps(Node& n) {
  const std::uint32_t id = n.status.node_id;
  const std::uint32_t rpdo_cob = kCobRpdo1Base + id;
  const std::uint32_t tpdo_cob = kCobTpdo1Base + id;
  auto u8 = [](std::int8_t v) { return static_cast<std::uint32_t>(static_cast<std::uint8_t>(v)); };
  constexpr std::uint8_t kCob = kSubPdoCobId;
  constexpr std::uint8_t kType = kSubPdoTransmissionType;
  constexpr std::uint8_t kCount = kSubPdoMappingCount;
  constexpr std::uint32_t kEntries = 2;  // each PDO maps two objects
  const ConfigStep steps[] = {
      {false, kObjModesOfOperation, 0, u8(kModeCyclicSyncVelocity), kSizeU8},
      {false, kObjInterpolationPeriod, kSubInterpolationUnits, interp_units_, kSizeU8},
      {false, kObjInterpolationPeriod, kSubInterpolationIndex, u8(interp_index_), kSizeU8},
      // RPDO1: invalidate, synchronous, remap, validate.
      {false, kObjRpdo1Communication, kCob, kPdoCobIdInvalid | rpdo_cob, kSizeU32},
      {false, kObjRpdo1Communication, kType, kPdoTypeSyncEvery1, kSizeU8},
      {false, kObjRpdo1Mapping, kCount, 0, kSizeU8},
      {false, kObjRpdo1Mapping, 1, pdo_mapping(kObjControlword, 0, kBitsU16), kSizeU32},
      {false, kObjRpdo1Mapping, 2, pdo_mapping(kObjTargetVelocity, 0, kBitsU32), kSizeU32},
      {false, kObjRpdo1Mapping, kCount, kEntries, kSizeU8},
      {false, kObjRpdo1Communication, kCob, rpdo_cob, kSizeU32},
      // TPDO1: the same sequence.
      {false, kObjTpdo1Communication, kCob, kPdoCobIdInvalid | tpdo_cob, kSizeU32},
      {false, kObjTpdo1Communication, kType, kPdoTypeSyncEvery1, kSizeU8},
      {false, kObjTpdo1Mapping, kCount, 0, kSizeU8},
      {false, kObjTpdo1Mapping, 1, pdo_mapping(kObjStatusword, 0, kBitsU16), kSizeU32},
      {false, kObjTpdo1Mapping, 2, pdo_mapping(kObjPositionActual, 0, kBitsU32), kSizeU32},
      {false, kObjTpdo1Mapping, kCount, kEntries, kSizeU8},
      {false, kObjTpdo1Communication, kCob, tpdo_cob, kSizeU32},
      {false, kObjProducerHeartbeatTime, 0, options_.heartbeat_producer_ms, kSizeU16},
  };
  static_assert(sizeof(steps) / sizeof(steps[0]) + 1 == kOwnSteps, "kOwnSteps counts the master's own set-up");
  std::size_t count = 0;
  auto add = [&](const ConfigStep& s) {
    if (count < n.steps.size()) n.steps[count++] = s;
  };
  for (const ConfigStep& s : steps) add(s);
  for (std::size_t i = 0; i < options_.setup.count; ++i) {
    const SetupWrite& w = options_.setup.writes[i];
    const std::uint32_t v = wire_value(w);
    add({false, w.index, w.subindex, v, size_of(w.type)});
    if (w.readback) add({true, w.index, w.subindex, v, size_of(w.type)});
  }
  // Read back last: the drive really is in CSV.
  add({true, kObjModesOfOperationDisplay, 0, u8(kModeCyclicSyncVelocity), kSizeU8});
  n.status.config_steps = static_cast<std::uint8_t>(count);
}

bool Cia402Master::operational() const {
  for (const Node& n : nodes_) {
    if (n.status.phase != NodePhase::kOperational) {
      return false;
    }
  }
  return configured_;
}

Cia402Master::Node* Cia402Master::node_of(std::uint8_t node_id) {
  for (Node& n : nodes_) {
    if (n.status.node_id == node_id) {
      return &n;
    }
  }
  return nullptr;
}

void Cia402Master::latch(Node& n, DriveFault fault, std::uint16_t error_code) {
  if (fault == DriveFault::kBusOff || n.status.fault == DriveFault::kNone) {
    n.status.fault = fault;
    n.status.error_code = error_code;
  }
}

void Cia402Master::enter(Node& n, NodePhase phase, std::uint64_t now_us) {
  n.status.phase = phase;
  n.phase_since_us = now_us;
}

void Cia402Master::fail_configuration(Node& n, std::uint32_t abort_code) {
  n.status.last_abort_code = abort_code;
  n.sdo.clear();
  enter(n, NodePhase::kFailed, n.phase_since_us);
  latch(n, DriveFault::kConfiguration, 0);
}

void Cia402Master::restart_configuration(Node& n, std::uint64_t now_us) {
  enter(n, NodePhase::kConfiguring, now_us);
  n.status.config_step = 0;
  n.status.power = PowerState::kUnknown;
  n.status.statusword = 0;
  n.status.missed_in_row = 0;
  n.retries_left = options_.sdo_retries;
  n.sdo.clear();
  n.unwrap.reset();
  n.heartbeat_supervised = false;
  n.booted = false;
}

Status Cia402Master::send(const can::Frame& f) { return bus_.send(f); }

Status Cia402Master::send_step(Node& n, std::uint64_t now_us) {
  const ConfigStep& s = n.steps[n.status.config_step];
  return s.upload ? n.sdo.start_upload(bus_, now_us, s.index, s.subindex)
                  : n.sdo.start_download(bus_, now_us, s.index, s.subindex, s.value, s.size);
}

void Cia402Master::advance_configuration(Node& n, std::uint64_t now_us) {
  switch (n.sdo.poll(bus_, now_us)) {
    case SdoState::kWaiting: return;
    case SdoState::kDone: {
      const ConfigStep& s = n.steps[n.status.config_step];
      if (s.upload) {
        const std::uint32_t mask = sdo_value_mask(s.size);
        if ((n.sdo.value() & mask) != (s.value & mask)) {
          fail_configuration(n, 0);
          return;
        }
      }
      if (s.index == kObjProducerHeartbeatTime) {
        n.heartbeat_supervised = true;
        n.last_heartbeat_us = now_us;
      }
      ++stats_.sdo_transfers;
      ++n.status.config_step;
      n.retries_left = options_.sdo_retries;
      n.sdo.clear();
      break;
    }
    case SdoState::kAborted:
      ++stats_.sdo_aborts;
      fail_configuration(n, n.sdo.abort_code());
      return;
    case SdoState::kTimedOut:
      ++stats_.sdo_timeouts;
      n.sdo.clear();
      if (n.retries_left == 0) {
        fail_configuration(n, kAbortTimeout);
        return;
      }
      --n.retries_left;
      break;
    case SdoState::kIdle: break;
  }
  if (n.status.config_step >= n.status.config_steps) {
    if (send(encode_nmt(NmtCommand::kStart, n.status.node_id)) == Status::kOk) {
      enter(n, NodePhase::kStarting, now_us);
      n.status.missed_in_row = 0;
    }
    return;
  }
  (void)send_step(n, now_us);  // refused: still idle, sent again next cycle
}

void Cia402Master::handle(const can::Frame& f, std::uint64_t now_us) {
  if (f.extended) {
    ++stats_.unexpected_frames;
    return;
  }
  const CobId c = classify(f.id);
  Node* n = node_of(c.node);
  switch (c.kind) {
    case FrameKind::kTpdo1: on_tpdo1(f, n); return;
    case FrameKind::kHeartbeat: on_heartbeat(f, n, now_us); return;
    case FrameKind::kEmcy: on_emcy(f, n); return;
    case FrameKind::kSdoResponse: on_sdo_response(f, n); return;
    default:
      // SYNC, NMT, RPDOs or SDO requests from another master, or foreign ids.
      ++stats_.unexpected_frames;
      return;
  }
}

void Cia402Master::on_tpdo1(const can::Frame& f, Node* n) {
  std::uint8_t node = 0;
  Tpdo1 p;
  if (decode_tpdo1(f, node, p) != Status::kOk) {
    ++stats_.malformed_frames;
    return;
  }
  if (n == nullptr || stopped_ || !started_phase(n->status.phase)) {
    ++stats_.unexpected_frames;
    return;
  }
  n->status.statusword = p.statusword;
  n->status.power = decode_statusword(p.statusword);
  n->status.position_counts = n->unwrap.update(p.position_counts);
  n->tpdo_this_cycle = true;
}

void Cia402Master::on_heartbeat(const can::Frame& f, Node* n, std::uint64_t now_us) {
  std::uint8_t node = 0;
  NmtState state = NmtState::kBootUp;
  if (decode_heartbeat(f, node, state) != Status::kOk) {
    ++stats_.malformed_frames;
    return;
  }
  if (n == nullptr) {
    ++stats_.unexpected_frames;
    return;
  }
  ++stats_.heartbeats_received;
  n->status.nmt = state;
  n->status.heartbeat_seen = true;
  n->last_heartbeat_us = now_us;
  if (state == NmtState::kBootUp) {
    on_bootup(*n, now_us);
  }
}

void Cia402Master::on_bootup(Node& n, std::uint64_t now_us) {
  switch (n.status.phase) {
    case NodePhase::kWaitBoot: n.booted = true; break;
    case NodePhase::kConfiguring:
      // Restarted in the middle: what was written is gone.
      ++stats_.unexpected_bootups;
      restart_configuration(n, now_us);
      break;
    case NodePhase::kStarting:
    case NodePhase::kOperational:
      ++stats_.unexpected_bootups;
      latch(n, DriveFault::kHeartbeatLost, 0);
      restart_configuration(n, now_us);
      break;
    default: break;
  }
}

void Cia402Master::on_emcy(const can::Frame& f, Node* n) {
  std::uint8_t node = 0;
  Emcy e;
  if (decode_emcy(f, node, e) != Status::kOk) {
    ++stats_.malformed_frames;
    return;
  }
  if (n == nullptr) {
    ++stats_.unexpected_frames;
    return;
  }
  ++stats_.emcy_received;
  if (e.error_code != 0) {
    ++stats_.emcy_faults;
  }
  n->status.last_emcy_code = e.error_code;
  if (e.error_code != 0 && !stopped_) {
    latch(*n, DriveFault::kDriveFault, e.error_code);
  }
}

void Cia402Master::on_sdo_response(const can::Frame& f, Node* n) {
  std::uint8_t node = 0;
  SdoMessage m;
  if (decode_sdo_response(f, node, m) != Status::kOk) {
    ++stats_.malformed_frames;
    return;
  }
  if (n == nullptr) {
    ++stats_.unexpected_frames;
    return;
  }
  if (!n->sdo.on_response(m)) {
    ++stats_.sdo_unexpected;
  }
}

void Cia402Master::take_frames(std::uint64_t now_us) {
  for (Node& n : nodes_) {
    n.tpdo_this_cycle = false;
  }
  can::Frame f;
  for (std::uint32_t taken = 0; taken < options_.max_frames_per_read; ++taken) {
    if (bus_.receive(f) != Status::kOk) {
      break;
    }
    ++stats_.frames_received;
    ++cycle_frames_;
    cycle_bits_ += can::frame_bits_on_wire(f);
    handle(f, now_us);
  }
}

void Cia402Master::supervise(Node& n, std::uint64_t now_us) {
  NodeStatus& s = n.status;
  if (s.phase == NodePhase::kStarting) {
    if (n.tpdo_this_cycle) {
      enter(n, NodePhase::kOperational, now_us);
      s.missed_in_row = 0;
    } else if (now_us >= n.phase_since_us && now_us - n.phase_since_us >= options_.start_timeout_us) {
      // Started but sending no TPDO1: its PDO configuration did not take.
      ++stats_.start_timeouts;
      fail_configuration(n, 0);
    }
  } else if (s.phase == NodePhase::kOperational && sync_sent_) {
    // A missing TPDO is reported (fresh = false) and counted; how many in a
    // row are too many is the supervisor's decision, not the bus's.
    if (n.tpdo_this_cycle) {
      s.missed_in_row = 0;
    } else {
      ++s.missed_in_row;
      ++stats_.missed_tpdo;
    }
  }
  if (n.heartbeat_supervised && now_us >= n.last_heartbeat_us && now_us - n.last_heartbeat_us > heartbeat_timeout_us_) {
    if (s.fault == DriveFault::kNone) {
      ++stats_.heartbeat_timeouts;
    }
    latch(n, DriveFault::kHeartbeatLost, 0);
  }
  if (s.phase == NodePhase::kOperational && fault_state(s.power)) {
    latch(n, DriveFault::kDriveFault, s.last_emcy_code);
  }
}

void Cia402Master::report(const Node& n, bool bus_off, AxisFeedback& a) const {
  const NodeStatus& s = n.status;
  const bool operational = !stopped_ && s.phase == NodePhase::kOperational;
  a.position_rad = units_.counts_to_rad(s.position_counts);
  a.fresh = operational && n.tpdo_this_cycle;
  a.enabled = operational && !bus_off && s.power == PowerState::kOperationEnabled && s.fault != DriveFault::kBusOff;
  a.fault = s.fault;
  a.error_code = s.error_code;
}

Status Cia402Master::DoRead(std::uint64_t now_us, DriveFeedback& out) {
  if (!configured_) {
    return Status::kNotReady;
  }
  take_frames(now_us);
  const bool bus_off = bus_.error_state() == can::ErrorState::kBusOff;
  for (std::size_t i = 0; i < kNumArms; ++i) {
    Node& n = nodes_[i];
    if (bus_off) {
      latch(n, DriveFault::kBusOff, 0);
    }
    if (!stopped_) {
      supervise(n, now_us);
    }
    report(n, bus_off, out.axis[i]);
  }
  return bus_off ? Status::kBusOff : Status::kOk;
}

std::uint16_t Cia402Master::next_controlword(const Node& n, const DriveCommand& cmd) const {
  const bool enable = cmd.enable;
  const bool enabling = enable && n.status.fault == DriveFault::kNone;
  const bool resetting = !enable && cmd.fault_reset;
  switch (n.status.power) {
    case PowerState::kOperationEnabled: return enable ? kCwEnableOperation : kCwDisableVoltage;
    case PowerState::kSwitchedOn: return enabling ? kCwEnableOperation : kCwDisableVoltage;
    case PowerState::kReadyToSwitchOn: return enabling ? kCwSwitchOn : kCwDisableVoltage;
    case PowerState::kSwitchOnDisabled: return enabling ? kCwShutdown : kCwDisableVoltage;
    case PowerState::kFault:
      // Bit 7 acts on its rising edge: 0x80 only after a word without it.
      return ((enabling || resetting) && (n.status.controlword & kCwFaultReset) == 0) ? kCwFaultReset
                                                                                      : kCwDisableVoltage;
    default: return kCwDisableVoltage;
  }
}

void Cia402Master::close_cycle() {
  stats_.last_cycle_frames = cycle_frames_;
  stats_.last_cycle_bits = cycle_bits_;
  stats_.last_cycle_load = bus_load(cycle_bits_, params_.can.bitrate_bps, params_.control_period_s);
  if (stats_.last_cycle_load > stats_.max_cycle_load) {
    stats_.max_cycle_load = stats_.last_cycle_load;
  }
  if (operational() && stats_.last_cycle_load > stats_.max_operational_load) {
    stats_.max_operational_load = stats_.last_cycle_load;
  }
  cycle_frames_ = 0;
  cycle_bits_ = 0;
}

void Cia402Master::acknowledge_faults(std::uint64_t now_us, bool bus_off) {
  // A new enable request acknowledges the latched faults; any that still
  // holds is latched again by the next read.
  for (Node& n : nodes_) {
    if (n.status.fault == DriveFault::kBusOff && bus_off) {
      continue;
    }
    n.status.fault = DriveFault::kNone;
    n.status.error_code = 0;
    if (n.status.phase == NodePhase::kFailed) {
      restart_configuration(n, now_us);
    }
  }
}

Status Cia402Master::start_bus(std::uint64_t now_us) {
  if (started_) {
    return Status::kOk;
  }
  if (!options_.reset_nodes_on_start) {
    started_ = true;
    for (Node& n : nodes_) {
      enter(n, NodePhase::kWaitBoot, now_us);
      n.booted = true;  // configure at once
    }
    return Status::kOk;
  }
  const Status s = send(encode_nmt(NmtCommand::kResetCommunication, 0));
  if (s == Status::kOk) {
    started_ = true;
    for (Node& n : nodes_) {
      enter(n, NodePhase::kWaitBoot, now_us);
    }
  }
  return s;
}

void Cia402Master::advance_start_up(std::uint64_t now_us) {
  for (Node& n : nodes_) {
    if (n.status.phase == NodePhase::kWaitBoot &&
        (n.booted || (now_us >= n.phase_since_us && now_us - n.phase_since_us >= options_.boot_timeout_us))) {
      restart_configuration(n, now_us);
    }
    if (n.status.phase == NodePhase::kConfiguring) {
      advance_configuration(n, now_us);
    }
  }
}

Status Cia402Master::send_cyclic(const DriveCommand& cmd) {
  FirstFailure result;
  for (std::size_t i = 0; i < kNumArms; ++i) {
    Node& n = nodes_[i];
    if (!started_phase(n.status.phase)) {
      continue;
    }
    Rpdo1 p;
    p.controlword = next_controlword(n, cmd);
    if (cmd.enable && n.status.power == PowerState::kOperationEnabled && p.controlword == kCwEnableOperation) {
      // Never a reference beyond the drive's limit, whatever the caller asks (finite: checked).
      const double limit = params_.drive.velocity_limit_rad_s;
      (void)units_.rad_s_to_counts_s(std::fmax(-limit, std::fmin(limit, cmd.velocity_rad_s[i])),
                                     p.target_velocity_counts_s);
    }
    const Status s = send(encode_rpdo1(n.status.node_id, p));
    result.note(s);
    if (s == Status::kOk) {
      n.status.controlword = p.controlword;
      n.status.target_velocity_counts_s = p.target_velocity_counts_s;
      if (p.controlword == kCwFaultReset) ++stats_.fault_resets_sent;
    }
  }
  const Status sync = send(encode_sync());
  result.note(sync);
  sync_sent_ = sync == Status::kOk;
  return result.status;
}

Status Cia402Master::DoWrite(std::uint64_t now_us, const DriveCommand& cmd) {
  if (!configured_) {
    return Status::kNotReady;
  }
  for (const double v : cmd.velocity_rad_s) {
    if (!std::isfinite(v)) {
      close_cycle();
      return Status::kInvalidArgument;
    }
  }
  if (stopped_) {
    close_cycle();
    return Status::kOk;
  }
  const bool bus_off = bus_.error_state() == can::ErrorState::kBusOff;
  const bool fault_reset = cmd.fault_reset && !cmd.enable;
  if ((cmd.enable && !last_enable_) || fault_reset) {
    acknowledge_faults(now_us, bus_off);
  }
  if (fault_reset) {
    ++stats_.fault_reset_cycles;
  }
  last_enable_ = cmd.enable;
  if (bus_off) {
    ++stats_.bus_off_cycles;
    sync_sent_ = false;
    close_cycle();
    return Status::kBusOff;
  }
  ++stats_.cycles;
  // Start-up and configuration first (NMT, SDO), then the cyclic RPDOs and SYNC.
  FirstFailure result;
  result.note(start_bus(now_us));
  advance_start_up(now_us);
  result.note(send_cyclic(cmd));
  close_cycle();
  return result.status;
}

Status Cia402Master::shutdown(std::uint64_t now_us) {
  if (!configured_) {
    return Status::kNotReady;
  }
  if (stopped_) {
    return Status::kOk;
  }
  FirstFailure result;
  for (Node& n : nodes_) {
    if (!started_phase(n.status.phase)) {
      continue;
    }
    Rpdo1 p;
    p.controlword = n.status.power == PowerState::kOperationEnabled ? kCwQuickStop : kCwDisableVoltage;
    const Status s = send(encode_rpdo1(n.status.node_id, p));
    result.note(s);
    if (s == Status::kOk) {
      n.status.controlword = p.controlword;
      n.status.target_velocity_counts_s = 0;
    }
  }
  result.note(send(encode_sync()));
  result.note(send(encode_nmt(NmtCommand::kStop, 0)));
  for (Node& n : nodes_) {
    enter(n, NodePhase::kStopped, now_us);
    n.sdo.clear();
  }
  stopped_ = true;
  sync_sent_ = false;
  close_cycle();
  return result.status;
}

}  // namespace robotenis::canopen
