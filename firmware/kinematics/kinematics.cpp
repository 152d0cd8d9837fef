#include "kinematics/kinematics.hpp"

#include <cmath>

#include <Eigen/Eigenvalues>
#include <Eigen/LU>

namespace robotenis {
namespace {

bool all_finite(const Vec3& v) { return std::isfinite(v.x()) && std::isfinite(v.y()) && std::isfinite(v.z()); }

std::size_t idx(int i) { return static_cast<std::size_t>(i); }

}  // namespace

DeltaKinematics::DeltaKinematics(const RobotParams& params) : params_(params) {
  for (int i = 0; i < kNumArms; ++i) {
    cos_theta_[idx(i)] = std::cos(params.geometry.arm_azimuth_rad[idx(i)]);
    sin_theta_[idx(i)] = std::sin(params.geometry.arm_azimuth_rad[idx(i)]);
  }
}

Vec3 DeltaKinematics::elbow(int arm, double alpha_rad) const {
  const Geometry& g = params_.geometry;
  const double radial = g.base_radius_m + g.arm_length_m * std::cos(alpha_rad);
  return Vec3(radial * cos_theta_[idx(arm)], radial * sin_theta_[idx(arm)], g.arm_length_m * std::sin(alpha_rad));
}

Vec3 DeltaKinematics::platform_joint(int arm, const Vec3& p_m) const {
  const double r = params_.geometry.platform_radius_m;
  return Vec3(p_m.x() + r * cos_theta_[idx(arm)], p_m.y() + r * sin_theta_[idx(arm)], p_m.z());
}

Result<Vec3> DeltaKinematics::inverse(const Vec3& p_m) const {
  if (!all_finite(p_m)) return Error{Status::kInvalidArgument, 0, "platform position is not finite"};
  const Geometry& g = params_.geometry;
  const double la = g.arm_length_m;
  Vec3 alpha;
  for (int i = 0; i < kNumArms; ++i) {
    const Vec3 c = platform_joint(i, p_m);
    // C_i in the arm's vertical plane: radial distance beyond the motor axis,
    // offset normal to the plane, and depth.
    const double a = c.x() * cos_theta_[idx(i)] + c.y() * sin_theta_[idx(i)] - g.base_radius_m;
    const double n = -c.x() * sin_theta_[idx(i)] + c.y() * cos_theta_[idx(i)];
    const double z = c.z();
    // |C - B|^2 = L_b^2  <=>  a cos(alpha) + z sin(alpha) = k
    const double k = (a * a + z * z + la * la + n * n - g.forearm_length_m * g.forearm_length_m) / (2.0 * la);
    const double rho = std::hypot(a, z);
    if (rho <= 0.0 || std::fabs(k) > rho) {
      return Error{Status::kUnreachable, static_cast<std::int16_t>(i + 1), "forearm cannot reach the point",
                   std::fabs(k), rho};
    }
    const double phi = std::atan2(z, a);
    const double delta = std::acos(k / rho);
    const double s1 = phi + delta;
    const double s2 = phi - delta;
    // Elbow-out: the elbow farther from the z axis, i.e. the larger cos(alpha).
    const double c1 = std::cos(s1);
    const double c2 = std::cos(s2);
    const bool first = c1 >= c2;
    const double sol = first ? s1 : s2;
    alpha[i] = std::atan2(std::sin(sol), first ? c1 : c2);  // wrap to (-pi, pi]
  }
  return alpha;
}

Result<Vec3> DeltaKinematics::inverse_checked(const Vec3& p_m) const {
  if (!all_finite(p_m)) return Error{Status::kInvalidArgument, 0, "platform position is not finite"};
  const Error w = check_workspace(p_m);
  if (w.code != Status::kOk) return w;
  const Result<Vec3> alpha = inverse(p_m);
  if (!alpha.ok()) return alpha;
  const Error j = check_joint_limits(*alpha);
  if (j.code != Status::kOk) return j;
  const Error c = check_conditioning(pose_terms(p_m, *alpha));
  if (c.code != Status::kOk) return c;
  return alpha;
}

Result<Vec3> DeltaKinematics::forward(const Vec3& alpha_rad) const {
  if (!all_finite(alpha_rad)) return Error{Status::kInvalidArgument, 0, "arm angle is not finite"};
  const double r = params_.geometry.platform_radius_m;
  const double lb = params_.geometry.forearm_length_m;
  // Sphere i: centre P_i = B_i - r (cos th_i, sin th_i, 0), radius L_b.
  std::array<Vec3, kNumArms> c;
  for (int i = 0; i < kNumArms; ++i) {
    c[idx(i)] = elbow(i, alpha_rad[i]) - Vec3(r * cos_theta_[idx(i)], r * sin_theta_[idx(i)], 0.0);
  }
  // q = p - P_1 = u a + v b + t n, with 2 q.a = |a|^2 and 2 q.b = |b|^2.
  const Vec3 a = c[1] - c[0];
  const Vec3 b = c[2] - c[0];
  const Vec3 n = a.cross(b);
  const double nn = n.norm();
  const double scale = a.norm() * b.norm();
  if (!(nn > 1e-9 * scale) || scale <= 0.0) {
    return Error{Status::kNearSingular, 0, "forearm sphere centres are collinear", nn, 0.0};
  }
  const double aa = a.dot(a), ab = a.dot(b), bb = b.dot(b);
  const double det = aa * bb - ab * ab;
  const double u = (0.5 * aa * bb - 0.5 * bb * ab) / det;
  const double v = (0.5 * bb * aa - 0.5 * aa * ab) / det;
  const Vec3 w = u * a + v * b;
  const double h2 = lb * lb - w.squaredNorm();
  if (h2 < 0.0) {
    return Error{Status::kUnreachable, 0, "forearms cannot meet at a platform position", w.norm(), lb};
  }
  Vec3 nhat = n / nn;
  if (nhat.z() < 0.0) nhat = -nhat;  // the solution below the base (larger z)
  return Vec3(c[0] + w + std::sqrt(h2) * nhat);
}

PoseTerms DeltaKinematics::pose_terms(const Vec3& p_m, const Vec3& alpha_rad) const {
  const double la = params_.geometry.arm_length_m;
  PoseTerms t;
  for (int i = 0; i < kNumArms; ++i) {
    const double ca = std::cos(alpha_rad[i]);
    const double sa = std::sin(alpha_rad[i]);
    const double ct = cos_theta_[idx(i)];
    const double st = sin_theta_[idx(i)];
    t.d[idx(i)] = platform_joint(i, p_m) - elbow(i, alpha_rad[i]);
    t.e[idx(i)] = Vec3(-la * sa * ct, -la * sa * st, la * ca);
    t.de_da[idx(i)] = Vec3(-la * ca * ct, -la * ca * st, -la * sa);
    t.d_dot_e[idx(i)] = t.d[idx(i)].dot(t.e[idx(i)]);
  }
  return t;
}

Vec3 DeltaKinematics::joint_velocity(const PoseTerms& t, const Vec3& p_dot_m_s) const {
  Vec3 out;
  for (int i = 0; i < kNumArms; ++i) out[i] = t.d[idx(i)].dot(p_dot_m_s) / t.d_dot_e[idx(i)];
  return out;
}

Vec3 DeltaKinematics::joint_acceleration(const PoseTerms& t, const Vec3& p_dot_m_s, const Vec3& alpha_dot_rad_s,
                                         const Vec3& p_ddot_m_s2) const {
  Vec3 out;
  for (int i = 0; i < kNumArms; ++i) {
    const Vec3 d_dot = p_dot_m_s - t.e[idx(i)] * alpha_dot_rad_s[i];
    out[i] = (t.d[idx(i)].dot(p_ddot_m_s2) + d_dot.squaredNorm() -
              t.d[idx(i)].dot(t.de_da[idx(i)]) * alpha_dot_rad_s[i] * alpha_dot_rad_s[i]) /
             t.d_dot_e[idx(i)];
  }
  return out;
}

Vec3 DeltaKinematics::cartesian_velocity(const PoseTerms& t, const Vec3& alpha_dot_rad_s) const {
  Mat3 a;
  Vec3 rhs;
  for (int i = 0; i < kNumArms; ++i) {
    a.row(i) = t.d[idx(i)].transpose();
    rhs[i] = t.d_dot_e[idx(i)] * alpha_dot_rad_s[i];
  }
  return a.inverse() * rhs;
}

// One body for both forms: the tick's (no pose terms wanted) builds its terms in place, with no
// default-constructed PoseTerms to fill and copy (which cost the Cortex-M7's tick ~200 instructions a call).
Result<JointMotion> DeltaKinematics::inverse_motion_impl(const Vec3& p_m, const Vec3& p_dot_m_s,
                                                         const Vec3& p_ddot_m_s2, PoseTerms* out) const {
  if (!all_finite(p_dot_m_s) || !all_finite(p_ddot_m_s2)) {
    return Error{Status::kInvalidArgument, 0, "platform velocity or acceleration is not finite"};
  }
  const Result<Vec3> alpha = inverse(p_m);
  if (!alpha.ok()) return alpha.error();
  const PoseTerms t = pose_terms(p_m, *alpha);
  JointMotion m;
  m.alpha_rad = *alpha;
  m.alpha_dot_rad_s = joint_velocity(t, p_dot_m_s);
  m.alpha_ddot_rad_s2 = joint_acceleration(t, p_dot_m_s, m.alpha_dot_rad_s, p_ddot_m_s2);
  if (out != nullptr) *out = t;
  return m;
}

Result<JointMotion> DeltaKinematics::inverse_motion(const Vec3& p_m, const Vec3& p_dot_m_s,
                                                    const Vec3& p_ddot_m_s2) const {
  return inverse_motion_impl(p_m, p_dot_m_s, p_ddot_m_s2, nullptr);
}

Result<JointMotion> DeltaKinematics::inverse_motion(const Vec3& p_m, const Vec3& p_dot_m_s, const Vec3& p_ddot_m_s2,
                                                    PoseTerms& t) const {
  return inverse_motion_impl(p_m, p_dot_m_s, p_ddot_m_s2, &t);
}

Conditioning DeltaKinematics::conditioning(const PoseTerms& t) const {
  Conditioning c;
  Mat3 a;
  Mat3 dmat = Mat3::Zero();
  for (int i = 0; i < kNumArms; ++i) {
    a.row(i) = t.d[idx(i)].transpose();
    dmat(i, i) = t.d_dot_e[idx(i)];
    const double denom = t.d[idx(i)].norm() * t.e[idx(i)].norm();
    c.arm_sine[idx(i)] = denom > 0.0 ? std::fabs(t.d_dot_e[idx(i)]) / denom : 0.0;
  }
  // J = A^-1 D maps alpha_dot to p_dot. Its singular values come from J^T J.
  const double det_a = a.determinant();
  if (!(std::fabs(det_a) > 0.0)) {
    c.inverse_condition = 0.0;
    return c;
  }
  const Mat3 j = a.inverse() * dmat;
  Eigen::SelfAdjointEigenSolver<Mat3> es;
  es.computeDirect(j.transpose() * j, Eigen::EigenvaluesOnly);
  const Vec3 ev = es.eigenvalues();  // ascending
  c.inverse_condition = ev[2] > 0.0 && ev[0] > 0.0 ? std::sqrt(ev[0] / ev[2]) : 0.0;
  return c;
}

Result<void> DeltaKinematics::check_workspace(const Vec3& p_m) const {
  static constexpr const char* kBelow[3] = {"x below the workspace minimum", "y below the workspace minimum",
                                            "z below the workspace minimum"};
  static constexpr const char* kAbove[3] = {"x above the workspace maximum", "y above the workspace maximum",
                                            "z above the workspace maximum"};
  const Limits& l = params_.limits;
  for (int k = 0; k < 3; ++k) {
    if (p_m[k] < l.workspace_min_m[idx(k)]) {
      return Error{Status::kOutsideWorkspace, 0, kBelow[k], p_m[k], l.workspace_min_m[idx(k)]};
    }
    if (p_m[k] > l.workspace_max_m[idx(k)]) {
      return Error{Status::kOutsideWorkspace, 0, kAbove[k], p_m[k], l.workspace_max_m[idx(k)]};
    }
  }
  return Error{};
}

Result<void> DeltaKinematics::check_joint_limits(const Vec3& alpha_rad) const {
  const Limits& l = params_.limits;
  for (int i = 0; i < kNumArms; ++i) {
    if (alpha_rad[i] < l.joint_min_rad) {
      return Error{Status::kJointLimit, static_cast<std::int16_t>(i + 1), "alpha below the joint minimum [rad]",
                   alpha_rad[i], l.joint_min_rad};
    }
    if (alpha_rad[i] > l.joint_max_rad) {
      return Error{Status::kJointLimit, static_cast<std::int16_t>(i + 1), "alpha above the joint maximum [rad]",
                   alpha_rad[i], l.joint_max_rad};
    }
  }
  return Error{};
}

double DeltaKinematics::inverse_condition_bound(const PoseTerms& t) const {
  // J = A^-1 D: column j of A^-1 is c_j / det(A), c_j the cross product of the
  // other two rows (in cyclic order). So det(M) = prod (d_j.e_j)^2 / det(A)^2 and
  // tr(M) = |J|_F^2 = sum (d_j.e_j)^2 |c_j|^2 / det(A)^2, and
  // 4 det(M) / tr(M)^3 = 4 prod (d_j.e_j)^2 det(A)^4 / (sum (d_j.e_j)^2 |c_j|^2)^3.
  double prod = 1.0;
  double sum = 0.0;
  for (int j = 0; j < kNumArms; ++j) {
    const Vec3 c = t.d[idx((j + 1) % kNumArms)].cross(t.d[idx((j + 2) % kNumArms)]);
    const double dde2 = t.d_dot_e[idx(j)] * t.d_dot_e[idx(j)];
    prod *= dde2;
    sum += dde2 * c.squaredNorm();
  }
  const double det = t.d[0].dot(t.d[1].cross(t.d[2]));
  const double det2 = det * det;
  constexpr double kFour = 4.0;
  const double ratio = sum > 0.0 ? kFour * prod * det2 * det2 / (sum * sum * sum) : 0.0;
  return ratio > 0.0 ? std::sqrt(ratio) : 0.0;
}

Result<void> DeltaKinematics::check_conditioning(const PoseTerms& t) const {
  // The arm-forearm sines as conditioning() computes them, and then the
  // eigenvalues only when the cheap bound cannot show the pose well
  // conditioned (with a margin far above the rounding of either figure): the
  // verdict is the one of conditioning()'s figures.
  constexpr double kBoundMargin = 1.0 + 1e-6;
  for (int i = 0; i < kNumArms; ++i) {
    const double denom = t.d[idx(i)].norm() * t.e[idx(i)].norm();
    const double arm_sine = denom > 0.0 ? std::fabs(t.d_dot_e[idx(i)]) / denom : 0.0;
    if (arm_sine < kMinArmSine) {
      return Error{Status::kNearSingular, static_cast<std::int16_t>(i + 1),
                   "arm and forearm nearly aligned (stretched or folded)", arm_sine, kMinArmSine};
    }
  }
  if (inverse_condition_bound(t) >= kMinInverseCondition * kBoundMargin) return Error{};
  const Conditioning c = conditioning(t);
  if (c.inverse_condition < kMinInverseCondition) {
    return Error{Status::kNearSingular, 0, "Jacobian inverse condition number below the minimum", c.inverse_condition,
                 kMinInverseCondition};
  }
  return Error{};
}

}  // namespace robotenis
