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

/// One sample of a piece with its inverse kinematics, which the torque check may share.
struct CheckedSample {
  CartesianSample s;
  JointMotion joint;
  PoseTerms terms;
};

/// Every check of one sample but the workspace's; fills c.joint and c.terms.
Error check_sample(CheckedSample& c, double h, const DeltaKinematics& kin, const MotionCheckOptions& options) {
  const CartesianSample& s = c.s;
  const Result<JointMotion> j = kin.inverse_motion(s.p_m, s.v_m_s, s.a_m_s2, c.terms);
  if (!j.ok()) return j.error();
  c.joint = *j;
  Error e = kin.check_joint_limits(j->alpha_rad);
  if (e.code == Status::kOk) e = kin.check_conditioning(c.terms);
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

/// One sample grid of the torque check, as check_feasibility() samples the
/// whole path and check_piece_feasibility() one short piece, fed in time order
/// along the kinematic check: a sample at the very time and on the very piece
/// of a kinematic sample takes that sample's inverse kinematics (the same
/// computation on the same input), any other is computed as those functions
/// compute it. So the figures are theirs, bit for bit.
class TorqueGrid {
 public:
  TorqueGrid(const MotionPath& path, const DeltaKinematics& kin, const InverseDynamics& dyn,
             const FeasibilityOptions& fo)
      : path_(path), kin_(kin), dyn_(dyn), acc_(kin.params().drive, fo, nullptr, 0) {}

  /// check_feasibility()'s grid: the whole path in ceil(T / period) intervals.
  void start_whole_path(double period_s) {
    const double T = path_.duration_s();
    n_ = static_cast<int>(std::ceil(T / period_s));
    h_ = n_ > 0 ? T / n_ : 0.0;
    t0_ = 0.0;
    whole_ = true;
    prepare();
  }
  /// check_piece_feasibility()'s grid: piece `piece` in `intervals` equal intervals.
  void start_piece(int piece, int intervals) {
    t0_ = path_.piece_start_s(piece);
    h_ = (path_.piece_start_s(piece + 1) - t0_) / intervals;
    n_ = intervals;
    hint_ = piece;
    whole_ = false;
    prepare();
  }
  bool pending() const { return i_ <= n_ && failure_.code == Status::kOk; }

  /// The samples before the kinematic sample `c` (at `t_s` on `piece`), and the one with it.
  void advance_to(double t_s, int piece, const CheckedSample& c) {
    while (pending() && t_ < t_s) take(nullptr);
    if (pending() && t_ == t_s && hint_ == piece) take(&c);
  }
  /// The samples left, then the last interval.
  void finish() {
    while (pending()) take(nullptr);
    if (failure_.code == Status::kOk) acc_.finish();
  }
  /// An inverse kinematics or dynamics failure on the grid (`index` = the 1-based segment), else kOk.
  const Error& failure() const { return failure_; }
  /// The first violation (segment 0: none); complete after finish().
  const FeasibilityViolation& violation() const { return acc_.first(); }

 private:
  void prepare() {
    if (i_ > n_) return;
    t_ = whole_ ? i_ * h_ : t0_ + i_ * h_;
    if (whole_) hint_ = path_.piece_at(t_, hint_);
  }
  void take(const CheckedSample* shared) {
    const int segment = path_.segment_of_piece(hint_);
    CartesianSample fresh;
    const CartesianSample& c = shared != nullptr ? shared->s : (fresh = path_.eval(t_, hint_));
    const Result<detail::JointSample> js =
        shared != nullptr ? detail::joint_sample(dyn_, shared->terms, shared->joint, c.v_m_s, c.a_m_s2)
                          : detail::joint_sample(kin_, dyn_, c.p_m, c.v_m_s, c.a_m_s2);
    if (!js.ok()) {
      failure_ = js.error();
      failure_.index = segment + 1;
      return;
    }
    acc_.add(segment, t_, c.v_m_s, c.a_m_s2, *js);
    ++i_;
    prepare();
  }

  const MotionPath& path_;
  const DeltaKinematics& kin_;
  const InverseDynamics& dyn_;
  detail::FeasibilityAccumulator acc_;
  Error failure_{};
  int n_ = -1;
  int i_ = 0;
  int hint_ = 0;
  double h_ = 0.0;
  double t0_ = 0.0;
  double t_ = 0.0;
  bool whole_ = true;
};

/// The kinematic check of one piece (every sample, and the box between two),
/// feeding the torque grids that run along it (either may be null).
Error check_piece(const MotionPath& path, int piece, const DeltaKinematics& kin, const MotionCheckOptions& options,
                  TorqueGrid* whole, TorqueGrid* short_piece) {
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
  CheckedSample c;
  for (int n = 0; n <= steps; ++n) {
    const double t = n == steps ? t1 : t0 + n * h;
    // At t1 the next piece's start: the same state, the pieces join continuously.
    c.s = path.eval(t, piece);
    Error e = kin.check_workspace(c.s.p_m);
    if (e.code == Status::kOk) e = check_sample(c, h, kin, options);
    if (e.code == Status::kOk && n > 0) e = check_between(prev, c.s, h, kin);
    if (e.code != Status::kOk) return e;
    if (whole != nullptr) whole->advance_to(t, piece, c);
    if (short_piece != nullptr) short_piece->advance_to(t, piece, c);
    prev = c.s;
  }
  return Error{};
}

/// The torque check's verdict (as check_torque() gave it when it ran after the
/// kinematic check): a grid's failure, or the first violation as a kDriveLimit error.
Result<void> torque_verdict(const Error& failure, const FeasibilityViolation& v) {
  if (failure.code != Status::kOk) return failure;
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
  // The kinematic check, piece by piece; the first failure is the verdict.
  // The torque check (the full model every sample period over the whole path,
  // and again as densely as the kinematic check over a piece shorter than
  // min_samples_per_segment periods) runs along it, sharing the inverse
  // kinematics of the samples the grids have in common (for a piece of
  // min_samples_per_segment periods or more, all but the last); its verdict
  // counts only once the whole kinematic check has passed.
  const bool torque = options.check_torque && options.torque_margin != 0.0;
  FeasibilityOptions fo;
  fo.torque_margin = options.torque_margin;
  fo.sample_period_s = options.sample_period_s;
  fo.check_rate = options.check_joint_velocity;
  const Result<void> torque_options = torque ? check_feasibility_options(fo) : Result<void>{};
  const bool run_torque = torque && torque_options.ok();
  const InverseDynamics dyn(kin.params(), DynamicsModel::kFull);
  TorqueGrid whole(path, kin, dyn, fo);
  if (run_torque) whole.start_whole_path(options.sample_period_s);
  // The first short piece whose own grid failed or found a violation (the check of the later ones would not run).
  Error short_failure{};
  FeasibilityViolation short_violation{};
  for (int i = 0; i < path.piece_count(); ++i) {
    const bool is_short =
        path.piece_start_s(i + 1) - path.piece_start_s(i) < options.min_samples_per_segment * options.sample_period_s;
    const bool whole_clean = whole.failure().code == Status::kOk && whole.violation().segment == 0;
    const bool check_short =
        run_torque && is_short && whole_clean && short_failure.code == Status::kOk && short_violation.segment == 0;
    TorqueGrid piece_grid(path, kin, dyn, fo);
    if (check_short) piece_grid.start_piece(i, std::max(2, options.min_samples_per_segment));
    Error e = check_piece(path, i, kin, options, run_torque ? &whole : nullptr, check_short ? &piece_grid : nullptr);
    if (e.code != Status::kOk) {
      e.index = path.segment_of_piece(i) + 1;
      return e;
    }
    if (check_short) {
      piece_grid.finish();
      short_failure = piece_grid.failure();
      short_violation = piece_grid.violation();
    }
  }
  if (!torque) return {};
  if (!torque_options.ok()) return torque_options;
  whole.finish();
  if (whole.failure().code != Status::kOk || whole.violation().segment != 0) {
    return torque_verdict(whole.failure(), whole.violation());
  }
  return torque_verdict(short_failure, short_violation);
}

}  // namespace robotenis
