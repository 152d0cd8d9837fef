#include "drivers/canopen/cia402_master.hpp"

#include <cmath>

#include "drivers/canopen/bus_load.hpp"

namespace robotenis::canopen {
namespace {

bool started_phase(NodePhase p) { return p == NodePhase::kStarting || p == NodePhase::kOperational; }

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
  if (units_.configure(params.drive) != Status::kOk) {
    return Error{Status::kInvalidArgument, 0, "drive gear ratio and encoder counts per revolution must be > 0"};
  }
  const double period = params.control_period_s;
  if (!std::isfinite(period) || period <= 0.0) {
    return Error{Status::kInvalidArgument, 0, "control period [s] must be > 0", period};
  }
  // 0x60C2: period = units x 10^index s, units 1..255, index -6..0.
  bool represented = false;
  for (int idx = 0; idx >= -6 && !represented; --idx) {
    const double units = period / std::pow(10.0, idx);
    const double r = std::nearbyint(units);
    if (r >= 1.0 && r <= 255.0 && std::fabs(units - r) <= 1e-9 * r) {
      interp_units_ = static_cast<std::uint8_t>(r);
      interp_index_ = static_cast<std::int8_t>(idx);
      represented = true;
    }
  }
  if (!represented) {
    return Error{Status::kInvalidArgument, 0, "control period [s] is not n x 10^k s (n 1..255, k -6..0) for 0x60C2",
                 period};
  }
  if (params.can.bitrate_bps == 0) {
    return Error{Status::kInvalidArgument, 0, "CAN bitrate [bit/s] must be > 0"};
  }
  for (std::size_t i = 0; i < kNumArms; ++i) {
    const std::uint8_t id = params.can.node_ids[i];
    if (id < 1 || id > kMaxNodeId) {
      return Error{Status::kInvalidArgument, static_cast<std::int16_t>(i + 1), "CANopen node id must be 1..127",
                   static_cast<double>(id)};
    }
    for (std::size_t j = 0; j < i; ++j) {
      if (params.can.node_ids[j] == id) {
        return Error{Status::kInvalidArgument, static_cast<std::int16_t>(i + 1),
                     "CANopen node id used by two arms", static_cast<double>(id)};
      }
    }
  }
  if (options.heartbeat_producer_ms == 0) {
    return Error{Status::kInvalidArgument, 0, "heartbeat producer time [ms] must be > 0"};
  }
  const std::uint64_t producer_us = std::uint64_t{options.heartbeat_producer_ms} * 1000U;
  const std::uint64_t hb_timeout = options.heartbeat_timeout_us > 0 ? options.heartbeat_timeout_us : 3 * producer_us;
  if (hb_timeout <= producer_us) {
    return Error{Status::kInvalidArgument, 0, "heartbeat timeout [us] must exceed the producer time",
                 static_cast<double>(hb_timeout), static_cast<double>(producer_us)};
  }
  if (options.max_missed_tpdo == 0) {
    return Error{Status::kInvalidArgument, 0, "max missed TPDO cycles must be >= 1"};
  }
  if (options.sdo_timeout_us == 0 || options.start_timeout_us == 0) {
    return Error{Status::kInvalidArgument, 0, "SDO and start timeouts [us] must be > 0"};
  }
  if (options.max_frames_per_read == 0) {
    return Error{Status::kInvalidArgument, 0, "max frames per read must be >= 1"};
  }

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
  return Error{};
}

void Cia402Master::build_steps(Node& n) {
  const std::uint32_t id = n.status.node_id;
  const std::uint32_t rpdo_cob = kCobRpdo1Base + id;
  const std::uint32_t tpdo_cob = kCobTpdo1Base + id;
  auto u8 = [](std::int8_t v) { return static_cast<std::uint32_t>(static_cast<std::uint8_t>(v)); };
  const ConfigStep steps[] = {
      {false, kObjModesOfOperation, 0, u8(kModeCyclicSyncVelocity), 1},
      {false, kObjInterpolationPeriod, 1, interp_units_, 1},
      {false, kObjInterpolationPeriod, 2, u8(interp_index_), 1},
      // RPDO1: invalidate, synchronous, remap, validate.
      {false, kObjRpdo1Communication, 1, kPdoCobIdInvalid | rpdo_cob, 4},
      {false, kObjRpdo1Communication, 2, kPdoTypeSyncEvery1, 1},
      {false, kObjRpdo1Mapping, 0, 0, 1},
      {false, kObjRpdo1Mapping, 1, pdo_mapping(kObjControlword, 0, 16), 4},
      {false, kObjRpdo1Mapping, 2, pdo_mapping(kObjTargetVelocity, 0, 32), 4},
      {false, kObjRpdo1Mapping, 0, 2, 1},
      {false, kObjRpdo1Communication, 1, rpdo_cob, 4},
      // TPDO1: the same sequence.
      {false, kObjTpdo1Communication, 1, kPdoCobIdInvalid | tpdo_cob, 4},
      {false, kObjTpdo1Communication, 2, kPdoTypeSyncEvery1, 1},
      {false, kObjTpdo1Mapping, 0, 0, 1},
      {false, kObjTpdo1Mapping, 1, pdo_mapping(kObjStatusword, 0, 16), 4},
      {false, kObjTpdo1Mapping, 2, pdo_mapping(kObjPositionActual, 0, 32), 4},
      {false, kObjTpdo1Mapping, 0, 2, 1},
      {false, kObjTpdo1Communication, 1, tpdo_cob, 4},
      {false, kObjProducerHeartbeatTime, 0, options_.heartbeat_producer_ms, 2},
      // Read back: the drive really is in CSV.
      {true, kObjModesOfOperationDisplay, 0, u8(kModeCyclicSyncVelocity), 1},
  };
  std::size_t count = 0;
  for (const ConfigStep& s : steps) {
    if (count < n.steps.size()) {
      n.steps[count++] = s;
    }
  }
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

int Cia402Master::axis_of(std::uint8_t node_id) const {
  for (std::size_t i = 0; i < kNumArms; ++i) {
    if (nodes_[i].status.node_id == node_id) {
      return static_cast<int>(i);
    }
  }
  return -1;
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
    case SdoState::kWaiting:
      return;
    case SdoState::kDone: {
      const ConfigStep& s = n.steps[n.status.config_step];
      if (s.upload) {
        const std::uint32_t mask = s.size >= 4 ? 0xFFFFFFFFU : ((1U << (8U * s.size)) - 1U);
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
    case SdoState::kIdle:
      break;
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
  const int axis = axis_of(c.node);
  switch (c.kind) {
    case FrameKind::kTpdo1: {
      std::uint8_t node = 0;
      Tpdo1 p;
      if (decode_tpdo1(f, node, p) != Status::kOk) {
        ++stats_.malformed_frames;
        return;
      }
      if (axis < 0 || stopped_ || !started_phase(nodes_[static_cast<std::size_t>(axis)].status.phase)) {
        ++stats_.unexpected_frames;
        return;
      }
      Node& n = nodes_[static_cast<std::size_t>(axis)];
      n.status.statusword = p.statusword;
      n.status.power = decode_statusword(p.statusword);
      n.status.position_counts = n.unwrap.update(p.position_counts);
      n.tpdo_this_cycle = true;
      return;
    }
    case FrameKind::kHeartbeat: {
      std::uint8_t node = 0;
      NmtState state = NmtState::kBootUp;
      if (decode_heartbeat(f, node, state) != Status::kOk) {
        ++stats_.malformed_frames;
        return;
      }
      if (axis < 0) {
        ++stats_.unexpected_frames;
        return;
      }
      Node& n = nodes_[static_cast<std::size_t>(axis)];
      ++stats_.heartbeats_received;
      n.status.nmt = state;
      n.status.heartbeat_seen = true;
      n.last_heartbeat_us = now_us;
      if (state == NmtState::kBootUp) {
        switch (n.status.phase) {
          case NodePhase::kWaitBoot:
            n.booted = true;
            break;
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
          default:
            break;
        }
      }
      return;
    }
    case FrameKind::kEmcy: {
      std::uint8_t node = 0;
      Emcy e;
      if (decode_emcy(f, node, e) != Status::kOk) {
        ++stats_.malformed_frames;
        return;
      }
      if (axis < 0) {
        ++stats_.unexpected_frames;
        return;
      }
      Node& n = nodes_[static_cast<std::size_t>(axis)];
      ++stats_.emcy_received;
      n.status.last_emcy_code = e.error_code;
      if (e.error_code != 0 && !stopped_) {
        latch(n, DriveFault::kDriveFault, e.error_code);
      }
      return;
    }
    case FrameKind::kSdoResponse: {
      std::uint8_t node = 0;
      SdoMessage m;
      if (decode_sdo_response(f, node, m) != Status::kOk) {
        ++stats_.malformed_frames;
        return;
      }
      if (axis < 0) {
        ++stats_.unexpected_frames;
        return;
      }
      if (!nodes_[static_cast<std::size_t>(axis)].sdo.on_response(m)) {
        ++stats_.sdo_unexpected;
      }
      return;
    }
    default:
      // SYNC, NMT, RPDOs or SDO requests from another master, or foreign ids.
      ++stats_.unexpected_frames;
      return;
  }
}

Status Cia402Master::DoRead(std::uint64_t now_us, DriveFeedback& out) {
  if (!configured_) {
    return Status::kNotReady;
  }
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

  const bool bus_off = bus_.error_state() == can::ErrorState::kBusOff;
  for (std::size_t i = 0; i < kNumArms; ++i) {
    Node& n = nodes_[i];
    NodeStatus& s = n.status;
    if (bus_off) {
      latch(n, DriveFault::kBusOff, 0);
    }
    if (!stopped_) {
      if (s.phase == NodePhase::kStarting) {
        if (n.tpdo_this_cycle) {
          enter(n, NodePhase::kOperational, now_us);
          s.missed_in_row = 0;
        } else if (now_us >= n.phase_since_us && now_us - n.phase_since_us >= options_.start_timeout_us) {
          latch(n, DriveFault::kFeedbackLost, 0);
        }
      } else if (s.phase == NodePhase::kOperational && sync_sent_) {
        if (n.tpdo_this_cycle) {
          s.missed_in_row = 0;
        } else {
          ++s.missed_in_row;
          ++stats_.missed_tpdo;
          if (s.missed_in_row > options_.max_missed_tpdo) {
            latch(n, DriveFault::kFeedbackLost, 0);
          }
        }
      }
      if (n.heartbeat_supervised && now_us >= n.last_heartbeat_us &&
          now_us - n.last_heartbeat_us > heartbeat_timeout_us_) {
        if (s.fault == DriveFault::kNone) {
          ++stats_.heartbeat_timeouts;
        }
        latch(n, DriveFault::kHeartbeatLost, 0);
      }
      if (s.phase == NodePhase::kOperational &&
          (s.power == PowerState::kFault || s.power == PowerState::kFaultReactionActive)) {
        latch(n, DriveFault::kDriveFault, s.last_emcy_code);
      }
    }
    AxisFeedback& a = out.axis[i];
    a.position_rad = units_.counts_to_rad(s.position_counts);
    a.fresh = !stopped_ && n.tpdo_this_cycle && s.phase == NodePhase::kOperational;
    a.enabled = !stopped_ && !bus_off && s.phase == NodePhase::kOperational &&
                s.power == PowerState::kOperationEnabled && s.fault != DriveFault::kFeedbackLost &&
                s.fault != DriveFault::kBusOff;
    a.fault = s.fault;
    a.error_code = s.error_code;
  }
  return bus_off ? Status::kBusOff : Status::kOk;
}

std::uint16_t Cia402Master::next_controlword(const Node& n, bool enable) const {
  const bool enabling = enable && n.status.fault == DriveFault::kNone;
  switch (n.status.power) {
    case PowerState::kOperationEnabled:
      return enable ? kCwEnableOperation : kCwDisableVoltage;
    case PowerState::kSwitchedOn:
      return enabling ? kCwEnableOperation : kCwDisableVoltage;
    case PowerState::kReadyToSwitchOn:
      return enabling ? kCwSwitchOn : kCwDisableVoltage;
    case PowerState::kSwitchOnDisabled:
      return enabling ? kCwShutdown : kCwDisableVoltage;
    case PowerState::kFault:
      // Bit 7 acts on its rising edge: 0x80 only after a word without it.
      return (enabling && (n.status.controlword & kCwFaultReset) == 0) ? kCwFaultReset : kCwDisableVoltage;
    default:
      return kCwDisableVoltage;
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
  const bool edge = cmd.enable && !last_enable_;
  last_enable_ = cmd.enable;
  if (edge) {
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
  if (bus_off) {
    ++stats_.bus_off_cycles;
    sync_sent_ = false;
    close_cycle();
    return Status::kBusOff;
  }
  ++stats_.cycles;
  Status result = Status::kOk;
  auto note = [&result](Status s) {
    if (s != Status::kOk && result == Status::kOk) {
      result = s;
    }
  };

  // Start-up and configuration: NMT and SDO frames first.
  if (!started_) {
    if (options_.reset_nodes_on_start) {
      const Status s = send(encode_nmt(NmtCommand::kResetCommunication, 0));
      note(s);
      if (s == Status::kOk) {
        started_ = true;
        for (Node& n : nodes_) {
          enter(n, NodePhase::kWaitBoot, now_us);
        }
      }
    } else {
      started_ = true;
      for (Node& n : nodes_) {
        enter(n, NodePhase::kWaitBoot, now_us);
        n.booted = true;  // configure at once
      }
    }
  }
  for (Node& n : nodes_) {
    if (n.status.phase == NodePhase::kWaitBoot &&
        (n.booted || (now_us >= n.phase_since_us && now_us - n.phase_since_us >= options_.boot_timeout_us))) {
      restart_configuration(n, now_us);
    }
    if (n.status.phase == NodePhase::kConfiguring) {
      advance_configuration(n, now_us);
    }
  }

  // Cyclic: RPDO1 of every started drive, then the SYNC they latch it on.
  for (std::size_t i = 0; i < kNumArms; ++i) {
    Node& n = nodes_[i];
    if (!started_phase(n.status.phase)) {
      continue;
    }
    Rpdo1 p;
    p.controlword = next_controlword(n, cmd.enable);
    if (cmd.enable && n.status.power == PowerState::kOperationEnabled && p.controlword == kCwEnableOperation) {
      (void)units_.rad_s_to_counts_s(cmd.velocity_rad_s[i], p.target_velocity_counts_s);  // finite: checked
    }
    const Status s = send(encode_rpdo1(n.status.node_id, p));
    note(s);
    if (s == Status::kOk) {
      n.status.controlword = p.controlword;
      n.status.target_velocity_counts_s = p.target_velocity_counts_s;
    }
  }
  const Status sync = send(encode_sync());
  note(sync);
  sync_sent_ = sync == Status::kOk;
  close_cycle();
  return result;
}

Status Cia402Master::shutdown(std::uint64_t now_us) {
  if (!configured_) {
    return Status::kNotReady;
  }
  if (stopped_) {
    return Status::kOk;
  }
  Status result = Status::kOk;
  auto note = [&result](Status s) {
    if (s != Status::kOk && result == Status::kOk) {
      result = s;
    }
  };
  for (Node& n : nodes_) {
    if (!started_phase(n.status.phase)) {
      continue;
    }
    Rpdo1 p;
    p.controlword = n.status.power == PowerState::kOperationEnabled ? kCwQuickStop : kCwDisableVoltage;
    const Status s = send(encode_rpdo1(n.status.node_id, p));
    note(s);
    if (s == Status::kOk) {
      n.status.controlword = p.controlword;
      n.status.target_velocity_counts_s = 0;
    }
  }
  note(send(encode_sync()));
  note(send(encode_nmt(NmtCommand::kStop, 0)));
  for (Node& n : nodes_) {
    enter(n, NodePhase::kStopped, now_us);
    n.sdo.clear();
  }
  stopped_ = true;
  sync_sent_ = false;
  close_cycle();
  return result;
}

}  // namespace robotenis::canopen
