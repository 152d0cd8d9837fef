#include "trajectory/trajectory.hpp"

#include <cmath>

#include "dynamics/inverse_dynamics.hpp"

namespace robotenis {
namespace {

bool all_finite(const Vec3& v) { return std::isfinite(v.x()) && std::isfinite(v.y()) && std::isfinite(v.z()); }

// The 4-5-6-7 polynomial s(u) = 35u^4 - 84u^5 + 70u^6 - 20u^7 and its derivatives
// s' = 140 u^3 (1-u)^3, s'' = 420 u^2 (1-u)^2 (1-2u), s''' = 840 u (1-u) (1 - 5u + 5u^2).
constexpr double kS4 = 35.0;
constexpr double kS5 = -84.0;
constexpr double kS6 = 70.0;
constexpr double kS7 = -20.0;
constexpr double kDs = 140.0;
constexpr double kD2s = 420.0;
constexpr double kD3s = 840.0;
constexpr double kD3sRoot = 5.0;  // the 5 of 1 - 5u + 5u^2
/// The peak of |s''| is at u* = (5 - sqrt 5) / 10.
constexpr double kPeakAccelRootA = 5.0;
constexpr double kPeakAccelRootB = 10.0;
/// A segment is validated at most at this many sample points.
constexpr double kMaxValidationSamples = 1e7;

// s and its derivatives with respect to u.
struct Profile {
  double s, ds, d2s, d3s;
};

Profile profile(double u) {
  const double u2 = u * u;
  const double u3 = u2 * u;
  const double w = 1.0 - u;
  Profile pr;
  pr.s = u2 * u2 * (kS4 + u * (kS5 + u * (kS6 + kS7 * u)));
  pr.ds = kDs * u3 * w * w * w;
  pr.d2s = kD2s * u2 * w * w * (1.0 - 2.0 * u);
  pr.d3s = kD3s * u * w * (1.0 + u * (-kD3sRoot + kD3sRoot * u));
  return pr;
}

}  // namespace

double peak_acceleration_factor() {
  const double u = (kPeakAccelRootA - std::sqrt(kPeakAccelRootA)) / kPeakAccelRootB;
  return kD2s * u * u * (1.0 - u) * (1.0 - u) * (1.0 - 2.0 * u);
}

Result<Segment> Segment::make(const Vec3& start_m, const Vec3& end_m, double v_max_m_s, double a_max_m_s2) {
  if (!all_finite(start_m) || !all_finite(end_m)) return Error{Status::kInvalidArgument, 0, "waypoint is not finite"};
  if (!std::isfinite(v_max_m_s) || v_max_m_s <= 0.0) {
    return Error{Status::kInvalidArgument, 0, "v_max must be a positive number [m/s]", v_max_m_s, 0.0};
  }
  if (!std::isfinite(a_max_m_s2) || a_max_m_s2 <= 0.0) {
    return Error{Status::kInvalidArgument, 0, "a_max must be a positive number [m/s^2]", a_max_m_s2, 0.0};
  }
  const double length = (end_m - start_m).norm();
  if (!(length > 1e-9)) return Error{Status::kInvalidArgument, 0, "segment has zero length", length, 0.0};
  Segment s;
  s.start_ = start_m;
  s.end_ = end_m;
  const double t_v = kPeakVelocityFactor * length / v_max_m_s;
  const double t_a = std::sqrt(peak_acceleration_factor() * length / a_max_m_s2);
  s.duration_s_ = t_v > t_a ? t_v : t_a;
  if (!(s.duration_s_ <= kMaxSegmentDuration_s)) {
    return Error{Status::kInvalidArgument, 0, "limits too low: the segment would last too long [s]", s.duration_s_,
                 kMaxSegmentDuration_s};
  }
  return s;
}

CartesianSample Segment::eval(double t_s) const {
  CartesianSample out;
  double u = t_s / duration_s_;
  if (!(u > 0.0)) u = 0.0;  // also catches NaN
  if (u > 1.0) u = 1.0;
  const Profile pr = profile(u);
  const Vec3 delta = end_ - start_;
  const double inv_t = 1.0 / duration_s_;
  out.p_m = start_ + delta * pr.s;
  out.v_m_s = delta * (pr.ds * inv_t);
  out.a_m_s2 = delta * (pr.d2s * inv_t * inv_t);
  out.j_m_s3 = delta * (pr.d3s * inv_t * inv_t * inv_t);
  return out;
}

Result<void> Motion::build(const Vec3* waypoints_m, int count, double v_max_m_s, double a_max_m_s2) {
  count_ = 0;
  start_s_[0] = 0.0;
  if (waypoints_m == nullptr || count < 2) {
    return Error{Status::kInvalidArgument, 0, "a motion needs at least 2 waypoints", static_cast<double>(count), 2.0};
  }
  if (count > kMaxWaypoints) {
    return Error{Status::kCapacityExceeded, 0, "too many waypoints", static_cast<double>(count), kMaxWaypoints};
  }
  for (int i = 0; i + 1 < count; ++i) {
    const Result<Segment> s = Segment::make(waypoints_m[i], waypoints_m[i + 1], v_max_m_s, a_max_m_s2);
    if (!s.ok()) {
      Error e = s.error();
      e.index = i + 1;
      count_ = 0;
      return e;
    }
    segments_[static_cast<std::size_t>(i)] = *s;
    start_s_[static_cast<std::size_t>(i) + 1U] = start_s_[static_cast<std::size_t>(i)] + s->duration_s();
    if (!(start_s_[static_cast<std::size_t>(i) + 1U] <= kMaxMotionDuration_s)) {
      count_ = 0;
      return Error{Status::kCapacityExceeded,
                   0,
                   "motion too long: its segments together would last over [s]",
                   start_s_[static_cast<std::size_t>(i) + 1U],
                   kMaxMotionDuration_s,
                   i + 1};
    }
  }
  count_ = count - 1;
  return Error{};
}

int Motion::segment_at(double t_s) const {
  // Largest i with start_s_[i] <= t, in [0, count_ - 1].
  int lo = 0;
  int hi = count_ - 1;
  while (lo < hi) {
    const int mid = (lo + hi + 1) / 2;
    if (start_s_[static_cast<std::size_t>(mid)] <= t_s) {
      lo = mid;
    } else {
      hi = mid - 1;
    }
  }
  return lo;
}

int Motion::segment_at(double t_s, int hint) const {
  if (hint < 0 || hint >= count_) return segment_at(t_s);
  const auto start = [this](int i) { return start_s_[static_cast<std::size_t>(i)]; };
  for (int i = hint; i < count_ && i <= hint + 1; ++i) {
    // Segment i holds [start(i), start(i+1)); the last one also everything after it.
    if (start(i) <= t_s && (i == count_ - 1 || t_s < start(i + 1))) return i;
  }
  return segment_at(t_s);
}

CartesianSample Motion::eval(double t_s) const { return eval(t_s, -1); }

CartesianSample Motion::eval(double t_s, int hint) const {
  if (count_ == 0) return CartesianSample{};
  const int i = segment_at(t_s, hint);
  return segments_[static_cast<std::size_t>(i)].eval(t_s - start_s_[static_cast<std::size_t>(i)]);
}

namespace {

/// Checks one sample of a segment; `h` is the spacing of the samples around it.
/// The kinematic checks, or (`torque_pass`) the torque only.
Error check_sample(const CartesianSample& s, double h, const DeltaKinematics& kin, const InverseDynamics& dyn,
                   const MotionCheckOptions& options, bool torque_pass) {
  const Result<JointMotion> j = kin.inverse_motion(s.p_m, s.v_m_s, s.a_m_s2);
  if (!j.ok()) return j.error();
  Error e = kin.check_joint_limits(j->alpha_rad);
  const PoseTerms terms = kin.pose_terms(s.p_m, j->alpha_rad);
  if (e.code == Status::kOk) e = kin.check_conditioning(terms);
  if (e.code != Status::kOk) return e;
  const DriveParams& d = kin.params().drive;
  for (int i = 0; i < kNumArms && options.check_joint_velocity && !torque_pass; ++i) {
    // To first order, the rate anywhere within h/2 of this sample.
    const double reach = std::fabs(j->alpha_dot_rad_s[i]) + std::fabs(j->alpha_ddot_rad_s2[i]) * 0.5 * h;
    if (reach > d.velocity_limit_rad_s) {
      return Error{Status::kJointLimit, static_cast<std::int16_t>(i + 1),
                   "joint velocity above the drive velocity limit [rad/s]", reach, d.velocity_limit_rad_s};
    }
  }
  if (!options.check_torque || !torque_pass) return Error{};
  const Result<DynamicsResult> tau = dyn.compute(terms, *j, s.v_m_s, s.a_m_s2);
  if (!tau.ok()) return tau.error();
  for (int i = 0; i < kNumArms; ++i) {
    if (!(std::fabs(tau->tau_Nm[i]) <= d.torque_limit_Nm)) {
      return Error{Status::kJointLimit, static_cast<std::int16_t>(i + 1),
                   "torque the motion needs above the drive torque limit [N m] (lower --amax or --vmax)",
                   tau->tau_Nm[i], d.torque_limit_Nm};
    }
  }
  return Error{};
}

/// Every check of one segment: its waypoints, then its samples.
Error check_segment(const Segment& seg, const DeltaKinematics& kin, const InverseDynamics& dyn,
                    const MotionCheckOptions& options) {
  for (const Vec3* w : {&seg.start(), &seg.end()}) {
    Error e = kin.check_workspace(*w);
    if (e.code != Status::kOk) return e;
  }
  const double by_count = seg.duration_s() / options.min_samples_per_segment;
  const double h = by_count < options.sample_period_s ? by_count : options.sample_period_s;
  const double n_samples = std::ceil(seg.duration_s() / h);
  if (!(n_samples < kMaxValidationSamples)) {
    return Error{Status::kInvalidArgument, 0, "too many validation samples in a segment", n_samples,
                 kMaxValidationSamples};
  }
  const int steps = static_cast<int>(n_samples);
  // Kinematics first (reach, joint limits, conditioning, joint rate) over the
  // whole segment, then the torque: a speed too high is named as such.
  for (const bool torque_pass : {false, true}) {
    for (int n = 0; n <= steps; ++n) {
      const double t = n == steps ? seg.duration_s() : n * h;
      Error e = check_sample(seg.eval(t), h, kin, dyn, options, torque_pass);
      if (e.code != Status::kOk) return e;
    }
  }
  return Error{};
}

}  // namespace

Result<void> validate_motion(const Motion& motion, const DeltaKinematics& kin, const MotionCheckOptions& options) {
  if (motion.segment_count() < 1) return Error{Status::kInvalidArgument, 0, "the motion is empty"};
  if (!(options.sample_period_s > 0.0)) {
    return Error{Status::kInvalidArgument, 0, "sample period must be > 0", options.sample_period_s, 0.0};
  }
  if (options.min_samples_per_segment < 1) {
    return Error{Status::kInvalidArgument, 0, "at least 1 validation interval per segment",
                 static_cast<double>(options.min_samples_per_segment), 1.0};
  }
  const InverseDynamics dyn(kin.params(), DynamicsModel::kFull);
  for (int k = 0; k < motion.segment_count(); ++k) {
    Error e = check_segment(motion.segment(k), kin, dyn, options);
    if (e.code != Status::kOk) {
      e.index = k + 1;
      return e;
    }
  }
  return Error{};
}

}  // namespace robotenis
