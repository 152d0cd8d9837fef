#include "control/loop_stability.hpp"

#include <cmath>
#include <limits>

#include <Eigen/Eigenvalues>

#include "dynamics/inverse_dynamics.hpp"
#include "kinematics/kinematics.hpp"

namespace robotenis {
namespace {

// Inertias sampled (log-spaced, ends included) over a range: the boundary in
// Kp and Kd moves smoothly with the inertia (tests/test_loop_stability.cpp),
// so that 33 samples see any unstable sub-range wider than ~3 %.
constexpr int kInertiaSamples = 33;
// The gain margin is checked at the loop gain 1, at the margin and halfway.
constexpr int kGainSamples = 3;
// Bisection of a bound: 40 halvings of the bracket, far below any tolerance.
constexpr int kBisections = 40;

RobotParams without_gravity(const RobotParams& params) {
  RobotParams p = params;
  p.inertia.gravity_mps2 = 0.0;
  return p;
}

// Mass matrix from prepared kinematics and (gravity-free) dynamics.
Result<Mat3> mass_matrix(const DeltaKinematics& kin, const InverseDynamics& dyn, const Vec3& p_m) {
  const Result<Vec3> alpha = kin.inverse(p_m);
  if (!alpha.ok()) return alpha.error();
  const PoseTerms t = kin.pose_terms(p_m, *alpha);
  Mat3 m;
  for (int j = 0; j < kNumArms; ++j) {
    JointMotion jm;
    jm.alpha_rad = *alpha;
    jm.alpha_ddot_rad_s2 = Vec3::Unit(j);
    // At rest the loop constraint d_i . p'' = (d_i . e_i) alpha''_i has the
    // form of the velocity relation.
    const Vec3 p_ddot = kin.cartesian_velocity(t, jm.alpha_ddot_rad_s2);
    const Result<DynamicsResult> r = dyn.compute(t, jm, Vec3::Zero(), p_ddot);
    if (!r.ok()) return r.error();
    m.col(j) = r->tau_Nm;
  }
  return m;
}

// c[0] z^n + ... + c[n] divided by (z - 1), which must be one of its roots.
template <std::size_t N>
void deflate_unit_root(std::array<double, N>& c, int degree) {
  double carry = 0.0;
  for (int i = 0; i < degree; ++i) {
    carry = c[static_cast<std::size_t>(i)] + carry;
    c[static_cast<std::size_t>(i)] = carry;
  }
  c[static_cast<std::size_t>(degree)] = 0.0;
}

template <std::size_t N>
bool schur_stable_n(const std::array<double, N>& c_in, int degree) {
  std::array<double, N> c = c_in;
  for (int n = degree; n > 0; --n) {
    const auto un = static_cast<std::size_t>(n);
    const double k = c[un] / c[0];
    if (!std::isfinite(k) || !(std::fabs(k) < 1.0)) return false;
    std::array<double, N> next{};
    for (std::size_t i = 0; i < un; ++i) next[i] = c[i] - k * c[un - i];
    c = next;
  }
  return true;
}

// The two-mass loop: 4 states of the axis and the input (the ZOH exponential), 6 with the
// command in force and the previous angle (the closed loop).
constexpr int kAxisStates = 4;
constexpr int kLoopStates = 6;
using Mat5 = Eigen::Matrix<double, kAxisStates + 1, kAxisStates + 1>;
using Mat6 = Eigen::Matrix<double, kLoopStates, kLoopStates>;
using TwoMassPolynomial = std::array<double, kLoopStates + 1>;
// exp() by scaling and squaring: the matrix scaled below 1/2 in norm, then a Taylor series of
// degree 16 (truncation below 1e-20 there).
constexpr double kExpScaledNorm = 0.5;
constexpr int kExpTaylorDegree = 16;
constexpr int kExpMaxSquarings = 60;
constexpr double kMinArmShareOfRotor = 0.01;

Mat5 expm(const Mat5& m) {
  const double norm = m.cwiseAbs().rowwise().sum().maxCoeff();
  int squarings = 0;
  double scale = 1.0;
  while (norm * scale > kExpScaledNorm && squarings < kExpMaxSquarings) {
    scale *= 0.5;
    ++squarings;
  }
  const Mat5 a = m * scale;
  Mat5 term = Mat5::Identity();
  Mat5 sum = Mat5::Identity();
  for (int k = 1; k <= kExpTaylorDegree; ++k) {
    term = (term * a) / static_cast<double>(k);
    sum += term;
  }
  for (int i = 0; i < squarings; ++i) sum = (sum * sum).eval();
  return sum;
}

// det(z I - f), leading coefficient first (Faddeev-LeVerrier).
TwoMassPolynomial characteristic_polynomial(const Mat6& f) {
  TwoMassPolynomial c{};
  c[0] = 1.0;
  Mat6 m = Mat6::Zero();
  for (std::size_t k = 1; k < c.size(); ++k) {
    m = (f * m).eval() + c[k - 1] * Mat6::Identity();
    c[k] = -(f * m).trace() / static_cast<double>(k);
  }
  return c;
}

}  // namespace

Result<Mat3> joint_mass_matrix(const RobotParams& params, const Vec3& p_m) {
  const RobotParams p = without_gravity(params);
  return mass_matrix(DeltaKinematics(p), InverseDynamics(p, DynamicsModel::kFull), p_m);
}

Result<JointInertiaRange> joint_inertia_range(const RobotParams& params) {
  const RobotParams p = without_gravity(params);
  const DeltaKinematics kin(p);
  const InverseDynamics dyn(p, DynamicsModel::kFull);
  const Limits& l = params.limits;
  JointInertiaRange range{std::numeric_limits<double>::infinity(), 0.0};
  constexpr int n = kInertiaGridPoints;
  for (int ix = 0; ix < n; ++ix) {
    for (int iy = 0; iy < n; ++iy) {
      for (int iz = 0; iz < n; ++iz) {
        const std::array<int, 3> i{ix, iy, iz};
        Vec3 pt;
        for (std::size_t k = 0; k < 3; ++k) {
          const double s = static_cast<double>(i[k]) / (n - 1);
          pt[static_cast<Eigen::Index>(k)] = l.workspace_min_m[k] + s * (l.workspace_max_m[k] - l.workspace_min_m[k]);
        }
        const Result<Mat3> m = mass_matrix(kin, dyn, pt);
        if (!m.ok()) continue;
        Eigen::SelfAdjointEigenSolver<Mat3> eig;
        eig.computeDirect(0.5 * (*m + m->transpose()), Eigen::EigenvaluesOnly);
        range.min_kgm2 = std::fmin(range.min_kgm2, eig.eigenvalues().minCoeff());
        range.max_kgm2 = std::fmax(range.max_kgm2, eig.eigenvalues().maxCoeff());
      }
    }
  }
  if (!(range.min_kgm2 > 0.0) || !(range.max_kgm2 >= range.min_kgm2)) {
    return Error{Status::kUnreachable, 0, "no point of the workspace box has a positive joint inertia", 0.0, 0.0};
  }
  return range;
}

bool schur_stable(const LoopPolynomial& c, int degree) { return schur_stable_n(c, degree); }

LoopPolynomial loop_polynomial(double inertia_kgm2, double kp_per_s, double kd, double velocity_gain_Nms_per_rad,
                               double period_s, double loop_gain) {
  const double t = period_s;
  const double tau_m = inertia_kgm2 / velocity_gain_Nms_per_rad;
  const double a = std::exp(-t / tau_m);
  const double b1 = tau_m * (1.0 - a);
  const double b2 = t - b1;
  const double c0 = b1 * (1.0 - a) - a * b2;
  // z^2 (z - 1)(z - a) = z^4 - (1 + a) z^3 + a z^2
  // g (p1 z + p0)(b2 z + c0) = g (p1 b2 z^2 + (p1 c0 + p0 b2) z + p0 c0)
  const double p1 = loop_gain * (kp_per_s + kd / t);
  const double p0 = loop_gain * (-kd / t);
  return {1.0, -(1.0 + a), a + p1 * b2, p1 * c0 + p0 * b2, p0 * c0};
}

bool loop_stable(double inertia_kgm2, double kp_per_s, double kd, double velocity_gain_Nms_per_rad, double period_s,
                 double gain) {
  LoopPolynomial c = loop_polynomial(inertia_kgm2, kp_per_s, kd, velocity_gain_Nms_per_rad, period_s, gain);
  if (kp_per_s == 0.0) {
    // No position feedback: the position integrates (a root at z = 1, which
    // is the law's choice, not an instability); the rest must be stable.
    deflate_unit_root(c, kLoopDegree);
    return schur_stable(c, kLoopDegree - 1);
  }
  return schur_stable(c, kLoopDegree);
}

bool two_mass_loop_stable(const GearAxis& gear, double inertia_kgm2, double kp_per_s, double kd,
                          double velocity_gain_Nms_per_rad, double period_s, double gain) {
  const double t = period_s;
  const double jr = gear.rotor_inertia_kgm2;
  const double ja = std::fmax(inertia_kgm2 - jr, kMinArmShareOfRotor * jr);
  const double k = gear.stiffness_Nm_per_rad;
  const double c = gear.damping_Nms_per_rad;
  const double kv = velocity_gain_Nms_per_rad;
  // The axis in the states (theta_r, T w_r, alpha, T w_a), the rates as angle steps per tick (a
  // balanced matrix), and the velocity reference u held over the tick: [A T, B T; 0 0].
  Mat5 m = Mat5::Zero();
  m(0, 1) = 1.0;
  m(1, 0) = -k * t * t / jr;
  m(1, 1) = -(kv + c) * t / jr;
  m(1, 2) = k * t * t / jr;
  m(1, 3) = c * t / jr;
  m(1, 4) = kv * t * t / jr;
  m(2, 3) = 1.0;
  m(3, 0) = k * t * t / ja;
  m(3, 1) = c * t / ja;
  m(3, 2) = -k * t * t / ja;
  m(3, 3) = -c * t / ja;
  const Mat5 e = expm(m);
  // Closed: the command in force is the one computed a tick before, from the rotor's angle and
  // its step over the last tick.
  Mat6 f = Mat6::Zero();
  f.topLeftCorner<kAxisStates, kAxisStates>() = e.topLeftCorner<kAxisStates, kAxisStates>();
  f.block<kAxisStates, 1>(0, kAxisStates) = e.block<kAxisStates, 1>(0, kAxisStates);
  f(kAxisStates, 0) = -gain * (kp_per_s + kd / t);
  f(kAxisStates, kAxisStates + 1) = gain * kd / t;
  f(kAxisStates + 1, 0) = 1.0;
  TwoMassPolynomial p = characteristic_polynomial(f);
  if (kp_per_s == 0.0) {
    deflate_unit_root(p, kLoopStates);  // the free position, as in loop_stable
    return schur_stable_n(p, kLoopStates - 1);
  }
  return schur_stable_n(p, kLoopStates);
}

bool LoopStability::stable_over(double lo, double hi, double kp, double kd, double gain) const {
  for (int i = 0; i < kInertiaSamples; ++i) {
    const double s = static_cast<double>(i) / (kInertiaSamples - 1);
    const double inertia = lo * std::pow(hi / lo, s);
    if (!loop_stable(inertia, kp, kd, kv_, period_, gain)) return false;
    if (gear_.elastic() && !two_mass_loop_stable(gear_, inertia, kp, kd, kv_, period_, gain)) return false;
  }
  return true;
}

bool LoopStability::accepts(double kp_per_s, double kd) const {
  const double lo = robust_.inertia_low * model_.min_kgm2;
  const double hi = robust_.inertia_high * model_.max_kgm2;
  for (int i = 0; i < kGainSamples; ++i) {
    const double g = 1.0 + (robust_.gain_margin - 1.0) * static_cast<double>(i) / (kGainSamples - 1);
    if (!stable_over(lo, hi, kp_per_s, kd, g)) return false;
  }
  return true;
}

bool LoopStability::nominally_stable(double kp_per_s, double kd) const {
  return stable_over(model_.min_kgm2, model_.max_kgm2, kp_per_s, kd, 1.0);
}

namespace {
// The accepted gains need not start at 0 (damping can make a Kp stable that is
// not stable alone): the first run of accepted values on the grid 0, x0 q^i,
// its edges refined by bisection.
constexpr double kGridStart = 0.01;
constexpr double kGridRatio = 1.25;
constexpr int kGridPoints = 80;  // up to ~6e5

double grid(int i) { return i == 0 ? 0.0 : kGridStart * std::pow(kGridRatio, i - 1); }

template <typename Ok>
double edge(const Ok& ok, double in, double out) {
  for (int i = 0; i < kBisections; ++i) {
    const double mid = 0.5 * (in + out);
    (ok(mid) ? in : out) = mid;
  }
  return in;
}

template <typename Ok>
GainInterval accepted(const Ok& ok) {
  GainInterval r;
  int first = -1;
  for (int i = 0; i <= kGridPoints && first < 0; ++i) first = ok(grid(i)) ? i : -1;
  if (first < 0) return r;
  int last = first;
  while (last < kGridPoints && ok(grid(last + 1))) ++last;
  r.empty = false;
  r.lo = first == 0 ? 0.0 : edge(ok, grid(first), grid(first - 1));
  r.hi = last == kGridPoints ? grid(last) : edge(ok, grid(last), grid(last + 1));
  return r;
}
}  // namespace

GainInterval LoopStability::kp_range(double kd) const {
  return accepted([&](double kp) { return accepts(kp, kd); });
}

GainInterval LoopStability::kd_range(double kp_per_s) const {
  return accepted([&](double kd) { return accepts(kp_per_s, kd); });
}

double LoopStability::max_kp_per_s(double kd) const { return kp_range(kd).hi; }

double LoopStability::max_kd(double kp_per_s) const { return kd_range(kp_per_s).hi; }

Result<void> LoopStability::check(const ControlGains& gains) const {
  if (accepts(gains.kp_per_s, gains.kd)) return {};
  const double lo = robust_.inertia_low * model_.min_kgm2;
  const double hi = robust_.inertia_high * model_.max_kgm2;
  const GainInterval kd = kd_range(gains.kp_per_s);
  Error e;
  if (kd.empty) {
    // No Kd makes this Kp stable: Kp is the gain to change. Its bound with
    // the Kd given, or with the default Kd if that one is no good either.
    GainInterval kp = kp_range(gains.kd);
    if (kp.empty) kp = kp_range(kDefaultKd);
    e = Error{Status::kInvalidArgument, 0, "Kp above its bound for a stable loop [1/s]", gains.kp_per_s, kp.hi};
    return with_context(
        e, "with Kd = %g the loop must stay stable for joint inertia %.3f..%.3f kg m^2 and loop gain x%.2f", gains.kd,
        lo, hi, robust_.gain_margin);
  }
  if (gains.kd > kd.hi) {
    e = Error{Status::kInvalidArgument, 0, "Kd above its bound for a stable loop", gains.kd, kd.hi};
  } else {
    e = Error{Status::kInvalidArgument, 0, "Kd below its bound for a stable loop", gains.kd, kd.lo};
  }
  if (gear_.elastic()) {
    return with_context(
        e, "with Kp = %g /s, through the gear (k %g N m/rad, rotor %g kg m^2), J %.3f..%.3f kg m^2, gain x%.2f",
        gains.kp_per_s, gear_.stiffness_Nm_per_rad, gear_.rotor_inertia_kgm2, lo, hi, robust_.gain_margin);
  }
  return with_context(
      e, "with Kp = %g /s the loop must stay stable for joint inertia %.3f..%.3f kg m^2 and loop gain x%.2f",
      gains.kp_per_s, lo, hi, robust_.gain_margin);
}

Result<LoopStability> make_loop_stability(const RobotParams& params, const LoopRobustness& robustness) {
  if (!(robustness.inertia_low > 0.0 && robustness.inertia_low <= 1.0) ||
      !(robustness.inertia_high >= 1.0 && std::isfinite(robustness.inertia_high))) {
    return Error{Status::kInvalidArgument, 0, "loop robustness: inertia factors must be 0 < low <= 1 <= high",
                 robustness.inertia_low, robustness.inertia_high};
  }
  if (!(robustness.gain_margin >= 1.0 && std::isfinite(robustness.gain_margin))) {
    return Error{Status::kInvalidArgument, 0, "loop robustness: gain margin must be >= 1", robustness.gain_margin, 1.0};
  }
  ROBOTENIS_ASSIGN_OR_RETURN(const JointInertiaRange range, joint_inertia_range(params));
  const GearAxis gear{params.drive.rotor_inertia_kgm2, params.drive.gear_stiffness_Nm_per_rad,
                      params.drive.gear_damping_Nms_per_rad};  // rigid (elastic() false) unless both are given
  return LoopStability(range, robustness, params.drive.velocity_gain_Nms_per_rad, params.control_period_s, gear);
}

}  // namespace robotenis
