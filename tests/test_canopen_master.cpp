// The CiA 402 master against three simulated CiA 402 drives on the in-memory
// bus, in lock step: bring-up from boot to Operation enabled (cycles counted,
// objects read back from the drives' dictionaries), the one-tick delay of the
// command and of the feedback (against a plant driven directly by the
// DrivePort contract), each supervised fault, malformed frames, SDO aborts
// and timeouts during configuration, shutdown, and the bus load of one cycle
// counted from the frames a listening endpoint saw.
//
// The simulated drives share no code with the master (host_sim/canopen/ has
// its own byte handling), so a protocol mistake on one side shows.
#include <array>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <memory>
#include <vector>

#include "drive/drive_port.hpp"
#include "drivers/can/can_frame.hpp"
#include "drivers/can/memory_bus.hpp"
#include "drivers/canopen/cia402_master.hpp"
#include "drivers/canopen/codec.hpp"
#include "drivers/canopen/sdo_client.hpp"
#include "host_sim/canopen/simulated_drive.hpp"
#include "host_sim/canopen/simulated_drive_bus.hpp"
#include "host_sim/plant.hpp"

#include <CppUTest/TestHarness.h>

using namespace robotenis;
using namespace robotenis::canopen;
using robotenis::can::FaultAction;
using robotenis::can::FaultRule;
using robotenis::can::Frame;
using robotenis::can::MemoryBus;
using robotenis::host_sim::SimDriveOptions;
using robotenis::host_sim::SimNmtState;
using robotenis::host_sim::SimPowerState;
using robotenis::host_sim::SimulatedCia402Drive;

namespace {

#define STATUS_EQUAL(expected, actual) LONGS_EQUAL(static_cast<int>(expected), static_cast<int>(actual))
#define FAULT_EQUAL(expected, actual) STRCMP_EQUAL(to_string(expected), to_string(actual))

// Joint radians per motor count, written out: 2 pi / (131072 x 10).
constexpr double kRadPerCount = 2.0 * 3.14159265358979323846 / 1310720.0;

// The bring-up in cycles, counted from the protocol, not from the code:
//   tick 0       NMT reset communication; the drives answer with a boot-up
//   ticks 1..19  19 SDO transfers, one per cycle (request in write k, answer in read k+1):
//                0x6060, 0x60C2 x2, RPDO1 x7, TPDO1 x7, 0x1017, read-back 0x6061
//   tick 20      NMT start, first RPDO and SYNC
//   tick 21      read: first TPDO1, Switch on disabled -> shutdown
//   tick 22      read: Ready to switch on -> switch on
//   tick 23      read: Switched on -> enable operation
//   tick 24      read: Operation enabled
constexpr int kSdoTransfersPerNode = 19;
constexpr std::uint64_t kEnabledAtTick = 1 + kSdoTransfersPerNode + 1 + 3;

struct Rig {
  MemoryBus bus{64};
  MemoryBus::Endpoint& master_end = bus.attach();
  MemoryBus::Endpoint& sniffer = bus.attach(256);
  MemoryBus::Endpoint& rogue = bus.attach();  // sends foreign frames when a test wants
  std::array<MemoryBus::Endpoint*, kNumArms> drive_ends{};
  std::array<std::unique_ptr<SimulatedCia402Drive>, kNumArms> drives{};
  RobotParams params{};
  Cia402Master master{master_end};
  std::array<std::int64_t, kNumArms> position{};
  DriveFeedback fb{};
  DriveCommand cmd{};
  Status read_status = Status::kOk;
  Status write_status = Status::kOk;
  std::uint64_t tick = 0;
  std::vector<Frame> master_frames;  // sent by the master in this tick
  std::vector<Frame> drive_frames;   // sent by the drives in this tick
  std::vector<Frame> prev_drive_frames;
  std::vector<Frame> scratch;

  explicit Rig(const MasterOptions& options = MasterOptions{}) {
    for (std::size_t i = 0; i < kNumArms; ++i) {
      drive_ends[i] = &bus.attach();
      SimDriveOptions o;
      o.node_id = params.can.node_ids[i];
      drives[i] = std::make_unique<SimulatedCia402Drive>(*drive_ends[i], o);
    }
    master_frames.reserve(256);
    drive_frames.reserve(256);
    prev_drive_frames.reserve(256);
    scratch.reserve(256);
    const Error e = master.configure(params, options);
    STATUS_EQUAL(Status::kOk, e.code);
  }

  std::uint64_t now_us() const { return tick * 1000U; }

  void drain(std::vector<Frame>& into) {
    into.clear();
    Frame f;
    while (sniffer.receive(f) == Status::kOk) {
      into.push_back(f);
    }
  }
  // The controller's half of a tick.
  void master_phase() {
    bus.set_time_us(now_us());
    drain(scratch);  // nothing expected: everything was taken last tick
    read_status = master.read(now_us(), fb);
    write_status = master.write(now_us(), cmd);
    drain(master_frames);
  }
  // The drives' half: process, sample the position, publish.
  void drive_phase() {
    for (auto& d : drives) {
      d->process(now_us());
    }
    for (std::size_t i = 0; i < kNumArms; ++i) {
      drives[i]->set_position_counts(position[i]);
      drives[i]->publish_feedback();
    }
    prev_drive_frames.swap(drive_frames);
    drain(drive_frames);
    ++tick;
  }
  void step() {
    master_phase();
    drive_phase();
  }
  bool all_enabled() const {
    for (const AxisFeedback& a : fb.axis) {
      if (!a.enabled) return false;
    }
    return true;
  }
  // Runs with enable asked until every axis reports enabled; the tick of that read.
  std::uint64_t bring_up(std::uint64_t max_ticks = 200) {
    cmd.enable = true;
    while (tick < max_ticks) {
      const std::uint64_t t = tick;
      step();
      if (all_enabled()) return t;
    }
    return 0;
  }
  std::size_t count_sent(std::uint32_t id) const {
    std::size_t n = 0;
    for (const Frame& f : master_frames) n += f.id == id ? 1U : 0U;
    return n;
  }
};

std::int32_t le_i32(const Frame& f, std::size_t at) {
  const std::uint32_t v = std::uint32_t{f.data[at]} | (std::uint32_t{f.data[at + 1]} << 8) |
                          (std::uint32_t{f.data[at + 2]} << 16) | (std::uint32_t{f.data[at + 3]} << 24);
  return static_cast<std::int32_t>(static_cast<std::int64_t>(v) - (v >= 0x80000000U ? (std::int64_t{1} << 32) : 0));
}

}  // namespace

