#include "host_sim/direct_drives.hpp"

#include <cmath>

namespace robotenis::host_sim {

DirectDrives::DirectDrives(Plant& plant) : plant_(plant) {}

void DirectDrives::reset() {
  due_ = DriveCommand{};
  latest_ = DriveCommand{};
  stats_ = DirectDrivesStats{};
}

Status DirectDrives::DoRead(std::uint64_t /*now_us*/, DriveFeedback& out) {
  const std::array<double, kNumArms>& pos = plant_.measured_joint_rad();
  for (std::size_t i = 0; i < out.axis.size(); ++i) {
    AxisFeedback& a = out.axis[i];
    a.position_rad = pos[i];
    a.fresh = true;
    a.enabled = due_.enable;
    a.fault = DriveFault::kNone;
    a.error_code = 0;
  }
  ++stats_.reads;
  return Status::kOk;
}

Status DirectDrives::DoWrite(std::uint64_t /*now_us*/, const DriveCommand& cmd) {
  for (double v : cmd.velocity_rad_s) {
    if (!std::isfinite(v)) {
      ++stats_.rejected_writes;
      return Status::kInvalidArgument;
    }
  }
  latest_ = cmd;
  ++stats_.writes;
  return Status::kOk;
}

void DirectDrives::advance_one_tick() {
  DriveInput in;
  in.velocity_ref_rad_s = due_.velocity_rad_s;
  in.enabled = {due_.enable, due_.enable, due_.enable};
  // Finite by construction (DoWrite checks), so the plant accepts it.
  const Status s = plant_.set_drive_input(in);
  (void)s;
  if (!brakes_ || due_.enable || !plant_.braked_still(kBrakeHeldRate_rad_s)) plant_.tick();
  due_ = latest_;
  ++stats_.ticks;
}

}  // namespace robotenis::host_sim
