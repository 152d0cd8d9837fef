// No allocation on the cyclic path of the drive bus: the master's read and
// write, the simulated drives and the plant, counted over 5000 ticks from the
// very first cycle (bring-up, configuration by SDO, motion, a lost heartbeat,
// an EMCY, the recovery and the shutdown), with every global operator new
// replaced by the counter.
#include <array>
#include <cmath>
#include <cstdint>
#include <memory>

#include "drive/drive_port.hpp"
#include "drivers/can/memory_bus.hpp"
#include "drivers/canopen/cia402_master.hpp"
#include "host_sim/canopen/simulated_drive_bus.hpp"
#include "host_sim/plant.hpp"
#include "support/alloc_counter.hpp"

#include <CppUTest/TestHarness.h>

using namespace robotenis;

TEST_GROUP(CanopenAlloc){};

TEST(CanopenAlloc, NoAllocationInTheCyclicPath) {
  RobotParams params;
  auto plant = std::make_unique<host_sim::Plant>();
  auto bus = std::make_unique<can::MemoryBus>(64);
  auto master = std::make_unique<canopen::Cia402Master>(bus->attach());
  CHECK(master->configure(params).status() == Status::kOk);
  auto drives = std::make_unique<host_sim::SimulatedDriveBus>(*bus, *plant, params);
  can::FaultRule drop;
  drop.id = 0x701;
  drop.mask = 0x7FF;
  drop.first = 1;
  drop.count = 5;  // five heartbeats of node 1: 50 ms without one

  DriveFeedback fb;
  DriveCommand cmd;
  std::uint64_t enabled_ticks = 0;
  std::uint64_t heartbeat_lost_seen = 0;
  std::uint64_t drive_fault_seen = 0;
  std::uint64_t bad_status = 0;
  {
    test::AllocScope scope;
    for (std::uint64_t k = 0; k < 5000; ++k) {
      const std::uint64_t t = k * 1000;
      bus->set_time_us(t);
      const Status rs = master->read(t, fb);
      bool all = true;
      for (const AxisFeedback& a : fb.axis) {
        all = all && a.enabled;
        heartbeat_lost_seen += a.fault == DriveFault::kHeartbeatLost ? 1U : 0U;
        drive_fault_seen += a.fault == DriveFault::kDriveFault ? 1U : 0U;
      }
      enabled_ticks += all ? 1U : 0U;
      // Enable asked except for two short pauses that acknowledge the faults.
      cmd.enable = !(k >= 1500 && k < 1505) && !(k >= 3000 && k < 3005);
      for (std::size_t i = 0; i < kNumArms; ++i) {
        cmd.velocity_rad_s[i] = all ? 0.2 * std::sin(0.01 * static_cast<double>(k) + static_cast<double>(i)) : 0.0;
      }
      if (k == 1000) (void)bus->add_fault(drop);
      if (k == 2500) drives->node(1).inject_fault(0x7121);  // motor blocked
      const Status ws = k == 4900 ? master->shutdown(t) : master->write(t, cmd);
      bad_status += (rs != Status::kOk || ws != Status::kOk) ? 1U : 0U;
      drives->advance_one_tick(t);
    }
    LONGS_EQUAL(0, scope.count());
  }
  CHECK(enabled_ticks > 4000);
  CHECK(heartbeat_lost_seen > 0);
  CHECK(drive_fault_seen > 0);
  LONGS_EQUAL(0, bad_status);
  LONGS_EQUAL(0, master->stats().malformed_frames);
}