TEST_GROUP(CanopenMaster) {
  std::unique_ptr<Rig> rig;
  void setup() override { rig = std::make_unique<Rig>(); }
  void teardown() override { rig.reset(); }
};

TEST(CanopenMaster, BringsThreeDrivesFromBootToOperationEnabled) {
  Rig& r = *rig;
  r.cmd.enable = true;
  std::vector<std::uint32_t> sdo_requests_node1;  // (index << 8 | sub) in order
  std::vector<std::uint32_t> sdo_values_node1;
  std::array<std::size_t, kNumArms> sdo_requests{};
  std::array<int, kNumArms> nmt_start_tick{-1, -1, -1};
  std::vector<std::array<PowerState, kNumArms>> power_at_read;
  std::uint64_t enabled_at = 0;
  for (int k = 0; k < 60 && enabled_at == 0; ++k) {
    r.master_phase();
    std::array<PowerState, kNumArms> p{};
    for (int i = 0; i < kNumArms; ++i) p[static_cast<std::size_t>(i)] = r.master.node(i).power;
    power_at_read.push_back(p);
    if (r.all_enabled()) enabled_at = r.tick;
    for (const Frame& f : r.master_frames) {
      for (std::size_t i = 0; i < kNumArms; ++i) {
        const std::uint32_t id = r.params.can.node_ids[i];
        if (f.id == 0x600 + id) {
          ++sdo_requests[i];
          if (i == 0) {
            sdo_requests_node1.push_back((std::uint32_t{f.data[2]} << 16) | (std::uint32_t{f.data[1]} << 8) |
                                         f.data[3]);
            sdo_values_node1.push_back(static_cast<std::uint32_t>(le_i32(f, 4)));
          }
        }
        if (f.id == 0x000 && f.data[0] == 0x01 && f.data[1] == id) nmt_start_tick[i] = static_cast<int>(r.tick);
      }
    }
    if (k == 0) {
      // The first cycle resets every node's communication: 0x82 to node 0.
      LONGS_EQUAL(1, r.count_sent(0x000));
      LONGS_EQUAL(0x82, r.master_frames[0].data[0]);
      LONGS_EQUAL(0x00, r.master_frames[0].data[1]);
    }
    r.drive_phase();
  }
  LONGS_EQUAL(kEnabledAtTick, enabled_at);
  for (std::size_t i = 0; i < kNumArms; ++i) {
    LONGS_EQUAL(kSdoTransfersPerNode, sdo_requests[i]);
    LONGS_EQUAL(1 + kSdoTransfersPerNode, nmt_start_tick[i]);
  }
  // The power state machine walked one state per cycle.
  STRCMP_EQUAL("switch on disabled", to_string(power_at_read[21][0]));
  STRCMP_EQUAL("ready to switch on", to_string(power_at_read[22][1]));
  STRCMP_EQUAL("switched on", to_string(power_at_read[23][2]));
  STRCMP_EQUAL("operation enabled", to_string(power_at_read[24][0]));

  // The standard remapping order, seen on the bus for node 1: invalidate the
  // COB-ID (bit 31), count 0, entries, count, valid COB-ID.
  auto find = [&](std::uint32_t obj, std::uint32_t value, std::size_t from) {
    for (std::size_t k = from; k < sdo_requests_node1.size(); ++k) {
      if (sdo_requests_node1[k] == obj && sdo_values_node1[k] == value) return static_cast<int>(k);
    }
    return -1;
  };
  const int inval = find(0x140001, 0x80000201, 0);
  const int zero = find(0x160000, 0, 0);
  const int e1 = find(0x160001, 0x60400010, 0);
  const int e2 = find(0x160002, 0x60FF0020, 0);
  const int two = find(0x160000, 2, 0);
  const int valid = find(0x140001, 0x00000201, 0);
  CHECK(inval >= 0);
  CHECK(inval < zero && zero < e1 && e1 < e2 && e2 < two && two < valid);

  // What the drives' dictionaries hold now (each differs from its reset value).
  for (std::size_t i = 0; i < kNumArms; ++i) {
    const SimulatedCia402Drive& d = *r.drives[i];
    const auto& od = d.objects();
    const std::uint32_t id = r.params.can.node_ids[i];
    LONGS_EQUAL(9, od.mode);
    LONGS_EQUAL(1, od.interp_units);
    LONGS_EQUAL(-3, od.interp_index);
    LONGS_EQUAL(0x200 + id, od.rpdo1.cob_id);
    LONGS_EQUAL(1, od.rpdo1.transmission_type);
    LONGS_EQUAL(2, od.rpdo1.count);
    LONGS_EQUAL(0x60400010, od.rpdo1.map[0]);
    LONGS_EQUAL(0x60FF0020, od.rpdo1.map[1]);
    LONGS_EQUAL(0x180 + id, od.tpdo1.cob_id);
    LONGS_EQUAL(1, od.tpdo1.transmission_type);
    LONGS_EQUAL(2, od.tpdo1.count);
    LONGS_EQUAL(0x60410010, od.tpdo1.map[0]);
    LONGS_EQUAL(0x60640020, od.tpdo1.map[1]);
    LONGS_EQUAL(10, od.heartbeat_ms);
    CHECK(d.nmt_state() == SimNmtState::kOperational);
    CHECK(d.power_state() == SimPowerState::kOperationEnabled);
    LONGS_EQUAL(0, d.stats().sdo_aborts_sent);
    LONGS_EQUAL(0, d.stats().rpdo_length_errors);
    CHECK(r.master.node(static_cast<int>(i)).phase == NodePhase::kOperational);
    FAULT_EQUAL(DriveFault::kNone, r.fb.axis[i].fault);
    CHECK(r.fb.axis[i].fresh);
  }
  const MasterStats& s = r.master.stats();
  LONGS_EQUAL(3 * kSdoTransfersPerNode, s.sdo_transfers);
  LONGS_EQUAL(0, s.sdo_timeouts);
  LONGS_EQUAL(0, s.sdo_aborts);
  LONGS_EQUAL(0, s.malformed_frames);
  LONGS_EQUAL(0, s.unexpected_frames);
  CHECK(r.master.operational());

  // Heartbeats keep coming and nothing trips over a second.
  for (int k = 0; k < 1000; ++k) r.step();
  for (const AxisFeedback& a : r.fb.axis) {
    FAULT_EQUAL(DriveFault::kNone, a.fault);
    CHECK(a.enabled);
    CHECK(a.fresh);
  }
  CHECK(r.master.stats().heartbeats_received >= std::uint64_t{3} * 99U);
  LONGS_EQUAL(0, r.master.stats().missed_tpdo);
}

