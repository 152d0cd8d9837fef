#include "config/motion_request.hpp"

#include <cstdio>

#include "config/motion_file.hpp"
#include "config/parse.hpp"
#include "dynamics/inverse_dynamics.hpp"

namespace robotenis::config {
namespace {

constexpr double kMinTorqueMargin = 0.1;

Result<void> build_path(const MotionRequest& r, double vmax, double amax, MotionStore& s) {
  const int n = static_cast<int>(s.waypoints.size());
  if (!r.pass_through) {
    ROBOTENIS_TRY(s.rest_to_rest.build(s.waypoints.data(), n, vmax, amax));
    s.path = &s.rest_to_rest;
    return {};
  }
  s.limits.v_max_m_s = vmax;
  s.limits.a_max_m_s2 = amax;
  ROBOTENIS_TRY(s.pass_through.plan(s.waypoints.data(), n, s.limits));
  s.path = &s.pass_through;
  return {};
}

/// --time-scale auto: the slowing, before the checks.
Result<void> scale(const MotionRequest& r, const RobotParams& params, double margin, MotionStore& s) {
  const DeltaKinematics kin(params);
  const InverseDynamics dyn(params, DynamicsModel::kFull);
  FeasibilityOptions fo;
  fo.torque_margin = margin;
  fo.sample_period_s = params.control_period_s;
  if (r.pass_through) {
    ROBOTENIS_ASSIGN_OR_RETURN(
        s.scaling, time_scale_auto(s.pass_through, s.waypoints.data(), static_cast<int>(s.waypoints.size()), s.limits,
                                   kin, dyn, fo));
  } else {
    ROBOTENIS_ASSIGN_OR_RETURN(s.scaling, time_scale_auto(s.rest_to_rest, kin, dyn, fo));
  }
  return {};
}

}  // namespace

Result<double> parse_torque_margin(const MotionRequest& r) {
  return parse_in_range(r.torque_margin, "--torque-margin", kMinTorqueMargin, 1.0);
}

namespace {

/// Everything of prepare_motion() once the waypoints are in `s.waypoints`.
Result<void> prepare_from_waypoints(const MotionRequest& r, const RobotParams& params, MotionStore& s) {
  ROBOTENIS_ASSIGN_OR_RETURN(const double vmax, parse_positive(r.vmax, "--vmax"));
  ROBOTENIS_ASSIGN_OR_RETURN(const double amax, parse_positive(r.amax, "--amax"));
  ROBOTENIS_ASSIGN_OR_RETURN(const double margin, parse_torque_margin(r));
  if (r.time_scale != "off" && r.time_scale != "auto") {
    return make_error(Status::kInvalidArgument, "--time-scale: '%s' is not 'off' or 'auto'", r.time_scale.c_str());
  }
  Result<void> built = build_path(r, vmax, amax, s);
  if (built.ok() && r.time_scale == "auto") built = scale(r, params, margin, s);
  if (!built.ok()) {
    s.path = nullptr;
    return with_context(built.error(), "motion rejected");
  }
  s.scaling.segments = s.path->segment_count();
  return {};
}

void clear(MotionStore& s) {
  s.path = nullptr;
  s.scaling = TimeScaleReport{};
  s.scaling.factor.fill(1.0);
}

}  // namespace

Result<void> prepare_motion(const MotionRequest& r, const RobotParams& params, MotionStore& s) {
  clear(s);
  ROBOTENIS_ASSIGN_OR_RETURN(s.waypoints, load_waypoints(r.file));
  return prepare_from_waypoints(r, params, s);
}

Result<void> build_motion_from_waypoints(const MotionRequest& r, const std::vector<Vec3>& waypoints,
                                         const RobotParams& params, MotionStore& s) {
  clear(s);
  s.waypoints = waypoints;
  ROBOTENIS_TRY(prepare_from_waypoints(r, params, s));
  const Result<void> valid = check_motion(r, params, s);
  if (!valid.ok()) s.path = nullptr;
  return valid;
}

Result<void> check_motion(const MotionRequest& r, const RobotParams& params, const MotionStore& s) {
  if (s.path == nullptr) return make_error(Status::kNotReady, "no motion to check");
  ROBOTENIS_ASSIGN_OR_RETURN(const double margin, parse_torque_margin(r));
  MotionCheckOptions check;
  check.torque_margin = margin;
  check.sample_period_s = params.control_period_s;
  const Result<void> valid = validate_path(*s.path, DeltaKinematics(params), check);
  if (!valid.ok()) return with_context(valid.error(), "motion rejected");
  return {};
}

Result<void> build_motion(const MotionRequest& r, const RobotParams& params, MotionStore& s) {
  ROBOTENIS_TRY(prepare_motion(r, params, s));
  const Result<void> valid = check_motion(r, params, s);
  if (!valid.ok()) s.path = nullptr;
  return valid;
}

std::string describe_scaling(const MotionStore& s) {
  if (s.scaling.slowed == 0) return "";
  std::string out = "time-scale auto slowed " + std::to_string(s.scaling.slowed) + " of " +
                    std::to_string(s.scaling.segments) + " segments:";
  char part[48];
  for (int i = 0; i < s.scaling.segments; ++i) {
    const double k = s.scaling.factor[static_cast<std::size_t>(i)];
    if (k == 1.0) continue;
    (void)std::snprintf(part, sizeof part, " %d x%.3f", i + 1, k);
    out += part;
  }
  return out;
}

}  // namespace robotenis::config
