#include "dynamics/inverse_dynamics.hpp"

#include <cmath>
#include <cstring>

#include <Eigen/LU>

namespace robotenis {
namespace {
std::size_t idx(int i) { return static_cast<std::size_t>(i); }

// Kinetic energy of a uniform rod from B to C: m_b (k_BB v_B^2 + 2 k_BC v_B.v_C + k_CC v_C^2) / 2.
constexpr double kRodEndCoefficient = 1.0 / 3.0;    // k_BB = k_CC of a uniform rod
constexpr double kRodCrossCoefficient = 1.0 / 6.0;  // k_BC of a uniform rod
// The lumped model: half the rod's mass at each end, no cross term.
constexpr double kLumpedEndCoefficient = 0.5;
// The share of a forearm's weight that bears on the platform (its centre of mass is mid-rod).
constexpr double kForearmWeightAtPlatform = 0.5;
}  // namespace

const char* to_string(DynamicsModel m) {
  switch (m) {
    case DynamicsModel::kFull: return "full";
    case DynamicsModel::kLumped: return "lumped";
    case DynamicsModel::kMassless: return "massless";
  }
  return "unknown";
}

Status parse_dynamics_model(const char* text, DynamicsModel& out) {
  if (text == nullptr) return Status::kInvalidArgument;
  if (std::strcmp(text, "full") == 0) {
    out = DynamicsModel::kFull;
    return Status::kOk;
  }
  if (std::strcmp(text, "lumped") == 0) {
    out = DynamicsModel::kLumped;
    return Status::kOk;
  }
  if (std::strcmp(text, "massless") == 0) {
    out = DynamicsModel::kMassless;
    return Status::kOk;
  }
  return Status::kInvalidArgument;
}

InverseDynamics::InverseDynamics(const RobotParams& params, DynamicsModel model) : params_(params), model_(model) {
  switch (model) {
    case DynamicsModel::kFull:
      mb_ = params.inertia.forearm_mass_kg;
      k_bb_ = kRodEndCoefficient;
      k_bc_ = kRodCrossCoefficient;
      k_cc_ = kRodEndCoefficient;
      break;
    case DynamicsModel::kLumped:
      mb_ = params.inertia.forearm_mass_kg;
      k_bb_ = kLumpedEndCoefficient;
      k_bc_ = 0.0;
      k_cc_ = kLumpedEndCoefficient;
      break;
    case DynamicsModel::kMassless: mb_ = 0.0; break;
  }
}

Result<DynamicsResult> InverseDynamics::compute(const PoseTerms& t, const JointMotion& joint, const Vec3& p_dot_m_s,
                                                const Vec3& p_ddot_m_s2) const {
  const Inertia& in = params_.inertia;
  const double g = in.gravity_mps2;
  const double la = params_.geometry.arm_length_m;
  const double mb_gravity = model_ == DynamicsModel::kMassless ? 0.0 : in.forearm_mass_kg;

  // x, y, z equations: d/dt dL/dp_dot - dL/dp = sum_i lambda_i df_i/dp = sum_i 2 lambda_i d_i.
  //   dT/dp_dot = m_c p_dot + sum_i m_b (k_BC v_Bi + k_CC p_dot),  v_Bi = e_i alpha_dot_i
  //   dL/dp     = (0, 0, (m_c + 3/2 m_b) g)
  Vec3 lhs_p = (in.platform_mass_kg + kNumArms * mb_ * k_cc_) * p_ddot_m_s2;
  lhs_p.z() -= (in.platform_mass_kg + kNumArms * kForearmWeightAtPlatform * mb_gravity) * g;
  Mat3 dcols;
  for (int i = 0; i < kNumArms; ++i) {
    const double ad = joint.alpha_dot_rad_s[i];
    const Vec3 a_b = t.e[idx(i)] * joint.alpha_ddot_rad_s2[i] + t.de_da[idx(i)] * (ad * ad);  // elbow acceleration
    lhs_p += mb_ * k_bc_ * a_b;
    dcols.col(i) = 2.0 * t.d[idx(i)];
  }
  const double det = dcols.determinant();
  const double scale = dcols.col(0).norm() * dcols.col(1).norm() * dcols.col(2).norm();
  if (!(std::fabs(det) > 1e-9 * scale)) {
    return Error{Status::kNearSingular, 0, "forearms are coplanar: the multipliers are undefined", std::fabs(det), 0.0};
  }
  DynamicsResult r;
  r.lambda = dcols.inverse() * lhs_p;

  // alpha equations: tau_i = d/dt dL/dalpha_dot_i - dL/dalpha_i - lambda_i df_i/dalpha_i,
  //   dT/dalpha_dot_i = I_t alpha_dot_i + m_b (k_BB L_a^2 alpha_dot_i + k_BC e_i.p_dot)
  //   dT/dalpha_i     = m_b k_BC (de_i/dalpha_i . p_dot) alpha_dot_i  (cancels in the time derivative)
  //   dV/dalpha_i     = -1/2 (m_a + m_b) g L_a cos(alpha_i),  df_i/dalpha_i = -2 d_i.e_i
  const double inertia_arm = in.arm_motor_inertia_kgm2 + mb_ * k_bb_ * la * la;
  for (int i = 0; i < kNumArms; ++i) {
    const double ca = std::cos(joint.alpha_rad[i]);
    r.tau_Nm[i] = inertia_arm * joint.alpha_ddot_rad_s2[i] + mb_ * k_bc_ * t.e[idx(i)].dot(p_ddot_m_s2) -
                  0.5 * (in.arm_mass_kg + mb_gravity) * g * la * ca + 2.0 * r.lambda[i] * t.d_dot_e[idx(i)];
  }
  (void)p_dot_m_s;  // enters only through alpha_ddot; kept in the signature for the state's completeness
  return r;
}

Result<DynamicsResult> InverseDynamics::compute(const DeltaKinematics& kin, const Vec3& p_m, const Vec3& p_dot_m_s,
                                                const Vec3& p_ddot_m_s2) const {
  const Result<JointMotion> joint = kin.inverse_motion(p_m, p_dot_m_s, p_ddot_m_s2);
  if (!joint.ok()) return joint.error();
  return compute(kin.pose_terms(p_m, joint->alpha_rad), *joint, p_dot_m_s, p_ddot_m_s2);
}

}  // namespace robotenis
