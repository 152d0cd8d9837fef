#include "trajectory/motion_path.hpp"

#include <algorithm>
#include <cmath>

#include "dynamics/inverse_dynamics.hpp"
#include "planning/feasibility.hpp"
#include "trajectory/trajectory.hpp"

namespace robotenis {
namespace {

constexpr double kMaxPathSamples = 1e7;
constexpr double kChordFactor = 1.0 / 8.0;  // a C2 function between two samples: within h^2/8 max|f''| of its chord

/// Every check of one sample but the workspace's.
Error check_sample(const CartesianSample& s, double h, const DeltaKinematics& kin, const MotionCheckOptions& options) {
  const Result<JointMotion> j = kin.inverse_motion(s.p_m, s.v_m_s, s.a_m_s2);
  if (!j.ok()) return j.error();
  Error e = kin.check_joint_limits(j->alpha_rad);
  if (e.code == Status::kOk) e = kin.check_conditioning(kin.pose_terms(s.p_m, j->alpha_rad));
  if (e.code != Status::kOk || !options.check_joint_velocity) return e;
  const double limit = kin.params().drive.velocity_limit_rad_s;
  for (int i = 0; i < kNumArms; ++i) {
    // To first order, the rate anywhere within h/2 of this sample.
    const double reach = std::fabs(j->alpha_dot_rad_s[i]) + std::fabs(j->alpha_ddot_rad_s2[i]) * 0.5 * h;
    if (reach > limit) {
      return Error{Status::kJointLimit, static_cast<std::int16_t>(i + 1),
                   "joint velocity above the drive velocity limit [rad/s]", reach, limit};
    }
  }
  return Error{};
}

/// The box between two samples. An axis whose velocity keeps its sign over the
/// interval (to first order) is monotone there: its extremes are the samples.
/// One whose velocity changes sign turns inside the interval, and stays within
/// h^2/8 max|p''| of the larger (smaller) end, with max|p''| bounded to first
/// order by the samples' acceleration and jerk.
Error check_between(const CartesianSample& a, const CartesianSample& b, double h, const DeltaKinematics& kin) {
  const double accel = std::fmax(a.a_m_s2.norm(), b.a_m_s2.norm()) + h * std::fmax(a.j_m_s3.norm(), b.j_m_s3.norm());
  const double bulge = kChordFactor * h * h * accel;
  Vec3 hi = a.p_m.cwiseMax(b.p_m);
  Vec3 lo = a.p_m.cwiseMin(b.p_m);
  for (int k = 0; k < 3; ++k) {
    if (a.v_m_s[k] * b.v_m_s[k] >= 0.0) continue;  // no turn on this axis: monotone (or still) there
    hi[k] += bulge;
    lo[k] -= bulge;
  }
  Error e = kin.check_workspace(hi);
  if (e.code == Status::kOk) e = kin.check_workspace(lo);
  return e;
}

Error check_piece(const MotionPath& path, int piece, const DeltaKinematics& kin, const MotionCheckOptions& options) {
  const double t0 = path.piece_start_s(piece);
  const double t1 = path.piece_start_s(piece + 1);
  const double by_count = (t1 - t0) / options.min_samples_per_segment;
  const double spacing = by_count < options.sample_period_s ? by_count : options.sample_period_s;
  const double n_samples = spacing > 0.0 ? std::ceil((t1 - t0) / spacing) : 1.0;
  if (!(n_samples < kMaxPathSamples)) {
    return Error{Status::kInvalidArgument, 0, "too many validation samples in a piece", n_samples, kMaxPathSamples};
  }
  const int steps = n_samples < 1.0 ? 1 : static_cast<int>(n_samples);
  const double h = (t1 - t0) / steps;
  CartesianSample prev;
  for (int n = 0; n <= steps; ++n) {
    const double t = n == steps ? t1 : t0 + n * h;
    // At t1 the next piece's start: the same state, the pieces join continuously.
    const CartesianSample s = path.eval(t, piece);
    Error e = kin.check_workspace(s.p_m);
    if (e.code == Status::kOk) e = check_sample(s, h, kin, options);
    if (e.code == Status::kOk && n > 0) e = check_between(prev, s, h, kin);
    if (e.code != Status::kOk) return e;
    prev = s;
  }
  return Error{};
}

Result<void> check_torque(const MotionPath& path, const DeltaKinematics& kin, const MotionCheckOptions& options) {
  if (!options.check_torque || options.torque_margin == 0.0) return {};
  FeasibilityOptions fo;
  fo.torque_margin = options.torque_margin;
  fo.sample_period_s = options.sample_period_s;
  fo.check_rate = options.check_joint_velocity;
  const InverseDynamics dyn(kin.params(), DynamicsModel::kFull);
  ROBOTENIS_ASSIGN_OR_RETURN(FeasibilityViolation v, check_feasibility(path, kin, dyn, fo, nullptr, 0));
  // A piece shorter than min_samples_per_segment sample periods is checked again on its own, as densely.
  for (int i = 0; i < path.piece_count() && v.segment == 0; ++i) {
    const double t0 = path.piece_start_s(i);
    const double t1 = path.piece_start_s(i + 1);
    if (t1 - t0 >= options.min_samples_per_segment * options.sample_period_s) continue;
    ROBOTENIS_ASSIGN_OR_RETURN(
        v, check_piece_feasibility(path, i, kin, dyn, fo, std::max(2, options.min_samples_per_segment)));
  }
  if (v.segment == 0) return {};
  const Error e{Status::kDriveLimit,
                static_cast<std::int16_t>(v.arm),
                v.torque ? "torque the motion needs above the drive's torque limit x margin [N m] "
                           "(lower --vmax/--amax, or --time-scale auto)"
                         : "joint velocity above the drive velocity limit [rad/s]",
                v.needed,
                v.limit,
                v.segment};
  return with_context(e, "at t = %.3f s", v.t_s);
}

}  // namespace

double MotionPath::segment_start_s(int s) const {
  if (s >= segment_count()) return duration_s();
  for (int i = 0; i < piece_count(); ++i) {
    if (segment_of_piece(i) >= s) return piece_start_s(i);
  }
  return duration_s();
}

int MotionPath::segment_at(double t_s, int hint) const {
  if (piece_count() < 1) return -1;
  return segment_of_piece(piece_at(t_s, hint));
}

Result<void> validate_path(const MotionPath& path, const DeltaKinematics& kin, const MotionCheckOptions& options) {
  if (path.piece_count() < 1) return Error{Status::kInvalidArgument, 0, "the motion is empty"};
  if (!(options.sample_period_s > 0.0)) {
    return Error{Status::kInvalidArgument, 0, "sample period must be > 0", options.sample_period_s, 0.0};
  }
  if (options.min_samples_per_segment < 1) {
    return Error{Status::kInvalidArgument, 0, "at least 1 validation interval per segment",
                 static_cast<double>(options.min_samples_per_segment), 1.0};
  }
  for (int i = 0; i < path.piece_count(); ++i) {
    Error e = check_piece(path, i, kin, options);
    if (e.code != Status::kOk) {
      e.index = path.segment_of_piece(i) + 1;
      return e;
    }
  }
  return check_torque(path, kin, options);
}

}  // namespace robotenis