TEST(CanopenMaster, StaysDisabledUntilEnableIsAsked) {
  Rig& r = *rig;
  for (int k = 0; k < 40; ++k) r.step();
  CHECK(r.master.operational());
  for (std::size_t i = 0; i < kNumArms; ++i) {
    CHECK_FALSE(r.fb.axis[i].enabled);
    CHECK(r.fb.axis[i].fresh);
    CHECK(r.drives[i]->power_state() == SimPowerState::kSwitchOnDisabled);
  }
  // Enabled three cycles after the request: shutdown, switch on, enable operation.
  r.cmd.enable = true;
  const std::uint64_t asked = r.tick;
  const std::uint64_t at = r.bring_up();
  LONGS_EQUAL(asked + 3, at);
  // And disabled again: disable voltage, at once.
  r.cmd.enable = false;
  r.step();
  r.step();
  for (std::size_t i = 0; i < kNumArms; ++i) {
    CHECK_FALSE(r.fb.axis[i].enabled);
    CHECK(r.drives[i]->power_state() == SimPowerState::kSwitchOnDisabled);
  }
}

TEST(CanopenMaster, VelocityCommandReachesTheDriveOneCycleLater) {
  Rig& r = *rig;
  CHECK(r.bring_up() > 0);
  r.cmd.velocity_rad_s = {1.0, -0.5, 0.25};
  r.master_phase();
  // On the bus: RPDO1 with enable operation and 1 rad/s x 1310720 / 2 pi = 208607.57 -> 208608 counts/s.
  std::array<std::int32_t, kNumArms> expected{208608, -104304, 52152};
  for (std::size_t i = 0; i < kNumArms; ++i) {
    bool seen = false;
    for (const Frame& f : r.master_frames) {
      if (f.id == 0x200U + r.params.can.node_ids[i]) {
        seen = true;
        LONGS_EQUAL(6, f.dlc);
        LONGS_EQUAL(0x0F, f.data[0]);
        LONGS_EQUAL(0x00, f.data[1]);
        LONGS_EQUAL(expected[i], le_i32(f, 2));
      }
    }
    CHECK(seen);
    // Not applied before the drives take the SYNC.
    DOUBLES_EQUAL(0.0, r.drives[i]->velocity_ref_rad_s(), 0.0);
  }
  // The RPDOs come before the SYNC, so the drives latch them on it.
  CHECK(r.master_frames.size() >= 4);
  LONGS_EQUAL(0x080, r.master_frames.back().id);
  r.drive_phase();
  const std::array<double, kNumArms> want{1.0, -0.5, 0.25};
  for (std::size_t i = 0; i < kNumArms; ++i) {
    LONGS_EQUAL(expected[i], r.drives[i]->latched_target_counts_s());
    DOUBLES_EQUAL(want[i], r.drives[i]->velocity_ref_rad_s(), kRadPerCount);
    CHECK(r.drives[i]->enabled());
  }
}

TEST(CanopenMaster, FeedbackIsThePositionSentAtTheSync) {
  Rig& r = *rig;
  CHECK(r.bring_up() > 0);
  r.position = {131072, -327680, 42};  // one motor turn = 36 deg; -90 deg; 42 counts
  r.step();                            // sampled by the drives in this tick, read in the next
  DOUBLES_EQUAL(0.0, r.fb.axis[0].position_rad, 0.0);
  r.step();
  DOUBLES_EQUAL(36.0 * kPi / 180.0, r.fb.axis[0].position_rad, 1e-15);
  DOUBLES_EQUAL(-kPi / 2.0, r.fb.axis[1].position_rad, 1e-15);
  DOUBLES_EQUAL(42.0 * kRadPerCount, r.fb.axis[2].position_rad, 1e-18);
  // Across the 32-bit limit: 2^31 - 5, then 2^31 + 5 (the wire value turns negative).
  r.position[0] = 2147483643;
  r.step();
  r.step();
  DOUBLES_EQUAL(2147483643.0 * kRadPerCount, r.fb.axis[0].position_rad, 1e-9);
  r.position[0] = 2147483653LL;
  r.step();
  CHECK(r.drives[0]->position_actual() < 0);
  r.step();
  DOUBLES_EQUAL(2147483653.0 * kRadPerCount, r.fb.axis[0].position_rad, 1e-9);
  CHECK(r.master.node(0).position_counts == 2147483653LL);
  CHECK(r.fb.axis[0].fresh);
}

TEST(CanopenMaster, HeartbeatStoppedGivesHeartbeatLost) {
  Rig& r = *rig;
  CHECK(r.bring_up() > 0);
  // Watch node 2's heartbeats (0x702) as they go on the bus.
  std::uint64_t t_last = 0;
  auto watch = [&]() {
    for (const Frame& f : r.drive_frames) {
      if (f.id == 0x702) t_last = r.tick - 1;  // drive_phase already counted the tick
    }
  };
  for (int k = 0; k < 50; ++k) {
    r.step();
    watch();
  }
  CHECK(t_last > 0);
  // From now on node 2's heartbeats reach nobody.
  FaultRule drop;
  drop.id = 0x702;
  drop.mask = 0x7FF;
  drop.action = FaultAction::kDrop;
  STATUS_EQUAL(Status::kOk, r.bus.add_fault(drop));
  // The last heartbeat that got through was sent at tick t_last and read at
  // t_last + 1. The consumer time, 3 x 10 ms, is exceeded (strictly) at the
  // read 31 ms later: tick t_last + 32.
  std::uint64_t fault_tick = 0;
  for (int k = 0; k < 100 && fault_tick == 0; ++k) {
    r.master_phase();
    if (r.fb.axis[1].fault != DriveFault::kNone) fault_tick = r.tick;
    r.drive_phase();
    watch();
  }
  LONGS_EQUAL(t_last + 32, fault_tick);
  FAULT_EQUAL(DriveFault::kHeartbeatLost, r.fb.axis[1].fault);
  FAULT_EQUAL(DriveFault::kNone, r.fb.axis[0].fault);
  FAULT_EQUAL(DriveFault::kNone, r.fb.axis[2].fault);
  CHECK(r.fb.axis[1].fresh);  // its TPDOs still arrive
  LONGS_EQUAL(1, r.master.stats().heartbeat_timeouts);
}

