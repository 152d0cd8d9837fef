#include "planning/feasibility.hpp"

namespace robotenis::detail {
namespace {

/// Max of |f| over an interval from its sampled ends and a curvature estimate
/// (the second difference of the samples around it): h^2/8 max|f''|, twice.
double between(double f0, double f1, double second_difference) {
  constexpr double kChordFactor = 1.0 / 8.0;
  constexpr double kSafety = 2.0;
  return std::fmax(std::fabs(f0), std::fabs(f1)) + kSafety * kChordFactor * std::fabs(second_difference);
}

}  // namespace

Result<JointSample> joint_sample(const DeltaKinematics& kin, const InverseDynamics& dyn, const Vec3& p, const Vec3& v,
                                 const Vec3& a) {
  PoseTerms terms;
  JointMotion jm;
  ROBOTENIS_ASSIGN_OR_RETURN(jm, kin.inverse_motion(p, v, a, terms));
  return joint_sample(dyn, terms, jm, v, a);
}

Result<JointSample> joint_sample(const InverseDynamics& dyn, const PoseTerms& terms, const JointMotion& jm,
                                 const Vec3& v, const Vec3& a) {
  DynamicsResult d;
  ROBOTENIS_ASSIGN_OR_RETURN(d, dyn.compute(terms, jm, v, a));
  JointSample s;
  s.tau = d.tau_Nm;
  s.rate = jm.alpha_dot_rad_s;
  return s;
}

FeasibilityAccumulator::FeasibilityAccumulator(const DriveParams& drive, const FeasibilityOptions& opt,
                                               SegmentFeasibility* per_segment, int capacity)
    : per_segment_(per_segment),
      capacity_(per_segment != nullptr ? capacity : 0),
      tau_limit_(opt.torque_margin * drive.torque_limit_Nm),
      rate_limit_(opt.check_rate ? drive.velocity_limit_rad_s : HUGE_VAL) {
  for (int s = 0; s < capacity_; ++s) per_segment_[s] = SegmentFeasibility{};
}

SegmentFeasibility* FeasibilityAccumulator::at(int segment) const {
  return segment >= 0 && segment < capacity_ ? &per_segment_[segment] : nullptr;
}

void FeasibilityAccumulator::add(int segment, double t_s, const Vec3& v_m_s, const Vec3& a_m_s2,
                                 const JointSample& js) {
  if (SegmentFeasibility* seg = at(segment)) {
    seg->peak_speed_m_s = std::fmax(seg->peak_speed_m_s, v_m_s.norm());
    seg->peak_accel_m_s2 = std::fmax(seg->peak_accel_m_s2, a_m_s2.norm());
  }
  // The interval between the two previous samples, with the curvature at the later one.
  if (samples_ >= 2) check_interval(0.5 * (prev_t_ + t_s) - (t_s - prev_t_), js);
  prev2_ = prev_;
  prev_ = js;
  prev_segment_ = segment;
  prev_t_ = t_s;
  ++samples_;
}

void FeasibilityAccumulator::check_interval(double t_mid_s, const JointSample& next) {
  d2_.tau = next.tau - 2.0 * prev_.tau + prev2_.tau;
  d2_.rate = next.rate - 2.0 * prev_.rate + prev2_.rate;
  for (int k = 0; k < kNumArms; ++k) {
    check(k, t_mid_s, between(prev2_.tau[k], prev_.tau[k], d2_.tau[k]),
          between(prev2_.rate[k], prev_.rate[k], d2_.rate[k]));
  }
}

void FeasibilityAccumulator::finish() {
  if (samples_ < 2) return;
  // The last interval, between the last two samples.
  const double t_mid = prev_t_;
  for (int k = 0; k < kNumArms; ++k) {
    check(k, t_mid, between(prev2_.tau[k], prev_.tau[k], d2_.tau[k]),
          between(prev2_.rate[k], prev_.rate[k], d2_.rate[k]));
  }
}

void FeasibilityAccumulator::check(int k, double t_mid_s, double tau, double rate) {
  const auto i = static_cast<std::size_t>(k);
  const bool over_tau = tau > tau_limit_;
  const bool over_rate = rate > rate_limit_;
  if (SegmentFeasibility* seg = at(prev_segment_)) {
    seg->peak_torque_Nm[i] = std::fmax(seg->peak_torque_Nm[i], tau);
    seg->peak_rate_rad_s[i] = std::fmax(seg->peak_rate_rad_s[i], rate);
    if (over_tau || over_rate) seg->feasible = false;
  }
  if ((over_tau || over_rate) && first_.segment == 0) {
    first_ = FeasibilityViolation{
        prev_segment_ + 1, k + 1, t_mid_s, over_tau ? tau : rate, over_tau ? tau_limit_ : rate_limit_, over_tau};
  }
}

}  // namespace robotenis::detail

