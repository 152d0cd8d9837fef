#include "host_sim/drive_side.hpp"

#include "drivers/canopen/codec.hpp"

namespace robotenis::host_sim {
namespace {

constexpr std::size_t kMemoryBusQueue = 64;       // frames each endpoint can hold
constexpr std::uint32_t kStandardIdMask = 0x7FF;  // an 11-bit identifier, exactly
constexpr std::uint16_t kEmcyOverCurrent = 0x2310;
constexpr std::uint32_t kCorruptedTpdos = 2;

}  // namespace

Result<BusFault::Kind> parse_bus_fault(const std::string& text) {
  if (text == "heartbeat") return BusFault::Kind::kHeartbeatStop;
  if (text == "tpdo") return BusFault::Kind::kTpdoStop;
  if (text == "emcy") return BusFault::Kind::kEmcy;
  if (text == "bus-off") return BusFault::Kind::kBusOff;
  if (text == "corrupt-tpdo") return BusFault::Kind::kCorruptTpdo;
  return make_error(Status::kInvalidArgument, "'%s' is not one of heartbeat, tpdo, emcy, bus-off, corrupt-tpdo",
                    text.c_str());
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
  ROBOTENIS_ASSIGN_OR_RETURN(robot->plant_, make_plant(params, plant_options, start_m));
  if (bus == SimBus::kDirect) {
    robot->direct_ = std::make_unique<DirectDrives>(*robot->plant_);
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

void SimulatedRobot::inject(const BusFault& f, const RobotParams& params) {
  if (!memory_bus_ || f.axis < 1 || f.axis > kNumArms) return;
  const std::uint32_t node = params.can.node_ids[static_cast<std::size_t>(f.axis - 1)];
  can::FaultRule rule;
  rule.mask = kStandardIdMask;
  switch (f.kind) {
    case BusFault::Kind::kNone: return;
    case BusFault::Kind::kHeartbeatStop: rule.id = canopen::kCobHeartbeatBase + node; break;
    case BusFault::Kind::kTpdoStop: rule.id = canopen::kCobTpdo1Base + node; break;
    case BusFault::Kind::kCorruptTpdo:
      rule.id = canopen::kCobTpdo1Base + node;
      rule.action = can::FaultAction::kCorruptDlc;
      rule.count = kCorruptedTpdos;
      break;
    case BusFault::Kind::kEmcy: nodes_->node(f.axis - 1).inject_fault(kEmcyOverCurrent); return;
    case BusFault::Kind::kBusOff: memory_bus_->force_bus_off(true); return;
  }
  // A full fault table would leave the run without its fault: the test that asked for it then fails.
  (void)memory_bus_->add_fault(rule);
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
  peer->syncs_seen_ = peer->drives_->syncs();
  peer->brakes_ = options.brakes;
  return peer;
}

std::uint64_t PlantPeer::service(std::uint64_t now_us) {
  drives_->process_frames(now_us);
  const std::uint64_t syncs = drives_->syncs();
  if (syncs == syncs_seen_) return 0;
  const std::uint64_t n = syncs - syncs_seen_;
  bool held = brakes_;
  for (int i = 0; i < kNumArms; ++i) held = held && !drives_->node(i).enabled();
  for (; syncs_seen_ < syncs; ++syncs_seen_) {
    if (!held) plant_->tick();
  }
  periods_ += n;
  drives_->publish_feedback();
  return n;
}

}  // namespace robotenis::host_sim
