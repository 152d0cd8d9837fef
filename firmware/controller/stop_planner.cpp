#include "controller/stop_planner.hpp"

#include <cmath>
#include <limits>

namespace robotenis {
namespace {
constexpr double kAtRest_m_s = 1e-6;
constexpr double kReactionTicks = 2.0;
constexpr double kFar_m = 1e9;
}  // namespace

StopPlanner::StopPlanner(const RobotParams& params, double stop_decel_m_s2, double workspace_margin_m)
    : kin_(params),
      dyn_(params, DynamicsModel::kFull),
      limits_(params.limits),
      torque_limit_Nm_(params.drive.torque_limit_Nm),
      period_s_(params.control_period_s),
      stop_decel_(stop_decel_m_s2),
      margin_(workspace_margin_m) {}

double StopPlanner::distance_to_face_m(const Vec3& p_m, const Vec3& dir, double widen_m) const {
  double d = kFar_m;
  for (int k = 0; k < 3; ++k) {
    const auto uk = static_cast<std::size_t>(k);
    if (dir[k] > 0.0) d = std::fmin(d, (limits_.workspace_max_m[uk] + widen_m - p_m[k]) / dir[k]);
    if (dir[k] < 0.0) d = std::fmin(d, (limits_.workspace_min_m[uk] - widen_m - p_m[k]) / dir[k]);
  }
  return d;
}

double StopPlanner::torque_limited_decel(const Vec3& p0_m, const Vec3& v0_m_s, const Vec3& dir) const {
  // The torque is affine in the deceleration at a given pose and velocity.
  const Result<DynamicsResult> at0 = dyn_.compute(kin_, p0_m, v0_m_s, Vec3::Zero());
  const Result<DynamicsResult> at1 = dyn_.compute(kin_, p0_m, v0_m_s, -dir);
  if (!at0.ok() || !at1.ok()) return stop_decel_;  // no model here: the default
  const double limit = kStopTorqueShare * torque_limit_Nm_;
  double a = kMaxStopRampDecel_m_s2;
  for (int i = 0; i < kNumArms; ++i) {
    const double t0 = at0->tau_Nm[i];
    const double slope = at1->tau_Nm[i] - t0;
    if (slope > 0.0) a = std::fmin(a, (limit - t0) / slope);
    if (slope < 0.0) a = std::fmin(a, (-limit - t0) / slope);
  }
  return a > 0.0 ? a : 0.0;
}

StopPlanner::Plan StopPlanner::plan(const Vec3& p0_m, const Vec3& v0_m_s) const {
  Plan out;
  out.ramp.p0_m = p0_m;
  out.ramp.decel_m_s2 = stop_decel_;
  const double v0 = v0_m_s.norm();
  if (!(v0 > kAtRest_m_s)) return out;  // at rest: hold where it stands
  const Vec3 dir = v0_m_s / v0;
  out.ramp.dir = dir;
  out.ramp.v0_m_s = v0;
  const double room = distance_to_face_m(p0_m, dir, 0.5 * margin_) - kReactionTicks * period_s_ * v0;
  out.needed_m_s2 = room > 0.0 ? v0 * v0 / (2.0 * room) : std::numeric_limits<double>::infinity();
  out.allowed_m_s2 = torque_limited_decel(p0_m, v0_m_s, dir);
  out.fits = out.needed_m_s2 <= out.allowed_m_s2;
  const double a = std::fmin(out.needed_m_s2, out.allowed_m_s2);
  out.ramp.decel_m_s2 = std::fmax(stop_decel_, a);
  return out;
}

}  // namespace robotenis
