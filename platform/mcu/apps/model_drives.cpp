#include "apps/model_drives.hpp"

#include <cmath>

namespace robotenis::mcu {
namespace {

constexpr int kSubsteps = 10;  // integration steps per control period
constexpr double kTwoPi = 2.0 * kPi;

}  // namespace

ModelDrives::ModelDrives(const RobotParams& params)
    : params_(params), counts_per_rad_(params.drive.encoder_counts_per_motor_rev * params.drive.gear_ratio / kTwoPi) {}

void ModelDrives::reset(const Vec3& alpha_rad) {
  alpha_rad_ = alpha_rad;
  alpha_dot_rad_s_ = Vec3::Zero();
  due_ = DriveCommand{};
  latest_ = DriveCommand{};
  due_load_Nm_ = Vec3::Zero();
  enabled_ = false;
}

void ModelDrives::advance(const Vec3& load_Nm) {
  const double h = params_.control_period_s / kSubsteps;
  const double kv = params_.drive.velocity_gain_Nms_per_rad;
  const double limit = params_.drive.torque_limit_Nm;
  const double inertia = params_.inertia.arm_motor_inertia_kgm2;
  for (int i = 0; i < kNumArms; ++i) {
    if (!enabled_) {
      alpha_dot_rad_s_[i] = 0.0;  // the brake holds the arm
      continue;
    }
    const double w_ref = due_.velocity_rad_s[static_cast<std::size_t>(i)];
    for (int s = 0; s < kSubsteps; ++s) {
      const double tau = std::fmax(-limit, std::fmin(limit, kv * (w_ref - alpha_dot_rad_s_[i])));
      alpha_dot_rad_s_[i] += h * (tau - due_load_Nm_[i]) / inertia;
      alpha_rad_[i] += h * alpha_dot_rad_s_[i];
    }
  }
  due_ = latest_;
  due_load_Nm_ = load_Nm;
  enabled_ = due_.enable;
}

void ModelDrives::emergency_disable() {
  latest_ = DriveCommand{};
  due_ = DriveCommand{};
  enabled_ = false;
}

Status ModelDrives::DoRead(std::uint64_t /*now_us*/, DriveFeedback& out) {
  for (int i = 0; i < kNumArms; ++i) {
    AxisFeedback& a = out.axis[static_cast<std::size_t>(i)];
    a.position_rad = std::round(alpha_rad_[i] * counts_per_rad_) / counts_per_rad_;
    a.fresh = true;
    a.enabled = enabled_;
    a.fault = DriveFault::kNone;
    a.error_code = 0;
  }
  return Status::kOk;
}

Status ModelDrives::DoWrite(std::uint64_t /*now_us*/, const DriveCommand& cmd) {
  for (double v : cmd.velocity_rad_s) {
    if (!std::isfinite(v)) {
      return Status::kInvalidArgument;
    }
  }
  latest_ = cmd;
  ++writes_;
  return Status::kOk;
}

}  // namespace robotenis::mcu
