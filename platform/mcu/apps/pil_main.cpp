// robotenis-pil: the processor-in-the-loop image. The controller and the
// CANopen CiA 402 master on the Cortex-M7, the CAN bus the SLCAN link on
// UART1; behind it the host's plant and simulated drives
// (tools/mcu/pil_plant.cpp). The plant paces time: after each period it
// sends the drives' TPDOs, then a SYNC; the SYNC's arrival (seen by UART1's
// receive interrupt) pends the tick, which runs in PendSV: read the TPDOs,
// compute, write RPDO1 x 3 and the master's SYNC, on which the plant
// advances. Deterministic whatever the host's speed. Time inside the
// firmware is the tick index (the master's frames and the controller's).
#include <cmath>
#include <cstdint>

#include "board/mps2-an500/slcan_uart_bus.hpp"
#include "common/board.hpp"
#include "common/console.hpp"
#include "common/mmio.hpp"
#include "common/runtime.hpp"
#include "controller/controller.hpp"
#include "drivers/canopen/cia402_master.hpp"
#include "golden/golden_cases.hpp"
#include "scheduler/scheduler.hpp"
#include "system/controller_stack.hpp"

namespace robotenis::mcu {
namespace {

constexpr std::uint64_t kUsPerTick = 1000;
constexpr double kTimeoutMargin_s = 2.0;

const RobotParams g_params{};
volatile std::uint64_t g_ticks = 0;
std::uint64_t tick_micros() { return g_ticks * kUsPerTick; }

SlcanUartBus g_bus(&tick_micros);
canopen::Cia402Master g_master(g_bus);
ControllerStack g_stack;  // the controller and its scheduler, as every program assembles them
Controller& g_controller = g_stack.controller();
Motion g_motion;
BoardClock g_clock;
volatile bool g_done = false;
std::uint64_t g_max_ticks = 0;

void stop_drives() {
  // A fault stops the drives the way the master's shutdown does: quick stop
  // or disable, a SYNC to latch it, NMT stop.
  (void)g_master.shutdown(tick_micros());
}

void on_tick() {
  (void)g_stack.tick();  // failures and overruns are in its statistics
  static TelemetryRecord record;
  while (g_controller.telemetry_buffer().pop(record)) {
  }
  g_ticks = g_ticks + 1;
  if (g_controller.finished() || g_ticks >= g_max_ticks) {
    g_done = true;
  }
}

Result<void> assemble() {
  ROBOTENIS_TRY(golden::build_motion(golden::kMotion, g_motion));
  ROBOTENIS_TRY(g_master.configure(g_params));
  const ControllerConfig config = controller_config_for(g_params);
  ROBOTENIS_TRY(g_stack.assemble(g_params, config, g_master, g_clock));
  ROBOTENIS_TRY(g_stack.load_motion(g_motion));
  ROBOTENIS_TRY(g_stack.start());
  g_max_ticks = static_cast<std::uint64_t>(
      std::ceil((g_motion.duration_s() + config.settle_s + kTimeoutMargin_s) / g_params.control_period_s));
  return {};
}

void report(const Scheduler& scheduler) {
  const SchedulerStats& s = scheduler.stats();
  put_kv("ticks", s.ticks);
  put_kv("tick_ns_max", s.exec.max_ns);
  put_kv("tick_ns_mean", s.exec.mean_ns());
  put_task_stats(scheduler);
  put_kv("state", static_cast<std::uint64_t>(g_controller.state()));
  put_kv("stop_reason", static_cast<std::uint64_t>(g_controller.telemetry().stop_reason));
  const canopen::MasterStats& m = g_master.stats();
  put_kv("master_frames_sent", m.frames_sent);
  put_kv("master_frames_received", m.frames_received);
  put_kv("master_missed_tpdo", m.missed_tpdo);
  put_kv("master_malformed", m.malformed_frames);
  put_kv("master_unexpected", m.unexpected_frames);
  put_kv("master_sdo_transfers", m.sdo_transfers);
  put_kv("link_syncs_received", g_bus.syncs_received());
  put_kv("link_malformed", g_bus.counters().malformed);
  put_kv("link_rx_dropped", g_bus.counters().rx_dropped);
  put_kv("stack_high_water_bytes", stack_high_water_bytes());
}

}  // namespace
}  // namespace robotenis::mcu

extern "C" void Uart1Rx_Handler() { robotenis::mcu::g_bus.on_receive_interrupt(); }
extern "C" void Uart1Tx_Handler() { robotenis::mcu::g_bus.on_transmit_interrupt(); }

int mcu_main() {
  using namespace robotenis;
  using namespace robotenis::mcu;
  put("robotenis-pil: controller and CiA 402 master on the Cortex-M7, the plant on the host\n");
  set_fault_action(&stop_drives);
  const Result<void> assembled = assemble();
  if (!assembled.ok()) {
    put("robotenis-pil: assembly failed: ");
    put(assembled.error().what);
    put("\n");
    return static_cast<int>(kExitTestFailed);
  }
  board_tick_on_trigger(&on_tick);
  g_bus.set_sync_hook(&board_tick_trigger);
  if (!g_bus.open(g_params.can.bitrate_bps).ok()) {
    return static_cast<int>(kExitTestFailed);
  }
  enable_interrupts();
  while (!g_done) {
    wait_for_interrupt();
  }
  disable_interrupts();
  report(g_stack.scheduler());
  const bool ok = g_controller.state() == ControllerState::kDone && !stack_exhausted();
  put(ok ? "robotenis-pil: PASS\n" : "robotenis-pil: FAIL\n");
  return static_cast<int>(ok ? kExitOk : kExitTestFailed);
}
