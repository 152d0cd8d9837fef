#include "host_sim/drive_side.hpp"

#include <cmath>

#include "drivers/canopen/codec.hpp"

namespace robotenis::host_sim {
namespace {

constexpr std::size_t kMemoryBusQueue = 64;       // frames each endpoint can hold
constexpr std::uint32_t kStandardIdMask = 0x7FF;  // an 11-bit identifier, exactly
constexpr std::uint16_t kEmcyOverCurrent = 0x2310;
constexpr std::uint32_t kCorruptedTpdos = 2;
constexpr std::uint16_t kGenericFault = 0x1000;  // CiA 301: generic error
constexpr std::size_t kMaxFaultRulesForJitter = can::kMaxFaultRules;

}  // namespace

const FaultKindInfo* fault_kinds(std::size_t& count) {
  using K = BusFault::Kind;
  static const FaultKindInfo kKinds[] = {
      {K::kHeartbeatStop, "heartbeat", false, nullptr, "the drive's heartbeats stop"},
      {K::kTpdoStop, "tpdo", false, nullptr, "the drive's TPDO1 (its position) stops"},
      {K::kEmcy, "emcy", false, nullptr, "the drive faults with an EMCY (overcurrent)"},
      {K::kBusOff, "bus-off", true, nullptr, "every controller on the bus goes bus-off"},
      {K::kCorruptTpdo, "corrupt-tpdo", false, nullptr, "two TPDO1 in a row arrive with a bad DLC"},
      {K::kDriveFault, "drive-fault", false, nullptr, "the drive goes to Fault by itself: statusword only, no EMCY"},
      {K::kEncoderJump, "encoder-jump", false, nullptr, "the reported position jumps by 0.05 rad and stays off"},
      {K::kEncoderFrozen, "encoder-frozen", false, nullptr, "the reported position stays where it was"},
      {K::kTorqueLost, "torque-lost", false, nullptr,
       "the drive stays in Operation enabled but delivers no torque (arm free)"},
      {K::kTorqueSaturated, "torque-saturated", false, nullptr, "the drive's torque limit falls to 10 % of its rating"},
      {K::kDelayedFrames, "delayed-frames", false, nullptr, "5 TPDO1 in a row arrive 1.5 periods late"},
      {K::kReorderedFrames, "reordered-frames", false, nullptr, "one TPDO1 arrives after the next one"},
      {K::kSyncJitter, "sync-jitter", true, nullptr, "12 of 40 SYNCs, irregularly, half a period late"},
      {K::kTickOverrun, "tick-overrun", true, nullptr, "the controller's tick arrives 5 periods late"},
      {K::kTargetStreamStop, "target-stream-stop", true, nullptr,
       "the target mode's stream stops (no target sent any more) while the robot flies to a target"},
  };
  count = sizeof kKinds / sizeof kKinds[0];
  return kKinds;
}

const FaultKindInfo* fault_kind_info(BusFault::Kind kind) {
  std::size_t n = 0;
  const FaultKindInfo* kinds = fault_kinds(n);
  for (std::size_t i = 0; i < n; ++i) {
    if (kinds[i].kind == kind) return &kinds[i];
  }
  return nullptr;
}

Result<BusFault::Kind> parse_bus_fault(const std::string& text) {
  std::size_t n = 0;
  const FaultKindInfo* kinds = fault_kinds(n);
  std::string names;
  for (std::size_t i = 0; i < n; ++i) {
    if (text == kinds[i].name) {
      if (kinds[i].not_applicable != nullptr) {
        return make_error(Status::kInvalidArgument, "'%s' is not applicable: %s", text.c_str(),
                          kinds[i].not_applicable);
      }
      return kinds[i].kind;
    }
    if (kinds[i].not_applicable == nullptr) names += std::string(names.empty() ? "" : ", ") + kinds[i].name;
  }
  return make_error(Status::kInvalidArgument, "'%s' is not one of %s", text.c_str(), names.c_str());
}

Result<std::unique_ptr<Plant>> make_plant(const RobotParams& params, const PlantOptions& options, const Vec3& start_m) {
  auto plant = std::make_unique<Plant>();
  ROBOTENIS_TRY(plant->configure(params, options));
  ROBOTENIS_TRY(plant->reset(start_m));
  return plant;
}

Result<std::unique_ptr<SimulatedRobot>> SimulatedRobot::make(const RobotParams& params,
                                                             const PlantOptions& plant_options, const Vec3& start_m,
                                                             SimBus bus) {
  std::unique_ptr<SimulatedRobot> robot(new SimulatedRobot());
  PlantOptions with_brakes = plant_options;
  with_brakes.brakes = true;  // a robot's arms have holding brakes
  ROBOTENIS_ASSIGN_OR_RETURN(robot->plant_, make_plant(params, with_brakes, start_m));
  if (bus == SimBus::kDirect) {
    robot->direct_ = std::make_unique<DirectDrives>(*robot->plant_);
    robot->direct_->set_brakes(true);  // the arms are held while the drives are disabled, as over CAN
  } else {
    ROBOTENIS_TRY(robot->build_can(params));
  }
  return robot;
}

Result<void> SimulatedRobot::build_can(const RobotParams& params) {
  memory_bus_ = std::make_unique<can::MemoryBus>(kMemoryBusQueue, kMemoryBusQueue);
  master_endpoint_ = &memory_bus_->attach();
  master_ = std::make_unique<canopen::Cia402Master>(*master_endpoint_);
  nodes_ = std::make_unique<SimulatedDriveBus>(*memory_bus_, *plant_, params);
  nodes_->set_brakes(true);  // the arms are held while the drives come up, as a robot's brakes hold them
  return master_->configure(params);
}

DrivePort& SimulatedRobot::port() {
  if (direct_) return *direct_;
  return *master_;
}

void SimulatedRobot::begin_tick(std::uint64_t now_us) {
  if (memory_bus_) memory_bus_->set_time_us(now_us);
}

void SimulatedRobot::sample_load() {
  if (!master_ || !master_->operational()) return;
  load_sum_ += master_->stats().last_cycle_load;
  ++load_n_;
}

void SimulatedRobot::advance(std::uint64_t now_us) {
  if (direct_) {
    direct_->advance_one_tick();
  } else {
    nodes_->advance_one_tick(now_us);
  }
}

namespace {

/// The SYNCs (1-based, counted from the injection) that arrive late: irregular, 12 of kJitterWindow.
constexpr std::uint32_t kLateSyncs[] = {1, 2, 5, 9, 10, 14, 19, 23, 24, 30, 35, 38};
static_assert(sizeof kLateSyncs / sizeof kLateSyncs[0] <= kMaxFaultRulesForJitter, "fits the bus's fault table");

}  // namespace

void SimulatedRobot::inject(const BusFault& f, const RobotParams& params) {
  if (!memory_bus_ || f.axis < 1 || f.axis > kNumArms) return;
  const int axis = f.axis - 1;
  const std::uint32_t node = params.can.node_ids[static_cast<std::size_t>(axis)];
  const auto period_us = static_cast<std::uint64_t>(std::llround(params.control_period_s * 1e6));
  can::FaultRule rule;
  rule.mask = kStandardIdMask;
  switch (f.kind) {
    case BusFault::Kind::kNone:
    case BusFault::Kind::kTickOverrun:
    case BusFault::Kind::kTargetStreamStop: return;
    case BusFault::Kind::kHeartbeatStop: rule.id = canopen::kCobHeartbeatBase + node; break;
    case BusFault::Kind::kTpdoStop: rule.id = canopen::kCobTpdo1Base + node; break;
    case BusFault::Kind::kCorruptTpdo:
      rule.id = canopen::kCobTpdo1Base + node;
      rule.action = can::FaultAction::kCorruptDlc;
      rule.count = kCorruptedTpdos;
      break;
    case BusFault::Kind::kDelayedFrames:
    case BusFault::Kind::kReorderedFrames:
      rule.id = canopen::kCobTpdo1Base + node;
      rule.action = can::FaultAction::kDelay;
      rule.delay_us = period_us + period_us / 2;
      rule.count = f.kind == BusFault::Kind::kDelayedFrames ? kDelayedFrameCount : 1;
      break;
    case BusFault::Kind::kSyncJitter:
      for (const std::uint32_t n : kLateSyncs) {
        can::FaultRule late;
        late.mask = kStandardIdMask;
        late.id = canopen::kCobSync;
        late.action = can::FaultAction::kDelay;
        late.delay_us = period_us / 2;
        late.first = n;
        late.count = 1;
        (void)memory_bus_->add_fault(late);
      }
      return;
    case BusFault::Kind::kEmcy: nodes_->node(axis).inject_fault(kEmcyOverCurrent); return;
    case BusFault::Kind::kDriveFault: nodes_->node(axis).inject_fault(kGenericFault, false); return;
    case BusFault::Kind::kBusOff: memory_bus_->force_bus_off(true); return;
    case BusFault::Kind::kEncoderJump: {
      const double counts_per_rad =
          params.drive.encoder_counts_per_motor_rev * params.drive.gear_ratio / (2.0 * 3.14159265358979323846);
      nodes_->jump_encoder(axis, std::llround(kEncoderJumpRad * counts_per_rad));
      return;
    }
    case BusFault::Kind::kEncoderFrozen: nodes_->freeze_encoder(axis); return;
    case BusFault::Kind::kTorqueLost: (void)plant_->set_torque_limit_scale(axis, 0.0); return;
    case BusFault::Kind::kTorqueSaturated: (void)plant_->set_torque_limit_scale(axis, kSaturatedTorqueScale); return;
  }
  // A full fault table would leave the run without its fault: the test that asked for it then fails.
  (void)memory_bus_->add_fault(rule);
}

std::string SimulatedRobot::drive_states() const {
  std::string s;
  for (int i = 0; i < kNumArms; ++i) {
    if (i > 0) s += ", ";
    if (direct_) {
      s += direct_->due_command().enable ? "enabled" : "disabled";
    } else {
      s += to_string(nodes_->node(i).power_state());
    }
  }
  return s;
}

bool SimulatedRobot::all_disabled() const {
  if (direct_) return !direct_->due_command().enable;
  for (int i = 0; i < kNumArms; ++i) {
    if (nodes_->node(i).enabled()) return false;
  }
  return true;
}

BusReport SimulatedRobot::bus_report() const {
  BusReport r;
  if (!master_) return r;
  const canopen::MasterStats& m = master_->stats();
  r.load_percent = load_n_ > 0 ? 100.0 * load_sum_ / static_cast<double>(load_n_) : 0.0;
  r.load_max_percent = 100.0 * m.max_operational_load;
  r.frames_sent = m.frames_sent;
  r.frames_received = m.frames_received;
  // Frames the controller's CAN endpoint refused (bad DLC) and frames the master could not decode.
  r.malformed = m.malformed_frames + master_endpoint_->counters().malformed;
  r.missed_tpdo = m.missed_tpdo;
  r.sdo_transfers = m.sdo_transfers;
  return r;
}

Result<std::unique_ptr<PlantPeer>> PlantPeer::make(const RobotParams& params, std::unique_ptr<Plant> plant,
                                                   const std::array<can::CanBus*, kNumArms>& buses,
                                                   const PlantPeerOptions& options) {
  if (!plant) return make_error(Status::kInvalidArgument, "the simulated drives have no plant");
  for (const can::CanBus* b : buses) {
    if (b == nullptr) return make_error(Status::kInvalidArgument, "a simulated drive has no bus");
  }
  std::unique_ptr<PlantPeer> peer(new PlantPeer());
  peer->plant_ = std::move(plant);
  peer->drives_ = std::make_unique<SimulatedDriveBus>(buses, *peer->plant_, params, options.quick_stop_time_us,
                                                      options.sync_timeout_us);
  peer->drives_->set_brakes(options.brakes);
  return peer;
}

std::uint64_t PlantPeer::service(std::uint64_t now_us) {
  // One period per SYNC, each with the command its drives latched at that SYNC and answered with
  // that SYNC's TPDOs, also after a stall left several queued: as drives apply every RPDO at its
  // own SYNC. (Integrating a whole backlog with its last command only, and answering it once,
  // held a command for tens of periods and made the loop over the bus unstable.)
  constexpr std::uint64_t kMaxPeriodsPerCall = 200;  // the rest on the next call (its poll returns at once)
  std::uint64_t n = 0;
  while (n < kMaxPeriodsPerCall && drives_->process_frames_to_sync(now_us)) {
    drives_->finish_period();
    ++n;
  }
  periods_ += n;
  return n;
}

}  // namespace robotenis::host_sim
