// robotenis-fw on the MCU: the controller assembled as on the board
// (Controller + Scheduler over the board's clock), its tick in the board's timer
// interrupt every control period, flying the table-tennis motion against the
// in-image drives (model_drives.hpp). The main loop only sleeps (WFI).
//
// At the end it prints its budgets, one `key=value` a line, for
// tools/mcu/budget.sh: instructions per tick and per task (with QEMU's
// `-icount shift=0` one instruction is one nanosecond of the clock), the
// stack's high-water mark, the run's outcome. Exit 0 when the motion was
// flown without an overrun and the stack held.
#include <cmath>
#include <cstdint>

#include "apps/model_drives.hpp"
#include "common/board.hpp"
#include "common/console.hpp"
#include "common/mmio.hpp"
#include "common/runtime.hpp"
#include "controller/controller.hpp"
#include "golden/golden_cases.hpp"
#include "scheduler/scheduler.hpp"
#include "system/controller_stack.hpp"

namespace robotenis::mcu {
namespace {

constexpr double kNsPerSecond = 1e9;
constexpr double kMicroradPerRad = 1e6;
constexpr std::uint32_t kCalibrationInstructions = 1'000'000;
/// [s] Beyond the motion and its settle time, the run is given this to finish.
constexpr double kTimeoutMargin_s = 2.0;

// Everything lives in static storage, built before the tick starts.
const RobotParams g_params{};
ModelDrives g_drives{g_params};
ControllerStack g_stack;  // the controller and its scheduler, as every program assembles them
Controller& g_controller = g_stack.controller();
Motion g_motion;
BoardClock g_clock;

volatile bool g_done = false;
std::uint64_t g_ticks = 0;
std::uint64_t g_max_ticks = 0;
double g_max_tracking_error_rad = 0.0;

void stop_drives() { g_drives.emergency_disable(); }

// The tick interrupt: the scheduler's tick is the handler; the in-image
// drives then integrate the period (the robot, outside the controller).
void on_tick() {
  (void)g_stack.tick();  // its statistics count every failure and overrun
  const ControllerTelemetry& tm = g_controller.telemetry();
  g_drives.advance(tm.tau_d_Nm);
  if (tm.state == ControllerState::kRunning && tm.segment > 0) {
    const double e = (tm.alpha_d_rad - g_drives.alpha_rad()).cwiseAbs().maxCoeff();
    g_max_tracking_error_rad = std::fmax(g_max_tracking_error_rad, e);
  }
  static TelemetryRecord record;  // the consumer of the board: drains the ring every tick
  while (g_controller.telemetry_buffer().pop(record)) {
  }
  ++g_ticks;
  if (g_controller.finished() || g_ticks >= g_max_ticks) {
    board_tick_stop();
    g_done = true;
  }
}

Result<void> assemble() {
  ROBOTENIS_TRY(golden::build_motion(golden::kMotion, g_motion));
  Vec3 start = Vec3::Zero();
  ROBOTENIS_ASSIGN_OR_RETURN(start, DeltaKinematics(g_params).inverse(g_motion.segment(0).start()));
  g_drives.reset(start);
  const ControllerConfig config = controller_config_for(g_params);
  ROBOTENIS_TRY(g_stack.assemble(g_params, config, g_drives, g_clock));
  ROBOTENIS_TRY(g_stack.load_motion(g_motion));
  ROBOTENIS_TRY(g_stack.start());
  g_max_ticks = static_cast<std::uint64_t>(
      std::ceil((g_motion.duration_s() + config.settle_s + kTimeoutMargin_s) / g_params.control_period_s));
  return {};
}

/// The clock against a loop of known length: under `-icount shift=0` the
/// clock must read one nanosecond per instruction.
std::uint64_t calibrate_clock_ns() {
  constexpr std::uint32_t kIterations = kCalibrationInstructions / 2;  // subs + bne per iteration
  const std::uint64_t t0 = g_clock.now_ns();
  std::uint32_t n = kIterations;
  __asm__ volatile(
      "1: subs %0, %0, #1\n"
      "   bne 1b\n"
      : "+r"(n)
      :
      : "cc");
  return g_clock.now_ns() - t0;
}

void report(const Scheduler& scheduler) {
  const SchedulerStats& s = scheduler.stats();
  put_kv("ticks", s.ticks);
  put_kv("tick_ns_max", s.exec.max_ns);
  put_kv("tick_ns_mean", s.exec.mean_ns());
  put_kv("tick_ns_min", s.exec.min_ns);
  put_task_stats(scheduler);
  put_kv("overruns", s.overruns);
  put_kv("late_starts", s.late_starts);
  put_kv("task_failures", s.task_failures);
  put_kv("interval_ns_max", s.interval.max_ns);
  put_kv("interval_ns_min", s.interval.min_ns);
  put_kv("clock_resolution_ns", board_clock_resolution_ns());
  put_kv("state", static_cast<std::uint64_t>(g_controller.state()));
  put_kv("stop_reason", static_cast<std::uint64_t>(g_controller.telemetry().stop_reason));
  put_kv("tracking_error_max_urad", static_cast<std::uint64_t>(g_max_tracking_error_rad * kMicroradPerRad));
  put_kv("motion_duration_us", static_cast<std::uint64_t>(g_motion.duration_s() * kNsPerSecond / 1000.0));
  put_kv("stack_size_bytes", stack_size_bytes());
}

}  // namespace
}  // namespace robotenis::mcu

int mcu_main() {
  using namespace robotenis;
  using namespace robotenis::mcu;
  put("robotenis-fw: the controller on the Cortex-M7, its tick in a timer interrupt\n");
  set_fault_action(&stop_drives);
  put_kv("calibration_instructions", kCalibrationInstructions);
  put_kv("calibration_ns", calibrate_clock_ns());
  const Result<void> assembled = assemble();
  if (!assembled.ok()) {
    put("robotenis-fw: assembly failed: ");
    put(to_string(assembled.status()));
    put(": ");
    put(assembled.error().what);
    put("\n");
    return static_cast<int>(kExitTestFailed);
  }
  if (!board_tick_start(g_stack.period_ns(), &on_tick)) {
    put("robotenis-fw: the tick period does not fit the timer\n");
    return static_cast<int>(kExitTestFailed);
  }
  const std::size_t setup_stack_bytes = stack_high_water_bytes();
  repaint_stack();  // from here on, the high-water mark is the tick's (and the idle loop's)
  enable_interrupts();
  while (!g_done) {
    wait_for_interrupt();
  }
  // The start-up's mark apart: tools/mcu/stack_usage.py checks its static bound of
  // each root (start-up, tick) against the mark measured for it.
  put_kv("setup_stack_high_water_bytes", setup_stack_bytes);
  put_kv("tick_stack_high_water_bytes", stack_high_water_bytes());
  put_kv("stack_high_water_bytes",
         setup_stack_bytes > stack_high_water_bytes() ? setup_stack_bytes : stack_high_water_bytes());
  report(g_stack.scheduler());
  const bool done = g_controller.state() == ControllerState::kDone;
  const bool ok = done && g_stack.scheduler().stats().overruns == 0 && !stack_exhausted();
  put(ok ? "robotenis-fw: PASS\n" : "robotenis-fw: FAIL\n");
  return static_cast<int>(ok ? kExitOk : kExitTestFailed);
}
