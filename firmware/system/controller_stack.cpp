#include "system/controller_stack.hpp"

#include <cmath>

namespace robotenis {
namespace {

constexpr double kNsPerS = 1e9;

}  // namespace

Result<void> ControllerStack::assemble(const RobotParams& params, const ControllerConfig& config, DrivePort& drives,
                                       const Clock& clock) {
  if (scheduler_.has_value()) return make_error(Status::kNotReady, "the controller stack is already assembled");
  ROBOTENIS_TRY(controller_.configure(params, config, drives));
  SchedulerConfig sc;
  sc.period_ns = static_cast<std::uint64_t>(std::llround(params.control_period_s * kNsPerS));
  period_ns_ = sc.period_ns;
  scheduler_.emplace(clock, sc);
  // Result<void> takes a Status as well as a Result: the controller's API may return either.
  const Result<void> added = controller_.add_tasks(*scheduler_);
  if (!added.ok()) {
    scheduler_.reset();
    return with_context(added.error(), "the scheduler refused the controller's tasks");
  }
  return {};
}

Result<void> ControllerStack::load_motion(const MotionPath& motion) { return controller_.load_motion(motion); }

Result<void> ControllerStack::start() {
  if (!scheduler_.has_value()) return make_error(Status::kNotReady, "the controller stack is not assembled");
  const Result<void> s = scheduler_->start();
  if (!s.ok()) return with_context(s.error(), "the scheduler did not start");
  const Result<void> c = controller_.start();
  if (!c.ok()) return with_context(c.error(), "the controller did not start");
  return {};
}

Result<void> ControllerStack::start_targets(const Vec3& ready_m) {
  if (!scheduler_.has_value()) return make_error(Status::kNotReady, "the controller stack is not assembled");
  const Result<void> s = scheduler_->start();
  if (!s.ok()) return with_context(s.error(), "the scheduler did not start");
  const Result<void> c = controller_.start_targets(ready_m);
  if (!c.ok()) return with_context(c.error(), "the controller did not start the target mode");
  return {};
}

Status ControllerStack::tick() {
  if (!scheduler_.has_value()) return Status::kNotReady;
  return scheduler_->tick();
}

}  // namespace robotenis
