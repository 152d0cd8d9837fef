#include "control/control_law.hpp"

#include <cmath>
#include <cstring>

namespace robotenis {

const char* to_string(ControlForm f) {
  switch (f) {
    case ControlForm::kFfpd: return "ffpd";
    case ControlForm::kFfpdVel: return "ffpd-vel";
    case ControlForm::kPdVel: return "pd-vel";
    case ControlForm::kPd: return "pd";
  }
  return "unknown";
}

Status parse_control_form(const char* text, ControlForm& out) {
  if (text == nullptr) return Status::kInvalidArgument;
  if (std::strcmp(text, "ffpd") == 0) {
    out = ControlForm::kFfpd;
    return Status::kOk;
  }
  if (std::strcmp(text, "ffpd-vel") == 0) {
    out = ControlForm::kFfpdVel;
    return Status::kOk;
  }
  if (std::strcmp(text, "pd-vel") == 0) {
    out = ControlForm::kPdVel;
    return Status::kOk;
  }
  if (std::strcmp(text, "pd") == 0) {
    out = ControlForm::kPd;
    return Status::kOk;
  }
  return Status::kInvalidArgument;
}

Result<ControlLaw> ControlLaw::make(const ControlGains& gains, const DriveParams& drive) {
  if (!std::isfinite(gains.kp_per_s) || gains.kp_per_s < 0.0) {
    return Error{Status::kInvalidArgument, 0, "Kp must be >= 0 [1/s]", gains.kp_per_s, 0.0};
  }
  if (!std::isfinite(gains.kd) || gains.kd < 0.0) {
    return Error{Status::kInvalidArgument, 0, "Kd must be >= 0", gains.kd, 0.0};
  }
  if (!std::isfinite(drive.velocity_gain_Nms_per_rad) || drive.velocity_gain_Nms_per_rad <= 0.0) {
    return Error{Status::kInvalidArgument, 0, "K_V must be > 0 [N m s/rad]", drive.velocity_gain_Nms_per_rad, 0.0};
  }
  if (!std::isfinite(drive.velocity_limit_rad_s) || drive.velocity_limit_rad_s <= 0.0) {
    return Error{Status::kInvalidArgument, 0, "velocity limit must be > 0 [rad/s]", drive.velocity_limit_rad_s, 0.0};
  }
  ControlLaw law;
  law.gains_ = gains;
  law.velocity_gain_Nms_per_rad_ = drive.velocity_gain_Nms_per_rad;
  law.velocity_limit_rad_s_ = drive.velocity_limit_rad_s;
  return law;
}

ControlOutput ControlLaw::update(const ControlInput& in) const {
  const ControlGains& g = gains_;
  Vec3 ref = g.kp_per_s * (in.alpha_d_rad - in.alpha_rad) + g.kd * (in.alpha_dot_d_rad_s - in.alpha_dot_rad_s);
  switch (g.form) {
    case ControlForm::kFfpd: ref += in.tau_d_Nm / velocity_gain_Nms_per_rad_; break;
    case ControlForm::kFfpdVel: ref += in.tau_d_Nm / velocity_gain_Nms_per_rad_ + in.alpha_dot_ff_rad_s; break;
    case ControlForm::kPdVel: ref += in.alpha_dot_ff_rad_s; break;
    case ControlForm::kPd: break;
  }
  const double limit = velocity_limit_rad_s_;
  ControlOutput out;
  for (int i = 0; i < kNumArms; ++i) {
    double v = ref[i];
    const auto k = static_cast<std::size_t>(i);
    if (!std::isfinite(v)) {
      v = 0.0;  // never forward a non-finite reference to a drive
      out.clamped[k] = true;
    } else if (v > limit) {
      v = limit;
      out.clamped[k] = true;
    } else if (v < -limit) {
      v = -limit;
      out.clamped[k] = true;
    }
    out.velocity_ref_rad_s[i] = v;
  }
  return out;
}

}  // namespace robotenis
