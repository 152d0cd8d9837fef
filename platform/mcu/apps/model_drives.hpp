// The drives and the robot inside the MCU image, for the budget run (the
// processor-in-the-loop run puts the host's plant behind the CAN link
// instead): three velocity-servo drives, tau = K_V (w_ref - w) saturated at
// the torque limit (seed eq. 10), each on a joint of the arm's inertia I_t,
// loaded by the torque the controller's own inverse dynamics predicts (the
// tick's feed-forward torque): the plant of a perfect model. 17-bit encoders
// through the gear; brakes hold a disabled joint.
//
// Timing as the in-process drives of the host (drive_port.hpp): read() at
// tick k returns the encoders sampled at the start of tick k; write() is
// applied from tick k+1 on; advance() integrates tick k with the command
// written at k-1. Nothing allocates; nothing blocks.
#pragma once

#include <cstdint>

#include "drive/drive_port.hpp"
#include "kinematics/kinematics.hpp"
#include "params/robot_params.hpp"

namespace robotenis::mcu {

class ModelDrives final : public DrivePort {
 public:
  explicit ModelDrives(const RobotParams& params);

  /// Places the joints at `alpha_rad`, at rest, disabled.
  void reset(const Vec3& alpha_rad);
  /// Integrates the current tick with the command due now, loaded by
  /// `load_Nm`; the command written this tick becomes due.
  void advance(const Vec3& load_Nm);
  /// Disables every drive at once (the fault handler's stop).
  void emergency_disable();

  const Vec3& alpha_rad() const { return alpha_rad_; }
  std::uint64_t writes() const { return writes_; }

 private:
  Status DoRead(std::uint64_t now_us, DriveFeedback& out) override;
  Status DoWrite(std::uint64_t now_us, const DriveCommand& cmd) override;

  RobotParams params_;
  double counts_per_rad_ = 0.0;
  Vec3 alpha_rad_ = Vec3::Zero();
  Vec3 alpha_dot_rad_s_ = Vec3::Zero();
  DriveCommand due_{};
  DriveCommand latest_{};
  Vec3 due_load_Nm_ = Vec3::Zero();
  bool enabled_ = false;
  std::uint64_t writes_ = 0;
};

}  // namespace robotenis::mcu
