#include "controller/controller_config.hpp"

#include <cmath>

namespace robotenis {
namespace {

constexpr double kMaxLeadPeriods = 10.0;
constexpr double kMaxEnableSettle_s = 10.0;
constexpr double kMaxStartTimeout_s = 60.0;
constexpr double kMinApproachSpeed_m_s = 0.001;
constexpr double kMaxApproachSpeed_m_s = 0.5;
constexpr double kMinApproachAccel_m_s2 = 0.01;
constexpr double kMaxApproachAccel_m_s2 = 10.0;
constexpr double kMaxStopDecel_m_s2 = 500.0;
constexpr double kMaxStopSettle_s = 1.0;
constexpr double kMaxWorkspaceMargin_m = 0.1;
constexpr double kMaxBrakeTimeout_s = 5.0;

bool within(double v, double lo, double hi) { return std::isfinite(v) && v >= lo && v <= hi; }

Error bad(const char* what, double value, double limit) {
  return Error{Status::kInvalidArgument, 0, what, value, limit};
}

}  // namespace

Result<void> validate(const ControllerConfig& c) {
  if (!(c.torque_margin > 0.0 && c.torque_margin <= 1.0)) {
    return bad("torque margin must be in (0, 1] of the drives' limit", c.torque_margin, 1.0);
  }
  if (!within(c.feedforward_lead_periods, 0.0, kMaxLeadPeriods)) {
    return bad("feed-forward lead must be in [0, 10] control periods", c.feedforward_lead_periods, kMaxLeadPeriods);
  }
  if (!within(c.approach_speed_m_s, kMinApproachSpeed_m_s, kMaxApproachSpeed_m_s)) {
    return bad("approach speed must be in [0.001, 0.5] m/s", c.approach_speed_m_s, kMaxApproachSpeed_m_s);
  }
  if (!within(c.approach_accel_m_s2, kMinApproachAccel_m_s2, kMaxApproachAccel_m_s2)) {
    return bad("approach acceleration must be in [0.01, 10] m/s^2", c.approach_accel_m_s2, kMaxApproachAccel_m_s2);
  }
  if (!within(c.start_timeout_s, 0.0, kMaxStartTimeout_s) || c.start_timeout_s == 0.0) {
    return bad("start timeout must be in (0, 60] s", c.start_timeout_s, kMaxStartTimeout_s);
  }
  if (!within(c.stop_decel_m_s2, 0.0, kMaxStopDecel_m_s2) || c.stop_decel_m_s2 == 0.0) {
    return bad("stop deceleration must be in (0, 500] m/s^2", c.stop_decel_m_s2, kMaxStopDecel_m_s2);
  }
  if (!within(c.stop_settle_s, 0.0, kMaxStopSettle_s)) {
    return bad("stop settle time must be in [0, 1] s", c.stop_settle_s, kMaxStopSettle_s);
  }
  if (!std::isfinite(c.stop_settle_rate_rad_s) || c.stop_settle_rate_rad_s <= 0.0) {
    return bad("stop settle rate must be > 0 [rad/s]", c.stop_settle_rate_rad_s, 0.0);
  }
  if (!within(c.workspace_margin_m, 0.0, kMaxWorkspaceMargin_m)) {
    return bad("workspace margin must be in [0, 0.1] m", c.workspace_margin_m, kMaxWorkspaceMargin_m);
  }
  if (!within(c.brake_timeout_s, 0.0, kMaxBrakeTimeout_s) || c.brake_timeout_s == 0.0) {
    return bad("brake timeout must be in (0, 5] s", c.brake_timeout_s, kMaxBrakeTimeout_s);
  }
  if (!within(c.enable_settle_s, 0.0, kMaxEnableSettle_s)) {
    return bad("enable settle time must be in [0, 10] s", c.enable_settle_s, kMaxEnableSettle_s);
  }
  if (!std::isfinite(c.start_tolerance_m) || !std::isfinite(c.approach_tolerance_m) || c.start_tolerance_m <= 0.0 ||
      c.approach_tolerance_m < c.start_tolerance_m) {
    return bad("start tolerances must satisfy 0 < start <= approach [m]", c.start_tolerance_m, c.approach_tolerance_m);
  }
  if (!std::isfinite(c.settle_s) || c.settle_s < 0.0) return bad("settle time must be >= 0 [s]", c.settle_s, 0.0);
  return validate(c.targets);
}

}  // namespace robotenis
