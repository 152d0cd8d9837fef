// robotenis-can: the controller and the CANopen CiA 402 master on the
// NUCLEO-H743ZI, the bus FDCAN1 at the robot's bit rate (1 Mbit/s), the tick
// TIM6's interrupt every control period. It configures FDCAN1 with the
// master's receive filters, then waits for the blue button B1 before it
// brings the drives up and flies the table-tennis motion; a fault stops the
// drives the way the master's shutdown does (quick stop or disable, SYNC,
// NMT stop) before the core halts. The figures go to the console (USART3).
#include <cmath>
#include <cstdint>

#include "board/nucleo-h743zi/nucleo_h743zi.hpp"
#include "can/fdcan_bus.hpp"
#include "can/fdcan_regs.hpp"
#include "common/board.hpp"
#include "common/console.hpp"
#include "common/mmio.hpp"
#include "common/runtime.hpp"
#include "controller/controller.hpp"
#include "drivers/canopen/cia402_master.hpp"
#include "drivers/canopen/codec.hpp"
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

const auto g_filters = canopen::master_receive_filters(g_params.can.node_ids);
FdcanBus g_bus(fdcan::kFdcan1Base, 0, &tick_micros);
canopen::Cia402Master g_master(g_bus);
ControllerStack g_stack;
Controller& g_controller = g_stack.controller();
Motion g_motion;
BoardClock g_clock;
volatile bool g_done = false;
std::uint64_t g_max_ticks = 0;

void stop_drives() { (void)g_master.shutdown(tick_micros()); }

void on_tick() {
  (void)g_stack.tick();  // failures and overruns are in its statistics
  static TelemetryRecord record;
  while (g_controller.telemetry_buffer().pop(record)) {
  }
  g_ticks = g_ticks + 1;
  if (g_controller.finished() || g_ticks >= g_max_ticks) {
    board_tick_stop();
    g_done = true;
  }
}

Result<void> open_bus() {
  if (!nucleo::fdcan1_enable()) {
    return Error{Status::kUnavailable, 0, "FDCAN1: no kernel clock (the HSE did not start)", 0.0, 0.0};
  }
  FdcanBus::Config config;
  config.kernel_hz = nucleo::clocks().fdcan_kernel_hz;
  config.bitrate_bps = g_params.can.bitrate_bps;
  config.filters = g_filters.data();
  config.filter_count = g_filters.size();
  return g_bus.open(config);
}

Result<void> assemble() {
  ROBOTENIS_TRY(golden::build_motion(golden::kMotion, g_motion));
  ROBOTENIS_TRY(g_master.configure(g_params));
  const ControllerConfig config = controller_config_for(g_params);
  ROBOTENIS_TRY(g_stack.assemble(g_params, config, g_master, g_clock));
  ROBOTENIS_TRY(g_stack.load_motion(g_motion));
  g_max_ticks = static_cast<std::uint64_t>(
      std::ceil((g_motion.duration_s() + config.settle_s + kTimeoutMargin_s) / g_params.control_period_s));
  return {};
}

void report() {
  const SchedulerStats& s = g_stack.scheduler().stats();
  put_kv("ticks", s.ticks);
  put_kv("tick_ns_max", s.exec.max_ns);
  put_kv("tick_ns_mean", s.exec.mean_ns());
  put_task_stats(g_stack.scheduler());
  put_kv("overruns", s.overruns);
  put_kv("state", static_cast<std::uint64_t>(g_controller.state()));
  put_kv("stop_reason", static_cast<std::uint64_t>(g_controller.telemetry().stop_reason));
  const canopen::MasterStats& m = g_master.stats();
  put_kv("master_frames_sent", m.frames_sent);
  put_kv("master_frames_received", m.frames_received);
  put_kv("master_missed_tpdo", m.missed_tpdo);
  const can::BusCounters& c = g_bus.counters();
  put_kv("can_rx_dropped", c.rx_dropped);
  put_kv("can_tx_queue_full", c.tx_queue_full);
  put_kv("can_error_frames", c.error_frames);
  put_kv("can_bus_off_events", g_bus.bus_off_events());
  put_kv("can_tec", g_bus.transmit_errors());
  put_kv("can_rec", g_bus.receive_errors());
  put_kv("stack_high_water_bytes", stack_high_water_bytes());
}

void say_error(const char* where, const Error& e) {
  put(where);
  put(to_string(e.status()));
  put(": ");
  put(e.what);
  put("\n");
}

}  // namespace
}  // namespace robotenis::mcu

int mcu_main() {
  using namespace robotenis;
  using namespace robotenis::mcu;
  put("robotenis-can: controller and CiA 402 master on the NUCLEO-H743ZI, the drives on FDCAN1\n");
  set_fault_action(&stop_drives);
  const Result<void> bus = open_bus();
  if (!bus.ok()) {
    say_error("robotenis-can: FDCAN1: ", bus.error());
    return static_cast<int>(kExitTestFailed);
  }
  const fdcan::BitTiming& t = g_bus.bit_timing();
  put_kv("can_bitrate_bps", g_params.can.bitrate_bps);
  put_kv("can_prescaler", t.prescaler);
  put_kv("can_quanta", t.quanta());
  put_kv("can_sample_point_permille", t.sample_point_permille());
  const Result<void> assembled = assemble();
  if (!assembled.ok()) {
    say_error("robotenis-can: assembly failed: ", assembled.error());
    return static_cast<int>(kExitTestFailed);
  }
  put("robotenis-can: press B1 (blue) to bring the drives up and fly the motion\n");
  while (!nucleo::user_button_pressed()) {
  }
  const Result<void> started = g_stack.start();
  if (!started.ok() || !board_tick_start(g_stack.period_ns(), &on_tick)) {
    put("robotenis-can: the controller or the tick did not start\n");
    return static_cast<int>(kExitTestFailed);
  }
  enable_interrupts();
  while (!g_done) {
    wait_for_interrupt();
  }
  disable_interrupts();
  (void)g_master.shutdown(tick_micros());
  report();
  const bool ok = g_controller.state() == ControllerState::kDone && !stack_exhausted();
  put(ok ? "robotenis-can: PASS\n" : "robotenis-can: FAIL\n");
  return static_cast<int>(ok ? kExitOk : kExitTestFailed);
}
