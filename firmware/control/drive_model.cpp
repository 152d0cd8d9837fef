#include "control/drive_model.hpp"

namespace robotenis {

void DriveIntegral::update(const std::array<bool, kNumArms>& enabled, const Vec3& alpha_rad,
                           const Vec3& alpha_dot_rad_s) {
  if (!active()) return;
  for (int i = 0; i < kNumArms; ++i) {
    const auto a = static_cast<std::size_t>(i);
    if (!enabled[a]) {
      // Off: the drive holds no integral; it starts from here when it comes up.
      up_[a] = false;
      sum_(i) = 0.0;
      start_(i) = alpha_rad(i);
      sent_last_(i) = 0.0;
      sent_before_(i) = 0.0;
      torque_(i) = 0.0;
      continue;
    }
    if (up_[a]) sum_(i) += period_ * sent_before_(i);
    up_[a] = true;
    const double now = sum_(i) - (alpha_rad(i) - start_(i));
    // On to the instant the command acts: the last reference acts now, at about the last tick's error.
    const double ahead = now + lead_ * period_ * (sent_last_(i) - alpha_dot_rad_s(i));
    torque_(i) = ki_ * ahead;
  }
}

void DriveIntegral::sent(const Vec3& velocity_ref_rad_s) {
  if (!active()) return;
  for (int i = 0; i < kNumArms; ++i) {
    if (!up_[static_cast<std::size_t>(i)]) continue;
    sent_before_(i) = sent_last_(i);
    sent_last_(i) = velocity_ref_rad_s(i);
  }
}

void GearCompliance::update(bool follow, const Vec3& tau_d_Nm) {
  if (!active()) return;
  if (!follow) {
    have_last_ = false;
    windup_.setZero();
    rate_.setZero();
    return;
  }
  const Vec3 w = compliance_ * tau_d_Nm;
  rate_ = have_last_ ? Vec3((w - windup_) / period_) : Vec3::Zero();
  windup_ = w;
  have_last_ = true;
}

}  // namespace robotenis
