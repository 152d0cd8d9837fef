// The one assembly of the control core: the Controller and the Scheduler that
// runs its tasks, wired to a DrivePort and a Clock. Every program builds the
// stack through this class - robotenis-fw on the board, the host simulation,
// the benchmark and the tests - so they all run the same tasks in the same
// order at the same period. Allocation-free: the stack is one object, placed
// wherever the caller likes (static storage on a board, the heap at start-up
// on a host).
//
//   ControllerStack stack;
//   ROBOTENIS_TRY(stack.assemble(params, config, drives, clock));
//   ROBOTENIS_TRY(stack.load_motion(motion));
//   ROBOTENIS_TRY(stack.start());
//   while (!stack.controller().finished()) { wait for the period; (void)stack.tick(); }
#pragma once

#include <cstdint>
#include <optional>

#include "controller/controller.hpp"
#include "core/status.hpp"
#include "drive/drive_port.hpp"
#include "params/robot_params.hpp"
#include "scheduler/clock.hpp"
#include "scheduler/scheduler.hpp"
#include "trajectory/trajectory.hpp"

namespace robotenis {

class ControllerStack {
 public:
  ControllerStack() = default;
  ControllerStack(const ControllerStack&) = delete;
  ControllerStack& operator=(const ControllerStack&) = delete;

  /// Configures the controller for `params` and `config` on `drives`, and
  /// builds the scheduler on `clock` at the robot's control period with the
  /// controller's tasks. `drives` and `clock` must outlive the stack.
  /// @retval the controller's configuration error, or the scheduler's
  /// @retval kNotReady  already assembled
  Result<void> assemble(const RobotParams& params, const ControllerConfig& config, DrivePort& drives,
                        const Clock& clock);

  /// The motion to fly (validated by the controller; it must outlive the run).
  Result<void> load_motion(const MotionPath& motion);

  /// Freezes the task table and starts the controller (the drives are enabled on the next ticks).
  /// @retval kNotReady  not assembled, no motion, or already started
  Result<void> start();
  /// The same for the target mode (Controller::start_targets): approach `ready_m`, hold, take targets.
  /// @retval kNotReady  not assembled, or already started; the ready point's error
  Result<void> start_targets(const Vec3& ready_m);

  /// One control period: every task once, in order.
  Status tick();

  bool assembled() const { return scheduler_.has_value(); }
  Controller& controller() { return controller_; }
  const Controller& controller() const { return controller_; }
  /// Only after assemble().
  Scheduler& scheduler() { return *scheduler_; }
  const Scheduler& scheduler() const { return *scheduler_; }
  /// [ns] The control period the scheduler runs at.
  std::uint64_t period_ns() const { return period_ns_; }

 private:
  Controller controller_{};
  std::optional<Scheduler> scheduler_{};
  std::uint64_t period_ns_ = 0;
};

}  // namespace robotenis