TEST(CanopenMaster, MissingTpdoIsStaleAndCountedButNeverAFaultOfTheMaster) {
  // The feedback-loss threshold belongs to the controller's Supervisor: the
  // master reports each missing TPDO as stale feedback and counts it, however
  // long it lasts, and keeps the drive's last known state.
  Rig& r = *rig;
  CHECK(r.bring_up() > 0);
  for (int k = 0; k < 5; ++k) r.step();
  LONGS_EQUAL(0, r.master.stats().missed_tpdo);
  FaultRule drop;
  drop.id = kCobTpdo1Base + r.params.can.node_ids[0];
  drop.mask = kCobIdMask;
  drop.action = FaultAction::kDrop;
  STATUS_EQUAL(Status::kOk, r.bus.add_fault(drop));
  // The TPDO sent before the rule is still read; then it is missing at every read.
  r.step();
  CHECK(r.fb.axis[0].fresh);
  constexpr std::uint32_t kMissed = 50;
  for (std::uint32_t missed = 1; missed <= kMissed; ++missed) {
    r.step();
    CHECK_FALSE(r.fb.axis[0].fresh);
    FAULT_EQUAL(DriveFault::kNone, r.fb.axis[0].fault);
    CHECK(r.fb.axis[0].enabled);  // last known: Operation enabled
    CHECK(r.fb.axis[1].fresh);
    CHECK(r.fb.axis[2].fresh);
    LONGS_EQUAL(missed, r.master.node(0).missed_in_row);
    LONGS_EQUAL(missed, r.master.stats().missed_tpdo);
    LONGS_EQUAL(0, r.master.node(1).missed_in_row);
  }
  // The TPDOs come back: fresh at once, the run of misses ends, the total stays.
  r.bus.clear_faults();
  r.step();
  r.step();
  CHECK(r.fb.axis[0].fresh);
  LONGS_EQUAL(0, r.master.node(0).missed_in_row);
  LONGS_EQUAL(kMissed + 1, r.master.stats().missed_tpdo);  // + the read of the cycle the rule was cleared in
  FAULT_EQUAL(DriveFault::kNone, r.fb.axis[0].fault);
}

TEST(CanopenMaster, NodeThatSendsNoTpdoAfterTheStartFailsItsConfiguration) {
  Rig& r = *rig;
  FaultRule drop;
  drop.id = kCobTpdo1Base + r.params.can.node_ids[1];
  drop.mask = kCobIdMask;
  drop.action = FaultAction::kDrop;
  STATUS_EQUAL(Status::kOk, r.bus.add_fault(drop));
  r.cmd.enable = true;
  // The NMT start goes out at tick 20 (see kEnabledAtTick); 100 ms later the
  // node that never answered with its TPDO1 has failed.
  const std::uint64_t start_tick = 1 + kSdoTransfersPerNode;
  const std::uint64_t timeout_ticks = MasterOptions{}.start_timeout_us / 1000U;
  while (r.tick < start_tick + timeout_ticks) {
    r.step();
    FAULT_EQUAL(DriveFault::kNone, r.fb.axis[1].fault);
  }
  r.step();
  FAULT_EQUAL(DriveFault::kConfiguration, r.fb.axis[1].fault);
  STRCMP_EQUAL(to_string(NodePhase::kFailed), to_string(r.master.node(1).phase));
  LONGS_EQUAL(1, r.master.stats().start_timeouts);
  CHECK(r.fb.axis[0].enabled);
  CHECK(r.fb.axis[2].enabled);
}

TEST(CanopenMaster, EmcyGivesDriveFaultWithItsCodeAndAFaultResetClearsIt) {
  Rig& r = *rig;
  CHECK(r.bring_up() > 0);
  r.step();
  r.drives[2]->inject_fault(0x2310);  // continuous overcurrent
  r.step();
  FAULT_EQUAL(DriveFault::kDriveFault, r.fb.axis[2].fault);
  LONGS_EQUAL(0x2310, r.fb.axis[2].error_code);
  FAULT_EQUAL(DriveFault::kNone, r.fb.axis[0].fault);
  LONGS_EQUAL(1, r.master.stats().emcy_received);
  r.step();
  // The statusword now says Fault: not enabled.
  STRCMP_EQUAL("fault", to_string(r.master.node(2).power));
  CHECK_FALSE(r.fb.axis[2].enabled);
  CHECK_FALSE(r.drives[2]->enabled());
  // Enable asked again: one fault reset (rising edge of bit 7), then the walk up.
  r.cmd.enable = false;
  r.step();
  LONGS_EQUAL(0x0000, r.master.node(2).controlword);
  r.cmd.enable = true;
  r.master_phase();
  LONGS_EQUAL(0x0080, r.master.node(2).controlword);
  r.drive_phase();
  CHECK(r.drives[2]->power_state() == SimPowerState::kSwitchOnDisabled);
  const std::uint64_t at = r.bring_up();
  CHECK(at > 0);
  FAULT_EQUAL(DriveFault::kNone, r.fb.axis[2].fault);
  LONGS_EQUAL(0, r.fb.axis[2].error_code);
  LONGS_EQUAL(2, r.master.stats().emcy_received);  // the fault and its reset (code 0)
  LONGS_EQUAL(0, r.master.node(2).last_emcy_code);
}

