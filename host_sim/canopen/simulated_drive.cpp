#include "host_sim/canopen/simulated_drive.hpp"

#include <cmath>

namespace robotenis::host_sim {
namespace {

// CiA 301 COB-ID bases and object indices, spelled out here on purpose: this
// file does not share code with the master it is tested against.
constexpr std::uint32_t kNmtId = 0x000;
constexpr std::uint32_t kSyncId = 0x080;
constexpr std::uint32_t kEmcyBase = 0x080;
constexpr std::uint32_t kTpdo1Base = 0x180;
constexpr std::uint32_t kRpdo1Base = 0x200;
constexpr std::uint32_t kSdoTxBase = 0x580;
constexpr std::uint32_t kSdoRxBase = 0x600;
constexpr std::uint32_t kHeartbeatBase = 0x700;
constexpr std::uint32_t kInvalid = 0x80000000U;

constexpr std::uint32_t kAbortCommand = 0x05040001;
constexpr std::uint32_t kAbortReadOnly = 0x06010002;
constexpr std::uint32_t kAbortNoObject = 0x06020000;
constexpr std::uint32_t kAbortNotMappable = 0x06040041;
constexpr std::uint32_t kAbortPdoLength = 0x06040042;
constexpr std::uint32_t kAbortLength = 0x06070010;
constexpr std::uint32_t kAbortNoSub = 0x06090011;
constexpr std::uint32_t kAbortRange = 0x06090030;
constexpr std::uint32_t kAbortState = 0x08000022;

constexpr std::uint32_t kDeviceType = 0x00020192;  // CiA 402 drive

// Mappable objects, as index << 16 | sub << 8 | bits.
constexpr std::uint32_t kMapControlword = 0x60400010;
constexpr std::uint32_t kMapTargetVelocity = 0x60FF0020;
constexpr std::uint32_t kMapMode = 0x60600008;
constexpr std::uint32_t kMapStatusword = 0x60410010;
constexpr std::uint32_t kMapPosition = 0x60640020;
constexpr std::uint32_t kMapModeDisplay = 0x60610008;

bool mappable(bool receive, std::uint32_t entry) {
  return receive ? (entry == kMapControlword || entry == kMapTargetVelocity || entry == kMapMode)
                 : (entry == kMapStatusword || entry == kMapPosition || entry == kMapModeDisplay);
}

std::uint32_t le32(const std::array<std::uint8_t, 8>& d, std::size_t at) {
  return std::uint32_t{d[at]} | (std::uint32_t{d[at + 1]} << 8) | (std::uint32_t{d[at + 2]} << 16) |
         (std::uint32_t{d[at + 3]} << 24);
}

std::int32_t as_i32(std::uint32_t v) {
  return v < 0x80000000U ? static_cast<std::int32_t>(v) : -static_cast<std::int32_t>(~v) - 1;
}

std::int8_t as_i8(std::uint32_t v) {
  const auto b = static_cast<std::uint8_t>(v & 0xFFU);
  return b < 0x80U ? static_cast<std::int8_t>(b) : static_cast<std::int8_t>(-static_cast<int>(0x100U - b));
}

can::Frame frame(std::uint32_t id, std::uint8_t dlc) {
  can::Frame f;
  f.id = id;
  f.dlc = dlc;
  return f;
}

std::uint32_t mapped_bits(const SimPdo& p) {
  std::uint32_t bits = 0;
  for (std::size_t i = 0; i < p.count && i < p.map.size(); ++i) {
    bits += p.map[i] & 0xFFU;
  }
  return bits;
}

}  // namespace

const char* to_string(SimNmtState s) {
  switch (s) {
    case SimNmtState::kInitialising: return "initialising";
    case SimNmtState::kPreOperational: return "pre-operational";
    case SimNmtState::kOperational: return "operational";
    case SimNmtState::kStopped: return "stopped";
  }
  return "unknown";
}

const char* to_string(SimPowerState s) {
  switch (s) {
    case SimPowerState::kNotReadyToSwitchOn: return "not ready to switch on";
    case SimPowerState::kSwitchOnDisabled: return "switch on disabled";
    case SimPowerState::kReadyToSwitchOn: return "ready to switch on";
    case SimPowerState::kSwitchedOn: return "switched on";
    case SimPowerState::kOperationEnabled: return "operation enabled";
    case SimPowerState::kQuickStopActive: return "quick stop active";
    case SimPowerState::kFaultReactionActive: return "fault reaction active";
    case SimPowerState::kFault: return "fault";
  }
  return "unknown";
}

SimulatedCia402Drive::SimulatedCia402Drive(can::CanBus& bus, const SimDriveOptions& options)
    : bus_(bus), options_(options) {
  const double c = options.drive.encoder_counts_per_motor_rev * options.drive.gear_ratio / (2.0 * kPi);
  counts_per_rad_ = (std::isfinite(c) && c > 0.0) ? c : 1.0;
  reset_communication_objects();
}

void SimulatedCia402Drive::reset_communication_objects() {
  const std::uint32_t id = options_.node_id;
  od_.heartbeat_ms = 0;
  od_.rpdo1 = SimPdo{kRpdo1Base + id, 255, 1, {kMapControlword, 0, 0, 0}};
  od_.tpdo1 = SimPdo{kTpdo1Base + id, 255, 1, {kMapStatusword, 0, 0, 0}};
  rpdo_pending_ = false;
  tpdo_due_ = false;
  sync_count_ = 0;
}

void SimulatedCia402Drive::boot(std::uint64_t now_us, bool reset_application) {
  if (reset_application) {
    od_ = SimObjects{};
    fault_active_ = false;
    fault_code_ = 0;
    latched_target_ = 0;
    enter_power(SimPowerState::kSwitchOnDisabled, now_us);
  } else if (power_ == SimPowerState::kOperationEnabled) {
    enter_power(SimPowerState::kQuickStopActive, now_us);
  }
  reset_communication_objects();
  nmt_ = SimNmtState::kPreOperational;
  booted_ = true;
  last_heartbeat_us_ = now_us;
  can::Frame f = frame(kHeartbeatBase + options_.node_id, 1);
  f.data[0] = 0x00;  // boot-up
  send_frame(f);
}

void SimulatedCia402Drive::send_frame(const can::Frame& f) {
  if (bus_.send(f) != Status::kOk) {
    ++stats_.send_failures;
  }
}

void SimulatedCia402Drive::send_emcy(std::uint16_t code, std::uint8_t error_register) {
  can::Frame f = frame(kEmcyBase + options_.node_id, 8);
  f.data[0] = static_cast<std::uint8_t>(code & 0xFFU);
  f.data[1] = static_cast<std::uint8_t>(code >> 8);
  f.data[2] = error_register;
  send_frame(f);
  ++stats_.emcys_sent;
}

void SimulatedCia402Drive::enter_power(SimPowerState s, std::uint64_t now_us) {
  power_ = s;
  power_since_us_ = now_us;
}

bool SimulatedCia402Drive::process(std::uint64_t now_us, bool up_to_sync) {
  if (!booted_) {
    boot(now_us, true);
  }
  const std::uint64_t syncs_before = stats_.syncs;
  can::Frame f;
  while (!(up_to_sync && stats_.syncs != syncs_before) && bus_.receive(f) == Status::kOk) {
    ++stats_.frames_received;
    handle(f, now_us);
  }
  // The fault reaction (here: power off at once) ends within the cycle.
  if (power_ == SimPowerState::kFaultReactionActive) {
    enter_power(SimPowerState::kFault, now_us);
  }
  if (power_ == SimPowerState::kQuickStopActive && now_us - power_since_us_ >= options_.quick_stop_time_us) {
    enter_power(SimPowerState::kSwitchOnDisabled, now_us);
  }
  // Communication watchdog: the master's SYNC is this drive's sign of life.
  if (power_ == SimPowerState::kOperationEnabled && options_.sync_timeout_us > 0) {
    const std::uint64_t since = power_since_us_ > last_sync_us_ ? power_since_us_ : last_sync_us_;
    if (now_us > since + options_.sync_timeout_us) {
      ++stats_.sync_timeouts;
      inject_fault(0x8130);  // CiA 301: life guard / heartbeat error
      enter_power(SimPowerState::kFault, now_us);
    }
  }
  if (od_.heartbeat_ms > 0 && nmt_ != SimNmtState::kInitialising &&
      now_us - last_heartbeat_us_ >= std::uint64_t{od_.heartbeat_ms} * 1000U) {
    can::Frame hb = frame(kHeartbeatBase + options_.node_id, 1);
    hb.data[0] = nmt_ == SimNmtState::kOperational ? 0x05 : (nmt_ == SimNmtState::kStopped ? 0x04 : 0x7F);
    send_frame(hb);
    ++stats_.heartbeats_sent;
    last_heartbeat_us_ = now_us;
  }
  return stats_.syncs != syncs_before;
}

void SimulatedCia402Drive::handle(const can::Frame& f, std::uint64_t now_us) {
  if (f.extended || f.remote) {
    return;
  }
  if (f.id == kNmtId) {
    handle_nmt(f, now_us);
  } else if (f.id == kSyncId) {
    if (f.dlc != 0) {
      ++stats_.malformed;
      return;
    }
    handle_sync(now_us);
  } else if (f.id == kSdoRxBase + options_.node_id) {
    handle_sdo(f, now_us);
  } else if ((od_.rpdo1.cob_id & kInvalid) == 0 && f.id == (od_.rpdo1.cob_id & 0x7FFU)) {
    handle_rpdo(f, now_us);
  }
  // Everything else is for other nodes.
}

void SimulatedCia402Drive::handle_nmt(const can::Frame& f, std::uint64_t now_us) {
  if (f.dlc != 2) {
    ++stats_.malformed;
    return;
  }
  if (f.data[1] != 0 && f.data[1] != options_.node_id) {
    return;
  }
  ++stats_.nmt_commands;
  switch (f.data[0]) {
    case 0x01: nmt_ = SimNmtState::kOperational; break;
    case 0x02:
      leave_operational(now_us);
      nmt_ = SimNmtState::kStopped;
      break;
    case 0x80:
      leave_operational(now_us);
      nmt_ = SimNmtState::kPreOperational;
      break;
    case 0x81: boot(now_us, true); break;
    case 0x82: boot(now_us, false); break;
    default: ++stats_.malformed; break;
  }
}

void SimulatedCia402Drive::leave_operational(std::uint64_t now_us) {
  if (power_ == SimPowerState::kOperationEnabled) {
    enter_power(SimPowerState::kQuickStopActive, now_us);
  }
  rpdo_pending_ = false;
  tpdo_due_ = false;
}

void SimulatedCia402Drive::handle_sync(std::uint64_t now_us) {
  ++stats_.syncs;
  last_sync_us_ = now_us;
  if (nmt_ != SimNmtState::kOperational) {
    return;
  }
  ++sync_count_;
  if (rpdo_pending_) {
    rpdo_pending_ = false;
    if (pending_has_mode_) {
      od_.mode = pending_mode_;
    }
    od_.target_velocity = pending_target_;
    write_controlword(pending_controlword_, now_us);
  }
  // CSV: the target of this SYNC.
  latched_target_ = od_.target_velocity;
  const std::uint8_t type = od_.tpdo1.transmission_type;
  if ((od_.tpdo1.cob_id & kInvalid) == 0 && od_.tpdo1.count > 0 && type >= 1 && type <= 240 &&
      sync_count_ % type == 0) {
    tpdo_due_ = true;
  }
}

void SimulatedCia402Drive::handle_rpdo(const can::Frame& f, std::uint64_t now_us) {
  if (nmt_ != SimNmtState::kOperational || od_.rpdo1.count == 0) {
    return;
  }
  if (f.dlc * 8U != mapped_bits(od_.rpdo1)) {
    ++stats_.rpdo_length_errors;
    return;
  }
  ++stats_.rpdo_received;
  std::size_t at = 0;
  std::uint16_t cw = od_.controlword;
  std::int32_t target = od_.target_velocity;
  pending_has_mode_ = false;
  for (std::size_t i = 0; i < od_.rpdo1.count; ++i) {
    const std::uint32_t e = od_.rpdo1.map[i];
    if (e == kMapControlword) {
      cw = static_cast<std::uint16_t>(f.data[at] | (f.data[at + 1] << 8));
      at += 2;
    } else if (e == kMapTargetVelocity) {
      target = as_i32(le32(f.data, at));
      at += 4;
    } else if (e == kMapMode) {
      pending_mode_ = as_i8(f.data[at]);
      pending_has_mode_ = true;
      at += 1;
    }
  }
  const std::uint8_t type = od_.rpdo1.transmission_type;
  if (type <= 240) {
    pending_controlword_ = cw;
    pending_target_ = target;
    rpdo_pending_ = true;
  } else {
    if (pending_has_mode_) {
      od_.mode = pending_mode_;
    }
    od_.target_velocity = target;
    write_controlword(cw, now_us);
  }
}

void SimulatedCia402Drive::write_controlword(std::uint16_t cw, std::uint64_t now_us) {
  const bool fault_reset_edge = (cw & 0x80U) != 0 && (od_.controlword & 0x80U) == 0;
  od_.controlword = cw;
  const bool shutdown = (cw & 0x87U) == 0x06U;
  const bool switch_on = (cw & 0x8FU) == 0x07U;  // also "disable operation"
  const bool enable_op = (cw & 0x8FU) == 0x0FU;
  const bool disable_voltage = (cw & 0x82U) == 0x00U;
  const bool quick_stop = (cw & 0x86U) == 0x02U;
  switch (power_) {
    case SimPowerState::kNotReadyToSwitchOn: break;
    case SimPowerState::kSwitchOnDisabled:
      if (shutdown) enter_power(SimPowerState::kReadyToSwitchOn, now_us);
      break;
    case SimPowerState::kReadyToSwitchOn:
      if (switch_on) enter_power(SimPowerState::kSwitchedOn, now_us);
      else if (enable_op) enter_power(SimPowerState::kOperationEnabled, now_us);  // transitions 3 + 4
      else if (disable_voltage || quick_stop) enter_power(SimPowerState::kSwitchOnDisabled, now_us);
      break;
    case SimPowerState::kSwitchedOn:
      if (enable_op) enter_power(SimPowerState::kOperationEnabled, now_us);
      else if (shutdown) enter_power(SimPowerState::kReadyToSwitchOn, now_us);
      else if (disable_voltage || quick_stop) enter_power(SimPowerState::kSwitchOnDisabled, now_us);
      break;
    case SimPowerState::kOperationEnabled:
      if (switch_on) enter_power(SimPowerState::kSwitchedOn, now_us);
      else if (shutdown) enter_power(SimPowerState::kReadyToSwitchOn, now_us);
      else if (disable_voltage) enter_power(SimPowerState::kSwitchOnDisabled, now_us);
      else if (quick_stop) enter_power(SimPowerState::kQuickStopActive, now_us);
      break;
    case SimPowerState::kQuickStopActive:
      if (disable_voltage) enter_power(SimPowerState::kSwitchOnDisabled, now_us);
      break;
    case SimPowerState::kFaultReactionActive: break;
    case SimPowerState::kFault:
      if (fault_reset_edge) {
        fault_active_ = false;
        fault_code_ = 0;
        od_.error_register = 0;
        send_emcy(0x0000, 0);  // error reset
        enter_power(SimPowerState::kSwitchOnDisabled, now_us);
      }
      break;
  }
}

void SimulatedCia402Drive::inject_fault(std::uint16_t error_code, bool with_emcy) {
  fault_active_ = true;
  fault_code_ = error_code;
  od_.error_register = 0x01;  // generic error
  if (power_ != SimPowerState::kFault) {
    enter_power(SimPowerState::kFaultReactionActive, power_since_us_);
  }
  if (with_emcy && (nmt_ == SimNmtState::kPreOperational || nmt_ == SimNmtState::kOperational)) {
    send_emcy(error_code, od_.error_register);
  }
}

void SimulatedCia402Drive::publish_feedback() {
  if (!tpdo_due_) {
    return;
  }
  tpdo_due_ = false;
  if (nmt_ != SimNmtState::kOperational) {
    return;
  }
  const SimPdo& p = od_.tpdo1;
  can::Frame f = frame(p.cob_id & 0x7FFU, static_cast<std::uint8_t>(mapped_bits(p) / 8U));
  std::size_t at = 0;
  const std::uint16_t sw = statusword();
  const auto pos = static_cast<std::uint32_t>(position_actual());
  for (std::size_t i = 0; i < p.count; ++i) {
    const std::uint32_t e = p.map[i];
    if (e == kMapStatusword) {
      f.data[at++] = static_cast<std::uint8_t>(sw & 0xFFU);
      f.data[at++] = static_cast<std::uint8_t>(sw >> 8);
    } else if (e == kMapPosition) {
      for (std::size_t b = 0; b < 4; ++b) {
        f.data[at++] = static_cast<std::uint8_t>((pos >> (8 * b)) & 0xFFU);
      }
    } else if (e == kMapModeDisplay) {
      f.data[at++] = static_cast<std::uint8_t>(od_.mode);
    }
  }
  send_frame(f);
  ++stats_.tpdos_sent;
}

std::uint16_t SimulatedCia402Drive::statusword() const {
  // CiA 402-2 table 30; bit 4 voltage enabled, bit 9 remote.
  std::uint16_t sw = 0;
  switch (power_) {
    case SimPowerState::kNotReadyToSwitchOn: sw = 0x0000; break;
    case SimPowerState::kSwitchOnDisabled: sw = 0x0040; break;
    case SimPowerState::kReadyToSwitchOn: sw = 0x0031; break;
    case SimPowerState::kSwitchedOn: sw = 0x0033; break;
    case SimPowerState::kOperationEnabled: sw = 0x0037; break;
    case SimPowerState::kQuickStopActive: sw = 0x0017; break;
    case SimPowerState::kFaultReactionActive: sw = 0x003F; break;
    case SimPowerState::kFault: sw = 0x0018; break;
  }
  return static_cast<std::uint16_t>(sw | 0x0200U);
}

std::int32_t SimulatedCia402Drive::position_actual() const {
  // The low 32 bits, two's complement.
  return as_i32(static_cast<std::uint32_t>(static_cast<std::uint64_t>(position_counts_) & 0xFFFFFFFFU));
}

double SimulatedCia402Drive::velocity_ref_rad_s() const {
  if (power_ != SimPowerState::kOperationEnabled || od_.mode != 9) {
    return 0.0;
  }
  return static_cast<double>(latched_target_) / counts_per_rad_;
}

bool SimulatedCia402Drive::enabled() const {
  return power_ == SimPowerState::kOperationEnabled || power_ == SimPowerState::kQuickStopActive;
}

// ---- SDO server ----

void SimulatedCia402Drive::handle_sdo(const can::Frame& f, std::uint64_t now_us) {
  if (nmt_ != SimNmtState::kPreOperational && nmt_ != SimNmtState::kOperational) {
    return;
  }
  if (f.dlc != 8) {
    ++stats_.malformed;
    return;
  }
  ++stats_.sdo_requests;
  const std::uint8_t cs = f.data[0];
  const auto index = static_cast<std::uint16_t>(f.data[1] | (f.data[2] << 8));
  const std::uint8_t sub = f.data[3];
  can::Frame r = frame(kSdoTxBase + options_.node_id, 8);
  r.data[1] = f.data[1];
  r.data[2] = f.data[2];
  r.data[3] = sub;
  std::uint32_t abort = 0;
  const unsigned ccs = cs >> 5;
  if (ccs == 4) {
    return;  // the client aborted: nothing to answer
  }
  if (ccs == 1 && (cs & 0x02U) != 0) {  // expedited download
    const bool s = (cs & 0x01U) != 0;
    const auto size = static_cast<std::uint8_t>(s ? 4U - ((cs >> 2) & 0x03U) : 4U);
    std::uint32_t value = le32(f.data, 4);
    if (size < 4) {
      value &= (1U << (8U * size)) - 1U;
    }
    abort = write_object(index, sub, value, size, s, now_us);
    if (abort == 0) {
      r.data[0] = 0x60;
    }
  } else if (ccs == 2) {  // upload
    std::uint32_t value = 0;
    std::uint8_t size = 0;
    abort = read_object(index, sub, value, size);
    if (abort == 0) {
      r.data[0] = static_cast<std::uint8_t>(0x43U | ((4U - size) << 2));
      for (std::size_t b = 0; b < 4; ++b) {
        r.data[4 + b] = b < size ? static_cast<std::uint8_t>((value >> (8 * b)) & 0xFFU) : std::uint8_t{0};
      }
    }
  } else {
    abort = kAbortCommand;  // segmented or block transfers are not served
  }
  if (abort != 0) {
    r.data[0] = 0x80;
    for (std::size_t b = 0; b < 4; ++b) {
      r.data[4 + b] = static_cast<std::uint8_t>((abort >> (8 * b)) & 0xFFU);
    }
    ++stats_.sdo_aborts_sent;
    stats_.last_abort_code = abort;
  }
  send_frame(r);
}

std::uint32_t SimulatedCia402Drive::read_object(std::uint16_t index, std::uint8_t sub, std::uint32_t& value,
                                                std::uint8_t& size) const {
  auto one = [&](std::uint32_t v, std::uint8_t n) -> std::uint32_t {
    if (sub != 0) return kAbortNoSub;
    value = v;
    size = n;
    return 0;
  };
  auto pdo_comm = [&](const SimPdo& p) -> std::uint32_t {
    switch (sub) {
      case 0:
        value = 2;
        size = 1;
        return 0;
      case 1:
        value = p.cob_id;
        size = 4;
        return 0;
      case 2:
        value = p.transmission_type;
        size = 1;
        return 0;
      default: return kAbortNoSub;
    }
  };
  auto pdo_map = [&](const SimPdo& p) -> std::uint32_t {
    if (sub == 0) {
      value = p.count;
      size = 1;
      return 0;
    }
    if (sub > p.map.size()) return kAbortNoSub;
    value = p.map[sub - 1U];
    size = 4;
    return 0;
  };
  switch (index) {
    case 0x1000: return one(kDeviceType, 4);
    case 0x1001: return one(od_.error_register, 1);
    case 0x1017: return one(od_.heartbeat_ms, 2);
    case 0x1400: return pdo_comm(od_.rpdo1);
    case 0x1600: return pdo_map(od_.rpdo1);
    case 0x1800: return pdo_comm(od_.tpdo1);
    case 0x1A00: return pdo_map(od_.tpdo1);
    case 0x6040: return one(od_.controlword, 2);
    case 0x6041: return one(statusword(), 2);
    case 0x6060:  // modes of operation, and its display: the same value
    case 0x6061: return one(static_cast<std::uint8_t>(od_.mode), 1);
    case 0x6064: return one(static_cast<std::uint32_t>(position_actual()), 4);
    case 0x60FF: return one(static_cast<std::uint32_t>(od_.target_velocity), 4);
    case 0x6072: return one(od_.max_torque_permille, 2);
    case 0x607F: return one(od_.max_profile_velocity, 4);
    case 0x6083: return one(od_.profile_acceleration, 4);
    case 0x6084: return one(od_.profile_deceleration, 4);
    case 0x6085: return one(od_.quick_stop_deceleration, 4);
    case 0x60C2:
      switch (sub) {
        case 0:
          value = 2;
          size = 1;
          return 0;
        case 1:
          value = od_.interp_units;
          size = 1;
          return 0;
        case 2:
          value = static_cast<std::uint8_t>(od_.interp_index);
          size = 1;
          return 0;
        default: return kAbortNoSub;
      }
    default: return kAbortNoObject;
  }
}

std::uint32_t SimulatedCia402Drive::write_pdo(SimPdo& pdo, bool receive, std::uint16_t index, std::uint8_t sub,
                                              std::uint32_t value, std::uint8_t size, bool size_indicated) {
  const bool comm = index == 0x1400 || index == 0x1800;
  auto size_ok = [&](std::uint8_t n) { return !size_indicated || size == n; };
  if (comm) {
    switch (sub) {
      case 0: return kAbortReadOnly;
      case 1: {
        if (!size_ok(4)) return kAbortLength;
        if ((value & 0x20000000U) != 0 || (value & 0x1FFFF800U) != 0) return kAbortRange;  // no 29-bit ids
        const bool was_valid = (pdo.cob_id & kInvalid) == 0;
        const bool now_valid = (value & kInvalid) == 0;
        if (was_valid && now_valid && (value & 0x7FFU) != (pdo.cob_id & 0x7FFU)) return kAbortRange;
        pdo.cob_id = value;
        return 0;
      }
      case 2:
        if (!size_ok(1)) return kAbortLength;
        if (value > 240 && value != 254 && value != 255) return kAbortRange;
        pdo.transmission_type = static_cast<std::uint8_t>(value);
        return 0;
      default: return kAbortNoSub;
    }
  }
  if (sub > pdo.map.size()) return kAbortNoSub;
  if ((pdo.cob_id & kInvalid) == 0) return kAbortState;  // the PDO must be invalidated first
  if (sub == 0) {
    if (!size_ok(1)) return kAbortLength;
    if (value > pdo.map.size()) return kAbortRange;
    std::uint32_t bits = 0;
    for (std::size_t i = 0; i < value; ++i) {
      if (!mappable(receive, pdo.map[i])) return kAbortNotMappable;
      bits += pdo.map[i] & 0xFFU;
    }
    if (bits > 64) return kAbortPdoLength;
    pdo.count = static_cast<std::uint8_t>(value);
    return 0;
  }
  if (!size_ok(4)) return kAbortLength;
  if (pdo.count != 0) return kAbortState;  // entries change only with sub 0 = 0
  if (!mappable(receive, value)) return kAbortNotMappable;
  pdo.map[sub - 1U] = value;
  return 0;
}

namespace {
/// A plain UNSIGNED32 parameter at sub-index 0.
std::uint32_t write_u32(std::uint32_t& target, std::uint8_t sub, std::uint32_t value, bool size_ok) {
  if (sub != 0) return kAbortNoSub;
  if (!size_ok) return kAbortLength;
  target = value;
  return 0;
}
}  // namespace

std::uint32_t SimulatedCia402Drive::write_object(std::uint16_t index, std::uint8_t sub, std::uint32_t value,
                                                 std::uint8_t size, bool size_indicated, std::uint64_t now_us) {
  auto size_ok = [&](std::uint8_t n) { return !size_indicated || size == n; };
  switch (index) {
    case 0x1000:
    case 0x1001:
    case 0x6041:
    case 0x6061:
    case 0x6064: return sub == 0 ? kAbortReadOnly : kAbortNoSub;
    case 0x1017:
      if (sub != 0) return kAbortNoSub;
      if (!size_ok(2)) return kAbortLength;
      if (value > 0xFFFFU) return kAbortRange;
      od_.heartbeat_ms = static_cast<std::uint16_t>(value);
      last_heartbeat_us_ = now_us;
      return 0;
    case 0x1400:  // RPDO1 communication and mapping
    case 0x1600: return write_pdo(od_.rpdo1, true, index, sub, value, size, size_indicated);
    case 0x1800:  // TPDO1 communication and mapping
    case 0x1A00: return write_pdo(od_.tpdo1, false, index, sub, value, size, size_indicated);
    case 0x6040:
      if (sub != 0) return kAbortNoSub;
      if (!size_ok(2)) return kAbortLength;
      write_controlword(static_cast<std::uint16_t>(value), now_us);
      return 0;
    case 0x6060: {
      if (sub != 0) return kAbortNoSub;
      if (!size_ok(1)) return kAbortLength;
      const std::int8_t mode = as_i8(value);
      if (value > 0xFFU || (mode != 0 && mode != 9)) return kAbortRange;  // CSV only
      od_.mode = mode;
      return 0;
    }
    case 0x60C2:
      switch (sub) {
        case 0: return kAbortReadOnly;
        case 1:
          if (!size_ok(1)) return kAbortLength;
          od_.interp_units = static_cast<std::uint8_t>(value & 0xFFU);
          return 0;
        case 2: {
          if (!size_ok(1)) return kAbortLength;
          const std::int8_t idx = as_i8(value);
          if (idx > 63) return kAbortRange;  // CiA 402: -128..63
          od_.interp_index = idx;
          return 0;
        }
        default: return kAbortNoSub;
      }
    case 0x60FF:
      if (sub != 0) return kAbortNoSub;
      if (!size_ok(4)) return kAbortLength;
      od_.target_velocity = as_i32(value);
      return 0;
    case 0x6072:
      if (sub != 0) return kAbortNoSub;
      if (!size_ok(2)) return kAbortLength;
      if (value > 0xFFFFU) return kAbortRange;
      od_.max_torque_permille = static_cast<std::uint16_t>(value);
      return 0;
    case 0x607F: return write_u32(od_.max_profile_velocity, sub, value, size_ok(4));
    case 0x6083: return write_u32(od_.profile_acceleration, sub, value, size_ok(4));
    case 0x6084: return write_u32(od_.profile_deceleration, sub, value, size_ok(4));
    case 0x6085: return write_u32(od_.quick_stop_deceleration, sub, value, size_ok(4));
    default: return kAbortNoObject;
  }
}

}  // namespace robotenis::host_sim