namespace robotenis {
namespace {

/// The sample of `path` at t (on piece `hint`, of `segment`) into `acc`; an
/// error (no inverse kinematics, a singular pose) names the 1-based segment.
Result<void> add_sample(detail::FeasibilityAccumulator& acc, const MotionPath& path, double t_s, int hint, int segment,
                        const DeltaKinematics& kin, const InverseDynamics& dyn) {
  const CartesianSample c = path.eval(t_s, hint);
  const Result<detail::JointSample> js = detail::joint_sample(kin, dyn, c.p_m, c.v_m_s, c.a_m_s2);
  if (!js.ok()) {
    Error e = js.error();
    e.index = segment + 1;
    return e;
  }
  acc.add(segment, t_s, c.v_m_s, c.a_m_s2, *js);
  return {};
}

}  // namespace

Result<void> check_feasibility_options(const FeasibilityOptions& opt) {
  if (!(opt.sample_period_s > 0.0) || !(opt.torque_margin > 0.0) || !(opt.torque_margin <= 1.0)) {
    return make_error(Status::kInvalidArgument, "feasibility: sample period > 0 and a torque margin in (0, 1] needed");
  }
  return {};
}

Result<FeasibilityViolation> check_feasibility(const MotionPath& path, const DeltaKinematics& kin,
                                               const InverseDynamics& dyn, const FeasibilityOptions& opt,
                                               SegmentFeasibility* per_segment, int capacity) {
  ROBOTENIS_TRY(check_feasibility_options(opt));
  detail::FeasibilityAccumulator acc(kin.params().drive, opt, per_segment, capacity);
  const double T = path.duration_s();
  const int n = static_cast<int>(std::ceil(T / opt.sample_period_s));
  const double h = n > 0 ? T / n : 0.0;
  int hint = 0;
  for (int i = 0; i <= n; ++i) {
    const double t = i * h;
    hint = path.piece_at(t, hint);
    const int segment = path.segment_of_piece(hint);
    ROBOTENIS_TRY(add_sample(acc, path, t, hint, segment, kin, dyn));
  }
  acc.finish();
  for (int s = 0; s < path.segment_count() && s < capacity && per_segment != nullptr; ++s) {
    per_segment[s].duration_s = path.segment_start_s(s + 1) - path.segment_start_s(s);
  }
  return acc.first();
}

Result<FeasibilityViolation> check_piece_feasibility(const MotionPath& path, int piece, const DeltaKinematics& kin,
                                                     const InverseDynamics& dyn, const FeasibilityOptions& opt,
                                                     int intervals) {
  if (piece < 0 || piece >= path.piece_count() || intervals < 2) {
    return make_error(Status::kInvalidArgument, "feasibility: no piece %d, or fewer than 2 intervals", piece + 1);
  }
  detail::FeasibilityAccumulator acc(kin.params().drive, opt, nullptr, 0);
  const double t0 = path.piece_start_s(piece);
  const double h = (path.piece_start_s(piece + 1) - t0) / intervals;
  const int segment = path.segment_of_piece(piece);
  for (int i = 0; i <= intervals; ++i) {
    const double t = t0 + i * h;
    ROBOTENIS_TRY(add_sample(acc, path, t, piece, segment, kin, dyn));
  }
  acc.finish();
  return acc.first();
}

}  // namespace robotenis