TEST(CanopenMaster, BusOffGivesBusOffOnEveryAxis) {
  Rig& r = *rig;
  CHECK(r.bring_up() > 0);
  r.step();
  r.bus.force_bus_off(r.master_end, true);
  r.master_phase();
  STATUS_EQUAL(Status::kBusOff, r.read_status);
  STATUS_EQUAL(Status::kBusOff, r.write_status);
  for (const AxisFeedback& a : r.fb.axis) {
    FAULT_EQUAL(DriveFault::kBusOff, a.fault);
    CHECK_FALSE(a.enabled);
  }
  LONGS_EQUAL(0, r.master_frames.size());  // nothing sent
  r.drive_phase();
  for (int k = 0; k < 50; ++k) r.step();
  for (const AxisFeedback& a : r.fb.axis) {
    FAULT_EQUAL(DriveFault::kBusOff, a.fault);  // still the first cause
    CHECK_FALSE(a.fresh);
  }
  LONGS_EQUAL(50, r.master.stats().bus_off_cycles - 1);
  // Back on the bus: latched until enable is asked again, once the heartbeats
  // have come back (an enable edge before that would latch kHeartbeatLost).
  r.bus.force_bus_off(r.master_end, false);
  for (int k = 0; k < 20; ++k) r.step();
  FAULT_EQUAL(DriveFault::kBusOff, r.fb.axis[0].fault);
  r.cmd.enable = false;
  r.step();
  CHECK(r.bring_up() > 0);
  for (const AxisFeedback& a : r.fb.axis) FAULT_EQUAL(DriveFault::kNone, a.fault);
}

TEST(CanopenMaster, MalformedAndForeignFramesAreCountedAndIgnored) {
  Rig& r = *rig;
  CHECK(r.bring_up() > 0);
  r.step();
  const MasterStats before = r.master.stats();
  // Node 1's ids with a wrong DLC: TPDO (5), EMCY (4), heartbeat (2), SDO response (7).
  Frame f;
  f.id = 0x181;
  f.dlc = 5;
  STATUS_EQUAL(Status::kOk, r.rogue.send(f));
  f.id = 0x081;
  f.dlc = 4;
  f.data[0] = 0x10;
  f.data[1] = 0x23;
  STATUS_EQUAL(Status::kOk, r.rogue.send(f));
  f.id = 0x701;
  f.dlc = 2;
  f.data[0] = 0x05;
  STATUS_EQUAL(Status::kOk, r.rogue.send(f));
  f.id = 0x581;
  f.dlc = 7;
  f.data[0] = 0x60;
  STATUS_EQUAL(Status::kOk, r.rogue.send(f));
  // Well formed but foreign: node 9's TPDO, a second SYNC producer, an extended id.
  const Frame t9 = encode_tpdo1(9, Tpdo1{0x37, 1});
  STATUS_EQUAL(Status::kOk, r.rogue.send(t9));
  STATUS_EQUAL(Status::kOk, r.rogue.send(encode_sync()));
  Frame ext;
  ext.id = 0x181;
  ext.extended = true;
  ext.dlc = 6;
  STATUS_EQUAL(Status::kOk, r.rogue.send(ext));
  r.step();
  const MasterStats& s = r.master.stats();
  LONGS_EQUAL(before.malformed_frames + 4, s.malformed_frames);
  LONGS_EQUAL(before.unexpected_frames + 3, s.unexpected_frames);
  for (const AxisFeedback& a : r.fb.axis) {
    FAULT_EQUAL(DriveFault::kNone, a.fault);
    CHECK(a.fresh);
    CHECK(a.enabled);
  }
  // A TPDO whose DLC the bus corrupts: counted, that axis not fresh for the cycle.
  FaultRule bad;
  bad.id = 0x182;
  bad.mask = 0x7FF;
  bad.action = FaultAction::kCorruptDlc;
  bad.bad_dlc = 4;
  bad.count = 1;
  STATUS_EQUAL(Status::kOk, r.bus.add_fault(bad));
  r.step();  // the corrupted TPDO is sent here...
  r.step();  // ...and read here
  LONGS_EQUAL(before.malformed_frames + 5, r.master.stats().malformed_frames);
  CHECK_FALSE(r.fb.axis[1].fresh);
  CHECK(r.fb.axis[0].fresh);
  FAULT_EQUAL(DriveFault::kNone, r.fb.axis[1].fault);
}

TEST(CanopenMaster, SdoAbortDuringConfigurationGivesConfigurationFault) {
  Rig& r = *rig;
  // Flip bits of the first SDO request to node 1 (0x6060 = 9 becomes 5, a mode
  // the drive does not have): it aborts with 0x06090030.
  FaultRule flip;
  flip.id = 0x601;
  flip.mask = 0x7FF;
  flip.action = FaultAction::kCorruptData;
  flip.data_xor = {0, 0, 0, 0, 0x0C, 0, 0, 0};
  flip.count = 1;
  STATUS_EQUAL(Status::kOk, r.bus.add_fault(flip));
  r.bring_up(60);
  FAULT_EQUAL(DriveFault::kConfiguration, r.fb.axis[0].fault);
  CHECK(r.master.node(0).phase == NodePhase::kFailed);
  LONGS_EQUAL(kAbortValueRange, r.master.node(0).last_abort_code);
  LONGS_EQUAL(1, r.master.stats().sdo_aborts);
  CHECK(r.fb.axis[1].enabled);
  CHECK(r.fb.axis[2].enabled);
  CHECK_FALSE(r.fb.axis[0].enabled);
  // A new enable request configures it again, this time without the fault.
  r.cmd.enable = false;
  r.step();
  CHECK(r.bring_up(r.tick + 60) > 0);
  FAULT_EQUAL(DriveFault::kNone, r.fb.axis[0].fault);
  LONGS_EQUAL(9, r.drives[0]->objects().mode);
}

TEST(CanopenMaster, SdoTimeoutsWithRetriesGiveConfigurationFault) {
  Rig& r = *rig;
  FaultRule drop;
  drop.id = 0x603;
  drop.mask = 0x7FF;
  drop.action = FaultAction::kDrop;
  STATUS_EQUAL(Status::kOk, r.bus.add_fault(drop));
  // Request at tick 1; 20 ms timeout, 2 retries: timeouts at ticks 21, 41, 61;
  // the failure is latched in write 61 and reported by read 62.
  r.cmd.enable = true;
  std::uint64_t fault_at = 0;
  while (r.tick < 100 && fault_at == 0) {
    const std::uint64_t t = r.tick;
    r.step();
    if (r.fb.axis[2].fault != DriveFault::kNone) fault_at = t;
  }
  LONGS_EQUAL(62, fault_at);
  FAULT_EQUAL(DriveFault::kConfiguration, r.fb.axis[2].fault);
  LONGS_EQUAL(kAbortTimeout, r.master.node(2).last_abort_code);
  LONGS_EQUAL(3, r.master.stats().sdo_timeouts);
  CHECK(r.fb.axis[0].enabled);
  CHECK(r.fb.axis[1].enabled);
  // Node 3 back on the bus, enable asked again: configured and enabled.
  r.bus.clear_faults();
  r.cmd.enable = false;
  r.step();
  CHECK(r.bring_up(r.tick + 60) > 0);
  FAULT_EQUAL(DriveFault::kNone, r.fb.axis[2].fault);
}

