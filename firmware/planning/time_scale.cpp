#include "planning/time_scale.hpp"

#include <cmath>
#include <cstdio>

namespace robotenis {
namespace {

constexpr double kExtra = 1.02;         // slow a little beyond the estimate, so that it converges from above
constexpr double kMinStep = 1.01;       // and by at least 1 % a round
constexpr double kMaxFactor = 100.0;    // beyond this, slowing is not what the motion needs
constexpr std::size_t kLineSize = 160;  // one line naming a violation

/// The factor a segment with these figures needs, from its worst drive.
double needed_factor(const SegmentFeasibility& s, const DriveParams& d, double margin) {
  double k = 1.0;
  for (int i = 0; i < kNumArms; ++i) {
    const auto a = static_cast<std::size_t>(i);
    const double rt = s.peak_torque_Nm[a] / (margin * d.torque_limit_Nm);
    const double rv = s.peak_rate_rad_s[a] / d.velocity_limit_rad_s;
    if (rt > 1.0) k = std::fmax(k, std::sqrt(rt));
    if (rv > 1.0) k = std::fmax(k, rv);
  }
  return std::fmax(kMinStep, k * kExtra);
}

Error hopeless(const FeasibilityViolation& v, double margin) {
  char line[kLineSize];
  describe(v, margin, line, static_cast<int>(sizeof line));
  return make_error(Status::kInvalidArgument, "no slowing makes the motion feasible (%s)", line);
}

}  // namespace

Result<TimeScaleReport> time_scale_auto(Motion& motion, const DeltaKinematics& kin, const InverseDynamics& dyn,
                                        const FeasibilityOptions& opt) {
  TimeScaleReport rep;
  rep.segments = motion.segment_count();
  rep.factor.fill(1.0);
  static std::array<SegmentFeasibility, Motion::kMaxSegments> figures;  // 20 kB: not on the stack
  for (rep.rounds = 0; rep.rounds <= kMaxTimeScaleRounds; ++rep.rounds) {
    ROBOTENIS_ASSIGN_OR_RETURN(const FeasibilityViolation v,
                               check_feasibility(motion, kin, dyn, opt, figures.data(), Motion::kMaxSegments));
    if (v.segment == 0) return rep;
    if (rep.rounds == kMaxTimeScaleRounds) return hopeless(v, opt.torque_margin);
    for (int s = 0; s < motion.segment_count(); ++s) {
      const auto i = static_cast<std::size_t>(s);
      if (figures[i].feasible) continue;
      const double k = needed_factor(figures[i], kin.params().drive, opt.torque_margin);
      if (rep.factor[i] * k > kMaxFactor) return hopeless(v, opt.torque_margin);
      ROBOTENIS_TRY(motion.stretch_segment(s, k));
      if (rep.factor[i] == 1.0) ++rep.slowed;
      rep.factor[i] *= k;
    }
  }
  return rep;
}

Result<TimeScaleReport> time_scale_auto(PassThroughMotion& motion, const Vec3* waypoints_m, int count,
                                        PassThroughLimits& limits, const DeltaKinematics& kin,
                                        const InverseDynamics& dyn, const FeasibilityOptions& opt) {
  TimeScaleReport rep;
  rep.segments = count - 1;
  rep.factor.fill(1.0);
  static std::array<SegmentFeasibility, Motion::kMaxSegments> figures;
  double total = 1.0;
  for (rep.rounds = 0; rep.rounds <= kMaxTimeScaleRounds; ++rep.rounds) {
    ROBOTENIS_TRY(motion.plan(waypoints_m, count, limits));
    ROBOTENIS_ASSIGN_OR_RETURN(const FeasibilityViolation v,
                               check_feasibility(motion, kin, dyn, opt, figures.data(), Motion::kMaxSegments));
    if (v.segment == 0) break;
    if (rep.rounds == kMaxTimeScaleRounds) return hopeless(v, opt.torque_margin);
    double k = kMinStep;
    for (int s = 0; s < motion.segment_count(); ++s) {
      const auto i = static_cast<std::size_t>(s);
      if (!figures[i].feasible) k = std::fmax(k, needed_factor(figures[i], kin.params().drive, opt.torque_margin));
    }
    if (total * k > kMaxFactor) return hopeless(v, opt.torque_margin);
    total *= k;
    limits.v_max_m_s /= k;
    limits.a_max_m_s2 /= k * k;
  }
  if (total > 1.0) {
    for (int s = 0; s < rep.segments; ++s) rep.factor[static_cast<std::size_t>(s)] = total;
    rep.slowed = rep.segments;
  }
  return rep;
}

void describe(const FeasibilityViolation& v, double torque_margin, char* out, int size) {
  if (size <= 0) return;
  const auto n = static_cast<std::size_t>(size);
  if (v.segment == 0) {
    (void)std::snprintf(out, n, "feasible");
  } else if (v.torque) {
    (void)std::snprintf(out, n, "segment %d, drive %d: %.1f N m needed at t = %.3f s, above %.1f N m (%.2f x %.0f N m)",
                        v.segment, v.arm, v.needed, v.t_s, v.limit, torque_margin, v.limit / torque_margin);
  } else {
    (void)std::snprintf(out, n,
                        "segment %d, drive %d: %.2f rad/s needed at t = %.3f s, above the velocity limit %.2f rad/s",
                        v.segment, v.arm, v.needed, v.t_s, v.limit);
  }
}

}  // namespace robotenis