TEST(CanopenMaster, SimulatedDriveServesAndRefusesSdo) {
  // A bare client against one simulated drive.
  MemoryBus bus(16);
  auto& client_end = bus.attach();
  auto& drive_end = bus.attach();
  SimDriveOptions o;
  o.node_id = 4;
  SimulatedCia402Drive drive(drive_end, o);
  drive.process(0);  // boots
  Frame f;
  STATUS_EQUAL(Status::kOk, client_end.receive(f));
  LONGS_EQUAL(0x704, f.id);  // boot-up
  LONGS_EQUAL(0x00, f.data[0]);
  SdoClient c;
  c.configure(4, 10000);
  auto transfer = [&]() {
    drive.process(1000);
    Frame resp;
    STATUS_EQUAL(Status::kOk, client_end.receive(resp));
    std::uint8_t node = 0;
    SdoMessage m;
    STATUS_EQUAL(Status::kOk, decode_sdo_response(resp, node, m));
    CHECK(c.on_response(m));
    const SdoState s = c.state();
    return s;
  };
  STATUS_EQUAL(Status::kOk, c.start_upload(client_end, 0, 0x1000, 0));
  CHECK(transfer() == SdoState::kDone);
  LONGS_EQUAL(0x00020192, c.value());
  c.clear();
  STATUS_EQUAL(Status::kOk, c.start_upload(client_end, 0, 0x2000, 0));
  CHECK(transfer() == SdoState::kAborted);
  LONGS_EQUAL(kAbortNoObject, c.abort_code());
  c.clear();
  STATUS_EQUAL(Status::kOk, c.start_upload(client_end, 0, 0x60C2, 3));
  CHECK(transfer() == SdoState::kAborted);
  LONGS_EQUAL(kAbortNoSubindex, c.abort_code());
  c.clear();
  STATUS_EQUAL(Status::kOk, c.start_download(client_end, 0, 0x6041, 0, 0, 2));
  CHECK(transfer() == SdoState::kAborted);
  LONGS_EQUAL(kAbortReadOnly, c.abort_code());
  c.clear();
  // Remapping a valid PDO is refused; the wrong size too.
  STATUS_EQUAL(Status::kOk, c.start_download(client_end, 0, 0x1A00, 1, 0x60640020, 4));
  CHECK(transfer() == SdoState::kAborted);
  LONGS_EQUAL(kAbortDeviceState, c.abort_code());
  c.clear();
  STATUS_EQUAL(Status::kOk, c.start_download(client_end, 0, 0x1017, 0, 10, 4));
  CHECK(transfer() == SdoState::kAborted);
  LONGS_EQUAL(kAbortLengthMismatch, c.abort_code());
  c.clear();
  // Written and read back; the position actual wraps to 32 bits.
  STATUS_EQUAL(Status::kOk, c.start_download(client_end, 0, 0x60FF, 0, 0xFFFFFC18, 4));
  CHECK(transfer() == SdoState::kDone);
  LONGS_EQUAL(-1000, drive.objects().target_velocity);
  c.clear();
  drive.set_position_counts(2147483653LL);
  STATUS_EQUAL(Status::kOk, c.start_upload(client_end, 0, 0x6064, 0));
  CHECK(transfer() == SdoState::kDone);
  LONGS_EQUAL(0x80000005, c.value());
}

TEST(CanopenMaster, ShutdownDisablesTheDrivesAndStopsThem) {
  Rig& r = *rig;
  CHECK(r.bring_up() > 0);
  r.step();
  STATUS_EQUAL(Status::kOk, r.master.shutdown(r.now_us()));
  r.drain(r.master_frames);
  // RPDO1 x 3 with quick stop, SYNC, NMT stop to all.
  LONGS_EQUAL(5, r.master_frames.size());
  for (std::size_t i = 0; i < kNumArms; ++i) {
    LONGS_EQUAL(0x201 + i, r.master_frames[i].id);
    LONGS_EQUAL(0x02, r.master_frames[i].data[0]);
  }
  LONGS_EQUAL(0x080, r.master_frames[3].id);
  LONGS_EQUAL(0x000, r.master_frames[4].id);
  LONGS_EQUAL(0x02, r.master_frames[4].data[0]);
  LONGS_EQUAL(0x00, r.master_frames[4].data[1]);
  r.drive_phase();
  for (auto& d : r.drives) {
    CHECK(d->nmt_state() == SimNmtState::kStopped);
    CHECK(d->power_state() == SimPowerState::kQuickStopActive);
    DOUBLES_EQUAL(0.0, d->velocity_ref_rad_s(), 0.0);
  }
  // The quick stop ends in Switch on disabled; the master sends nothing more.
  for (int k = 0; k < 120; ++k) r.step();
  for (std::size_t i = 0; i < kNumArms; ++i) {
    CHECK(r.drives[i]->power_state() == SimPowerState::kSwitchOnDisabled);
    CHECK_FALSE(r.fb.axis[i].enabled);
    CHECK_FALSE(r.fb.axis[i].fresh);
  }
  LONGS_EQUAL(0, r.master_frames.size());
}

TEST(CanopenMaster, BusLoadOfOneCycleFromTheFramesSent) {
  Rig& r = *rig;
  CHECK(r.bring_up() > 0);
  // A cycle without heartbeats: the drives sent only their three TPDOs last
  // tick, and the master sends three RPDOs and the SYNC.
  int checked = 0;
  double seven_frame_load = 0.0;
  for (int k = 0; k < 40 && checked == 0; ++k) {
    r.master_phase();
    r.drive_phase();
    // After drive_phase, prev_drive_frames holds what the master read this tick.
    const std::vector<Frame>& answers = r.prev_drive_frames;
    if (answers.size() != 3 || r.master_frames.size() != 4) continue;
    std::uint64_t hand = 0;
    for (const Frame& f : answers) {
      CHECK((f.id & 0x780U) == 0x180U);
      hand += can::frame_bits_on_wire(f);
    }
    for (const Frame& f : r.master_frames) hand += can::frame_bits_on_wire(f);
    const MasterStats& s = r.master.stats();
    LONGS_EQUAL(7, s.last_cycle_frames);
    LONGS_EQUAL(hand, s.last_cycle_bits);
    DOUBLES_EQUAL(static_cast<double>(hand) / 1000.0, s.last_cycle_load, 1e-12);
    // Each frame lies between its unstuffed length (47 + 8 x DLC bits with
    // the interframe space) and that plus its worst stuffing.
    for (const Frame& f : r.master_frames) {
      const std::uint32_t b = can::frame_bits_on_wire(f);
      CHECK(b >= 47U + 8U * f.dlc);
      CHECK(b <= 47U + 8U * f.dlc + (34U + 8U * f.dlc - 1U) / 4U);
    }
    // The same seven frames built here from the protocol (drives standing at
    // count 0 in Operation enabled, statusword 0x0237; the master commanding
    // enable operation 0x000F at 0 counts/s; the SYNC): the exact bit count.
    std::uint64_t expected = 0;
    for (std::uint32_t node = 1; node <= 3; ++node) {
      Frame tpdo;
      tpdo.id = 0x180 + node;
      tpdo.dlc = 6;
      tpdo.data = {0x37, 0x02, 0, 0, 0, 0, 0, 0};
      Frame rpdo;
      rpdo.id = 0x200 + node;
      rpdo.dlc = 6;
      rpdo.data = {0x0F, 0x00, 0, 0, 0, 0, 0, 0};
      expected += can::frame_bits_on_wire(tpdo) + can::frame_bits_on_wire(rpdo);
    }
    Frame sync;
    sync.id = 0x080;
    expected += can::frame_bits_on_wire(sync);
    LONGS_EQUAL(expected, hand);
    // SPEC section 8: seven frames a 1 ms cycle load a 1 Mbit/s bus to 68.3 %.
    std::printf("\n  bus load of one 7-frame cycle: %llu bits = %.1f %% of 1 Mbit/s x 1 ms\n",
                static_cast<unsigned long long>(hand), 100.0 * s.last_cycle_load);
    DOUBLES_EQUAL(0.683, s.last_cycle_load, 0.001);
    seven_frame_load = s.last_cycle_load;
    checked = 1;
  }
  LONGS_EQUAL(1, checked);
  // The busiest operational cycle adds the heartbeats of all three drives
  // (0x701..0x703, one byte: operational 0x05), which fall in the same cycle.
  for (int k = 0; k < 20; ++k) r.step();
  std::uint64_t heartbeats = 0;
  for (std::uint32_t node = 1; node <= 3; ++node) {
    Frame hb;
    hb.id = 0x700 + node;
    hb.dlc = 1;
    hb.data[0] = 0x05;
    heartbeats += can::frame_bits_on_wire(hb);
  }
  std::printf("  max load, operational (heartbeat cycles): %.1f %%; max over all cycles: %.1f %%\n",
              100.0 * r.master.stats().max_operational_load, 100.0 * r.master.stats().max_cycle_load);
  DOUBLES_EQUAL(seven_frame_load + static_cast<double>(heartbeats) / 1000.0, r.master.stats().max_operational_load,
                1e-12);
}

TEST(CanopenMaster, RejectsBadParametersByName) {
  MemoryBus bus(4);
  Cia402Master m(bus.attach());
  RobotParams p;
  p.can.node_ids = {1, 2, 2};
  // The node ids are the robot parameters' to check: validate()'s own error.
  Result<void> e = m.configure(p);
  STATUS_EQUAL(Status::kInvalidArgument, e.status());
  STRCMP_EQUAL(validate(p).error().what, e.error().what);
  DOUBLES_EQUAL(2.0, e.error().value, 0.0);
  p = RobotParams{};
  p.can.node_ids = {1, 0, 3};
  STATUS_EQUAL(Status::kInvalidArgument, m.configure(p).status());
  STRCMP_EQUAL(validate(p).error().what, m.configure(p).error().what);
  p = RobotParams{};
  p.control_period_s = 0.0012345;
  STATUS_EQUAL(Status::kInvalidArgument, m.configure(p).status());
  p = RobotParams{};
  MasterOptions o;
  o.heartbeat_timeout_us = 5000;  // below the 10 ms producer time
  STATUS_EQUAL(Status::kInvalidArgument, m.configure(p, o).status());
  // Unconfigured: not ready.
  DriveFeedback fb;
  STATUS_EQUAL(Status::kNotReady, m.read(0, fb));
  STATUS_EQUAL(Status::kNotReady, m.write(0, DriveCommand{}));
  // Configured: the heartbeat timeout in force is the option's, or three producer periods.
  o.heartbeat_timeout_us = 100000;
  STATUS_EQUAL(Status::kOk, m.configure(p, o).status());
  LONGS_EQUAL(100000, m.heartbeat_timeout_us());
  // A NaN velocity is refused and nothing is sent.
  STATUS_EQUAL(Status::kOk, m.configure(RobotParams{}).status());
  LONGS_EQUAL(30000, m.heartbeat_timeout_us());
  DriveCommand bad;
  bad.velocity_rad_s[1] = std::nan("");
  STATUS_EQUAL(Status::kInvalidArgument, m.write(0, bad));
  LONGS_EQUAL(0, m.stats().frames_sent);
}

// ---- With the plant: the bus adds exactly the DrivePort's one-tick delay ----

TEST_GROUP(CanopenPlantLoop){};

TEST(CanopenPlantLoop, SameDelayAsTheDrivePortContract) {
  // A: controller port = CAN master, drives = SimulatedDriveBus on plant A.
  // B: plant B driven by the contract directly: the command written at tick k
  //    is the input over [t_k+1, t_k+2]; the feedback at tick k is the encoder
  //    at t_k. Same commands: the two plants must move identically, and the
  //    master's feedback must be plant A's encoder at the tick's start.
  RobotParams params;
  auto plant_a = std::make_unique<host_sim::Plant>();
  auto plant_b = std::make_unique<host_sim::Plant>();
  MemoryBus bus(64);
  Cia402Master master(bus.attach());
  STATUS_EQUAL(Status::kOk, master.configure(params).status());
  host_sim::SimulatedDriveBus drives(bus, *plant_a, params);
  DriveFeedback fb;
  DriveCommand cmd;
  cmd.enable = true;
  const double counts_per_rad = 1310720.0 / (2.0 * kPi);
  int compared = 0;
  for (std::uint64_t k = 0; k < 400; ++k) {
    const std::uint64_t t = k * 1000;
    bus.set_time_us(t);
    const std::array<double, 3> measured = plant_a->measured_joint_rad();  // at t_k
    (void)master.read(t, fb);
    if (fb.axis[0].fresh) {
      for (std::size_t i = 0; i < 3; ++i) DOUBLES_EQUAL(measured[i], fb.axis[i].position_rad, 1e-12);
    }
    const bool on = fb.axis[0].enabled && fb.axis[1].enabled && fb.axis[2].enabled;
    for (std::size_t i = 0; i < 3; ++i) {
      cmd.velocity_rad_s[i] =
          on ? 0.4 * std::sin(2.0 * kPi * (static_cast<double>(k) / 80.0 + 0.3 * static_cast<double>(i))) : 0.0;
    }
    STATUS_EQUAL(Status::kOk, master.write(t, cmd));
    drives.advance_one_tick(t);
    // B: one tick with the input set last tick, then this tick's command.
    plant_b->tick();
    host_sim::DriveInput in;
    for (std::size_t i = 0; i < 3; ++i) {
      // The drive's resolution: whole counts/s.
      in.velocity_ref_rad_s[i] = on ? std::nearbyint(cmd.velocity_rad_s[i] * counts_per_rad) / counts_per_rad : 0.0;
      in.enabled[i] = plant_a->drive_input().enabled[i];  // the power state machine's timing, from A
    }
    STATUS_EQUAL(Status::kOk, plant_b->set_drive_input(in));
    for (std::size_t i = 0; i < 3; ++i) {
      DOUBLES_EQUAL(in.velocity_ref_rad_s[i], plant_a->drive_input().velocity_ref_rad_s[i], 1e-12);
      DOUBLES_EQUAL(plant_b->truth().alpha_rad[i], plant_a->truth().alpha_rad[i], 1e-12);
    }
    compared += on ? 1 : 0;
  }
  CHECK(compared > 300);
  // And the arms did move: the comparison is not of two resting plants.
  CHECK(std::fabs(plant_a->truth().alpha_dot_rad_s[0]) > 0.01 || std::fabs(plant_a->truth().alpha_dot_rad_s[1]) > 0.01);
  LONGS_EQUAL(0, drives.input_refused());
}

// The drives' own set-up writes (MasterOptions::setup): after the master's
// set-up, each a download and, when asked, an upload compared with it.
TEST_GROUP(CanopenDriveSetup){};

TEST(CanopenDriveSetup, WritesEachDriveAndReadsBack) {
  MasterOptions options;
  options.setup.writes[0] = {0x6085, 0, SdoType::kU32, 250000, true};  // quick stop deceleration
  options.setup.writes[1] = {0x6072, 0, SdoType::kU16, 800, true};     // max torque, per mille
  options.setup.writes[2] = {0x607F, 0, SdoType::kU32, 4000000, false};
  options.setup.count = 3;
  Rig r(options);
  // 19 of the master's own, then 2 + 2 + 1 transfers: the bring-up is 5 cycles longer.
  const std::uint64_t enabled_at = r.bring_up();
  LONGS_EQUAL(kEnabledAtTick + 5, enabled_at);
  LONGS_EQUAL(3 * (kSdoTransfersPerNode + 5), r.master.stats().sdo_transfers);
  for (std::size_t i = 0; i < kNumArms; ++i) {
    LONGS_EQUAL(250000, r.drives[i]->objects().quick_stop_deceleration);
    LONGS_EQUAL(800, r.drives[i]->objects().max_torque_permille);
    LONGS_EQUAL(4000000, r.drives[i]->objects().max_profile_velocity);
    LONGS_EQUAL(kSdoTransfersPerNode + 5, r.master.node(static_cast<int>(i)).config_steps);
  }
}

TEST(CanopenDriveSetup, AnObjectTheDriveDoesNotHaveFailsItsConfigurationWithTheAbortCode) {
  MasterOptions options;
  options.setup.writes[0] = {0x2100, 3, SdoType::kI16, -5, true};  // not in the simulated drive's dictionary
  options.setup.count = 1;
  Rig r(options);
  LONGS_EQUAL(0, r.bring_up(100));  // never enabled
  for (std::size_t i = 0; i < kNumArms; ++i) {
    const NodeStatus& n = r.master.node(static_cast<int>(i));
    CHECK(n.phase == NodePhase::kFailed);
    FAULT_EQUAL(DriveFault::kConfiguration, n.fault);
    LONGS_EQUAL(0x06020000, n.last_abort_code);  // CiA 301: object does not exist
    LONGS_EQUAL(18, n.config_step);              // the master's 18 writes went through, then this one
    CHECK_FALSE(r.drives[i]->power_state() == SimPowerState::kOperationEnabled);
  }
}

TEST(CanopenDriveSetup, AWriteToAnObjectTheMasterOwnsIsRefusedAtConfiguration) {
  MemoryBus bus(8);
  Cia402Master master(bus.attach());
  MasterOptions options;
  options.setup.writes[0] = {0x6085, 0, SdoType::kU32, 1, true};
  options.setup.writes[1] = {0x1600, 1, SdoType::kU32, 0x60FF0020, true};  // the RPDO mapping
  options.setup.count = 2;
  const Result<void> r = master.configure(RobotParams{}, options);
  STATUS_EQUAL(Status::kInvalidArgument, r.status());
  LONGS_EQUAL(2, r.error().index);
  STRCMP_CONTAINS("drive set-up write 2", r.error().context.data());
  STRCMP_CONTAINS("RPDO's mapping", r.error().context.data());
}
