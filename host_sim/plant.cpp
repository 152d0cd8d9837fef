#include "host_sim/plant.hpp"

#include <algorithm>
#include <cmath>

namespace robotenis::host_sim {
namespace {

constexpr std::size_t idx(int i) { return static_cast<std::size_t>(i); }

// Two-point Gauss-Legendre rule on s ∈ [0, 1]: exact for the rod's kinetic
// energy, which is quadratic in s. Each point carries half the rod's mass.
constexpr double kGaussOffset = 0.28867513459481288225;  // 1 / (2√3)
constexpr std::array<double, 2> kGaussS{0.5 - kGaussOffset, 0.5 + kGaussOffset};

// Inverse of a symmetric positive (semi)definite 3×3 matrix by its adjugate:
// one division and no square root, so the dependency chain is short (at this
// size Eigen's LLT costs several times more, mostly in latency). Fine for
// the well-conditioned matrices of the plant; the determinant is checked
// against Hadamard's bound det ≤ a00·a11·a22, so a matrix closer than 1e-12
// to singular (a parallel singularity for the constraint blocks) is refused.
bool inverse_spd3(const Eigen::Matrix3d& a, Eigen::Matrix3d& inv) {
  const double c00 = a(1, 1) * a(2, 2) - a(1, 2) * a(1, 2);
  const double c01 = a(0, 2) * a(1, 2) - a(0, 1) * a(2, 2);
  const double c02 = a(0, 1) * a(1, 2) - a(0, 2) * a(1, 1);
  const double c11 = a(0, 0) * a(2, 2) - a(0, 2) * a(0, 2);
  const double c12 = a(0, 1) * a(0, 2) - a(0, 0) * a(1, 2);
  const double c22 = a(0, 0) * a(1, 1) - a(0, 1) * a(0, 1);
  const double det = a(0, 0) * c00 + a(0, 1) * c01 + a(0, 2) * c02;
  const double bound = a(0, 0) * a(1, 1) * a(2, 2);
  if (!(bound > 0.0) || !(det > 1e-12 * bound)) return false;
  const double k = 1.0 / det;
  inv << c00 * k, c01 * k, c02 * k, c01 * k, c11 * k, c12 * k, c02 * k, c12 * k, c22 * k;
  return true;
}

Error bad(const char* what, double value) { return Error{Status::kInvalidArgument, 0, what, value, 0.0}; }

bool all_finite(const std::array<double, kNumArms>& a) {
  return std::all_of(a.begin(), a.end(), [](double v) { return std::isfinite(v); });
}

// The drive's loop and the gear (configure()'s checks, after the robot file filled in its share), and what
// another multibody engine can take with them.
Result<void> check_drive_and_gear(const PlantOptions& o, const RobotParams& params) {
  const DriveLoopOptions& dl = o.drive;
  if (!std::isfinite(dl.proportional_gain_Nms_per_rad) || dl.proportional_gain_Nms_per_rad < 0.0) {
    return bad("plant.drive.proportional_gain must be >= 0", dl.proportional_gain_Nms_per_rad);
  }
  if (!std::isfinite(dl.integral_gain_Nm_per_rad) || dl.integral_gain_Nm_per_rad < 0.0) {
    return bad("plant.drive.integral_gain must be >= 0", dl.integral_gain_Nm_per_rad);
  }
  if (!(dl.current_lag_s >= 0.0 && dl.current_lag_s <= 0.1)) {
    return bad("plant.drive.current_lag_s must be in [0, 0.1]", dl.current_lag_s);
  }
  const GearOptions& gr = o.gear;
  if (!std::isfinite(gr.stiffness_Nm_per_rad) || gr.stiffness_Nm_per_rad < 0.0) {
    return bad("plant.gear.stiffness must be >= 0", gr.stiffness_Nm_per_rad);
  }
  if (!std::isfinite(gr.damping_Nms_per_rad) || gr.damping_Nms_per_rad < 0.0) {
    return bad("plant.gear.damping must be >= 0", gr.damping_Nms_per_rad);
  }
  if (!(gr.backlash_rad >= 0.0 && gr.backlash_rad <= 0.1))
    return bad("plant.gear.backlash must be in [0, 0.1] rad", gr.backlash_rad);
  if (gr.stiffness_Nm_per_rad > 0.0) {
    if (!(gr.motor_inertia_kgm2 > 0.0 && gr.motor_inertia_kgm2 < params.inertia.arm_motor_inertia_kgm2)) {
      return bad("plant.gear.motor_inertia must be in (0, I_t)", gr.motor_inertia_kgm2);
    }
  } else if (gr.backlash_rad > 0.0 || gr.damping_Nms_per_rad > 0.0) {
    return bad("plant.gear backlash and damping need a stiffness", gr.backlash_rad);
  }

  if (o.engine) {
    // The engine integrates the mechanism alone: the drive's and the gear's states are the plant's RK4's.
    if (dl.integral_gain_Nm_per_rad > 0.0) {
      return bad("plant.engine takes a P drive only (eq. 10): no drive.integral_gain", dl.integral_gain_Nm_per_rad);
    }
    if (dl.current_lag_s > 0.0) return bad("plant.engine takes no drive.current_lag_s", dl.current_lag_s);
    if (gr.stiffness_Nm_per_rad > 0.0) {
      return bad("plant.engine takes a rigid gear only: no gear.stiffness", gr.stiffness_Nm_per_rad);
    }
  }
  return {};
}

}  // namespace

bool solve_augmented(const Mat66& m, const Mat36& g, const Vec6& r, const Vec3& gamma, Vec6& qdd, Vec3& mu) {
  // Unknowns ordered (α̈, p̈, μ): a block LDLᵀ of the 9×9 matrix. The arm
  // pivots D_i = M(α_i, α_i) are eliminated first (they couple only to p̈ and
  // to μ_i), which leaves [S U; Uᵀ −N] with
  //   S = M_pp − Σ b_i b_iᵀ / D_i          (SPD: a Schur complement of M)
  //   u_i = d_i − b_i g_i / D_i,  N = diag(g_i² / D_i)
  // (b_i = M(p, α_i), d_i = G(i, p), g_i = G(i, α_i)); then S, then
  // the constraint block K = Uᵀ S⁻¹ U + N (SPD while G has full row rank).
  Eigen::Matrix3d s = m.topLeftCorner<3, 3>();
  Eigen::Matrix3d u;
  Vec3 rp = r.head<3>();
  Vec3 gt = gamma;
  Vec3 inv_d;
  for (int i = 0; i < kNumArms; ++i) {
    const double di = m(3 + i, 3 + i);
    if (!(di > 0.0)) return false;
    inv_d(i) = 1.0 / di;
    const Vec3 bi = m.block<3, 1>(0, 3 + i);
    const double gi = g(i, 3 + i);
    const double ra = r(3 + i) * inv_d(i);
    s.noalias() -= (bi * inv_d(i)) * bi.transpose();
    u.col(i) = g.block<1, 3>(i, 0).transpose() - bi * (gi * inv_d(i));
    rp -= bi * ra;
    gt(i) -= gi * ra;
  }
  Eigen::Matrix3d s_inv;
  if (!inverse_spd3(s, s_inv)) return false;
  const Eigen::Matrix3d y = s_inv * u;  // S⁻¹ U
  const Vec3 z = s_inv * rp;            // S⁻¹ r̃_p
  Eigen::Matrix3d k = u.transpose() * y;
  for (int i = 0; i < kNumArms; ++i) {
    const double gi = g(i, 3 + i);
    k(i, i) += gi * gi * inv_d(i);
  }
  Eigen::Matrix3d k_inv;
  if (!inverse_spd3(k, k_inv)) return false;
  mu = k_inv * (u.transpose() * z - gt);
  const Vec3 x = z - y * mu;
  if (!x.allFinite() || !mu.allFinite()) return false;
  qdd.head<3>() = x;
  for (int i = 0; i < kNumArms; ++i) {
    const Vec3 bi = m.block<3, 1>(0, 3 + i);
    qdd(3 + i) = (r(3 + i) - bi.dot(x) - g(i, 3 + i) * mu(i)) * inv_d(i);
  }
  return true;
}

Plant::Plant() {
  // The defaults are valid by construction; a failure here is a programmer error.
  (void)configure(RobotParams{}, PlantOptions{});
}

Result<void> Plant::configure(const RobotParams& params, const PlantOptions& options) {
  ROBOTENIS_TRY(validate(params));
  // What the options leave to the robot file: the drive's K_I, the gear's stiffness (and then the rotor's share).
  PlantOptions o = options;
  if (o.drive.integral_gain_Nm_per_rad < 0.0)
    o.drive.integral_gain_Nm_per_rad = params.drive.velocity_integral_gain_Nm_per_rad;
  if (o.gear.stiffness_Nm_per_rad < 0.0) o.gear.stiffness_Nm_per_rad = params.drive.gear_stiffness_Nm_per_rad;
  if (o.gear.stiffness_Nm_per_rad > 0.0 && o.gear.motor_inertia_kgm2 == 0.0) {
    const double rotor = params.drive.rotor_inertia_kgm2;
    o.gear.motor_inertia_kgm2 = rotor > 0.0 ? rotor : params.inertia.arm_motor_inertia_kgm2 / 3.0;
  }
  if (o.gear.stiffness_Nm_per_rad > 0.0 && o.gear.damping_Nms_per_rad == 0.0) {
    o.gear.damping_Nms_per_rad = params.drive.gear_damping_Nms_per_rad;
  }
  if (!std::isfinite(o.mass_scale) || o.mass_scale <= 0.0) return bad("plant.mass_scale must be > 0", o.mass_scale);
  if (!std::isfinite(o.friction_viscous_Nms_per_rad) || o.friction_viscous_Nms_per_rad < 0.0) {
    return bad("plant.friction_viscous_Nms_per_rad must be >= 0", o.friction_viscous_Nms_per_rad);
  }
  if (!std::isfinite(o.friction_coulomb_Nm) || o.friction_coulomb_Nm < 0.0) {
    return bad("plant.friction_coulomb_Nm must be >= 0", o.friction_coulomb_Nm);
  }
  if (!std::isfinite(o.coulomb_smoothing_rad_s) || o.coulomb_smoothing_rad_s <= 0.0) {
    return bad("plant.coulomb_smoothing_rad_s must be > 0", o.coulomb_smoothing_rad_s);
  }
  if (!std::isfinite(o.brake_torque_Nm) || o.brake_torque_Nm < 0.0) {
    return bad("plant.brake_torque_Nm must be >= 0", o.brake_torque_Nm);
  }
  if (!std::isfinite(o.brake_delay_s) || o.brake_delay_s < 0.0) {
    return bad("plant.brake_delay_s must be >= 0", o.brake_delay_s);
  }
  if (!std::isfinite(o.brake_smoothing_rad_s) || o.brake_smoothing_rad_s <= 0.0) {
    return bad("plant.brake_smoothing_rad_s must be > 0", o.brake_smoothing_rad_s);
  }
  if (!std::isfinite(o.encoder_noise_counts) || o.encoder_noise_counts < 0.0) {
    return bad("plant.encoder_noise_counts must be >= 0", o.encoder_noise_counts);
  }
  if (o.substeps < 1 || o.substeps > 1000) return bad("plant.substeps must be in 1..1000", o.substeps);
  if (!std::isfinite(o.baumgarte_omega_rad_s) || o.baumgarte_omega_rad_s < 0.0) {
    return bad("plant.baumgarte_omega_rad_s must be >= 0", o.baumgarte_omega_rad_s);
  }
  if (!std::isfinite(o.baumgarte_zeta) || o.baumgarte_zeta < 0.0)
    return bad("plant.baumgarte_zeta must be >= 0", o.baumgarte_zeta);
  if (!(o.feedback_jitter_s >= 0.0 && o.feedback_jitter_s <= 100e-6)) {
    return bad("plant.feedback_jitter_s must be in [0, 100 us]", o.feedback_jitter_s);
  }
  if (!std::isfinite(o.payload_kg) || o.payload_kg < 0.0) return bad("plant.payload_kg must be >= 0", o.payload_kg);
  ROBOTENIS_TRY(check_drive_and_gear(o, params));
  const DriveLoopOptions& dl = o.drive;
  const GearOptions& gr = o.gear;

  params_ = params;
  opt_ = o;
  const Inertia& in = params.inertia;
  m_a_ = in.arm_mass_kg * o.mass_scale;
  I_t_ = in.arm_motor_inertia_kgm2 * o.mass_scale;
  m_b_ = in.forearm_mass_kg * o.mass_scale;
  m_c_ = in.platform_mass_kg * o.mass_scale + o.payload_kg;
  J_motor_ = gr.stiffness_Nm_per_rad > 0.0 ? gr.motor_inertia_kgm2 * o.mass_scale : 0.0;
  I_arm_ = I_t_ - J_motor_;
  ki_ = dl.integral_gain_Nm_per_rad;
  kp_ = dl.proportional_gain_Nms_per_rad > 0.0 ? dl.proportional_gain_Nms_per_rad
                                               : params.drive.velocity_gain_Nms_per_rad;
  g_ = in.gravity_mps2;
  for (int i = 0; i < kNumArms; ++i) {
    cos_theta_[idx(i)] = std::cos(params.geometry.arm_azimuth_rad[idx(i)]);
    sin_theta_[idx(i)] = std::sin(params.geometry.arm_azimuth_rad[idx(i)]);
  }
  // Sums over the forearm's mass points of the coefficients of J_k.
  pt_ = PointSums{};
  for (double sk : kGaussS) {
    const double mk = 0.5 * m_b_;
    pt_.pp += mk * sk * sk;
    pt_.pa += mk * sk * (1.0 - sk);
    pt_.aa += mk * (1.0 - sk) * (1.0 - sk);
    pt_.p += mk * sk;
    pt_.a += mk * (1.0 - sk);
  }
  counts_per_joint_rad_ = params.drive.encoder_counts_per_motor_rev * params.drive.gear_ratio / (2.0 * kPi);
  ROBOTENIS_TRY(make_engine());
  rng_state_ = o.seed;
  input_ = DriveInput{};
  vel_ref_clamped_ = {};
  external_torque_ = {};
  torque_scale_ = {1.0, 1.0, 1.0};

  const Limits& l = params.limits;
  const Vec3 centre(0.5 * (l.workspace_min_m[0] + l.workspace_max_m[0]),
                    0.5 * (l.workspace_min_m[1] + l.workspace_max_m[1]),
                    0.5 * (l.workspace_min_m[2] + l.workspace_max_m[2]));
  return reset(centre);
}

Result<void> Plant::make_engine() {
  engine_.reset();
  if (!opt_.engine) return {};
  // The engine's model carries the plant's scaled masses (and the payload), as the plant's own dynamics do.
  RobotParams scaled = params_;
  scaled.inertia.arm_mass_kg = m_a_;
  scaled.inertia.arm_motor_inertia_kgm2 = I_t_;
  scaled.inertia.forearm_mass_kg = m_b_;
  scaled.inertia.platform_mass_kg = m_c_;
  ROBOTENIS_ASSIGN_OR_RETURN(engine_, opt_.engine->make(scaled, params_.control_period_s / opt_.substeps));
  return {};
}

Result<void> Plant::reset(const Vec3& p0_m, const Vec3& v0_mps) {
  if (!p0_m.allFinite()) return bad("plant reset position must be finite", 0.0);
  if (!v0_mps.allFinite()) return bad("plant reset velocity must be finite", 0.0);
  const Geometry& geo = params_.geometry;
  const double la = geo.arm_length_m;
  const double lb = geo.forearm_length_m;
  const double dr = geo.base_radius_m - geo.platform_radius_m;

  // Elbow-out inverse kinematics, per arm, in the arm's vertical plane.
  // With u = x cθ + y sθ − Δr, w = −x sθ + y cθ the loop equation
  // (u − L_a cos α)² + w² + (z − L_a sin α)² = L_b² becomes
  // u cos α + z sin α = K, K = (u² + w² + z² + L_a² − L_b²) / (2 L_a).
  Vec6 q;
  q.head<3>() = p0_m;
  for (int i = 0; i < kNumArms; ++i) {
    const double ct = cos_theta_[idx(i)];
    const double st = sin_theta_[idx(i)];
    const double u = p0_m.x() * ct + p0_m.y() * st - dr;
    const double w = -p0_m.x() * st + p0_m.y() * ct;
    const double z = p0_m.z();
    const double k = (u * u + w * w + z * z + la * la - lb * lb) / (2.0 * la);
    const double rho = std::hypot(u, z);
    if (rho <= 0.0 || std::fabs(k) > rho) {
      return Error{Status::kUnreachable, static_cast<std::int16_t>(i + 1), "forearm cannot reach the reset point",
                   std::fabs(k), rho};
    }
    const double phi = std::atan2(z, u);
    const double beta = std::acos(k / rho);
    const double a1 = std::remainder(phi + beta, 2.0 * kPi);
    const double a2 = std::remainder(phi - beta, 2.0 * kPi);
    // Elbow-out: the elbow farther from the z axis, i.e. the larger cos α.
    q(3 + i) = std::cos(a1) >= std::cos(a2) ? a1 : a2;
  }
  Kin kin;
  Trig trig;
  trig_of(q, trig);
  arm_kinematics(q, trig, kin);
  Vec6 qd;
  qd.head<3>() = v0_mps;
  for (int i = 0; i < kNumArms; ++i) {
    const double de = kin[idx(i)].d.dot(kin[idx(i)].e);
    if (std::fabs(de) < 1e-9 * la * lb) {
      return Error{Status::kNearSingular, static_cast<std::int16_t>(i + 1), "d.e at the reset point", de, 0.0};
    }
    // d/dt ½|d|² = d·(ṗ − e α̇) = 0.
    qd(3 + i) = kin[idx(i)].d.dot(v0_mps) / de;
  }
  y_.setZero();
  y_.head<6>() = q;
  y_.segment<6>(6) = qd;
  y_.segment<3>(kMotorPos) = q.tail<3>();
  y_.segment<3>(kMotorVel) = qd.tail<3>();
  tick_count_ = 0;
  stats_ = PlantStats{};
  project();
  stats_.max_constraint_drift_m = 0.0;
  if (engine_) ROBOTENIS_TRY(engine_->reset(y_.head<6>(), y_.segment<6>(6)));
  evaluate_now();
  sample_encoders();
  return {};
}

Status Plant::set_drive_input(const DriveInput& in) {
  if (!all_finite(in.velocity_ref_rad_s)) return Status::kInvalidArgument;
  input_ = in;
  const double lim = params_.drive.velocity_limit_rad_s;
  for (int i = 0; i < kNumArms; ++i) {
    vel_ref_clamped_[idx(i)] = std::clamp(in.velocity_ref_rad_s[idx(i)], -lim, lim);
  }
  return Status::kOk;
}

bool Plant::brake_engaged(int i) const {
  return opt_.brakes && !input_.enabled[idx(i)] && disabled_s_[idx(i)] >= opt_.brake_delay_s;
}

bool Plant::holding_for_brake(int i) const {
  return opt_.brakes && !input_.enabled[idx(i)] && !input_.let_go[idx(i)] && disabled_s_[idx(i)] < opt_.brake_delay_s;
}

bool Plant::braked_still(double rate_rad_s) const {
  if (!opt_.brakes) return true;
  for (int i = 0; i < kNumArms; ++i) {
    if (!brake_engaged(i) || std::fabs(y_(6 + 3 + i)) > rate_rad_s) return false;
  }
  return true;
}

Status Plant::set_external_torque_Nm(const std::array<double, kNumArms>& tau) {
  if (!all_finite(tau)) return Status::kInvalidArgument;
  external_torque_ = tau;
  return Status::kOk;
}

Status Plant::set_torque_limit_scale(int axis, double scale) {
  if (axis < 0 || axis >= kNumArms || !(scale >= 0.0 && scale <= 1.0)) return Status::kInvalidArgument;
  torque_scale_[idx(axis)] = scale;
  return Status::kOk;
}

double Plant::encoder_step_rad() const {
  return 2.0 * kPi / (params_.drive.encoder_counts_per_motor_rev * params_.drive.gear_ratio);
}

void Plant::trig_of(const Vec6& q, Trig& t) {
  for (int i = 0; i < kNumArms; ++i) {
    t.s[idx(i)] = std::sin(q(3 + i));
    t.c[idx(i)] = std::cos(q(3 + i));
  }
}

void Plant::trig_shift(const Trig& base, const Vec6& q_base, const Vec6& q, Trig& t) {
  // sin/cos at the RK4 stage points from those at the step's start by the
  // angle-addition formulas: the stage increments δ are tiny (|δ| ≤ h·|α̇|),
  // and the Taylor series below truncate at |δ|⁹/9! < 3e-24 for |δ| < 0.01,
  // far below rounding; larger increments take the library functions. This
  // saves three of the four sin/cos evaluations per step.
  for (int i = 0; i < kNumArms; ++i) {
    const double d = q(3 + i) - q_base(3 + i);
    if (std::fabs(d) < 0.01) {
      const double d2 = d * d;
      const double sd = d * (1.0 - d2 / 6.0 * (1.0 - d2 / 20.0 * (1.0 - d2 / 42.0)));
      const double cd = 1.0 - d2 / 2.0 * (1.0 - d2 / 12.0 * (1.0 - d2 / 30.0 * (1.0 - d2 / 56.0)));
      t.s[idx(i)] = base.s[idx(i)] * cd + base.c[idx(i)] * sd;
      t.c[idx(i)] = base.c[idx(i)] * cd - base.s[idx(i)] * sd;
    } else {
      t.s[idx(i)] = std::sin(q(3 + i));
      t.c[idx(i)] = std::cos(q(3 + i));
    }
  }
}

void Plant::arm_kinematics(const Vec6& q, const Trig& t, Kin& k) const {
  const Geometry& geo = params_.geometry;
  const double la = geo.arm_length_m;
  for (int i = 0; i < kNumArms; ++i) {
    const double ct = cos_theta_[idx(i)];
    const double st = sin_theta_[idx(i)];
    const double ca = t.c[idx(i)];
    const double sa = t.s[idx(i)];
    const double rb = geo.base_radius_m + la * ca;
    const Vec3 b(rb * ct, rb * st, la * sa);
    const Vec3 c(q(0) + geo.platform_radius_m * ct, q(1) + geo.platform_radius_m * st, q(2));
    ArmKin& a = k[idx(i)];
    a.d = c - b;
    a.e = Vec3(-la * sa * ct, -la * sa * st, la * ca);
    a.ep = Vec3(-la * ca * ct, -la * ca * st, -la * sa);
  }
}

void Plant::mass_matrix(const Kin& k, Mat66& m) const {
  // M = Σ m_k J_kᵀ J_k. Platform: one point, J = [I 0]. Arm: a rigid body
  // about its fixed motor axis, I_t. Forearm point k at r = (1−s_k) B_i + s_k C_i:
  // J_k = [s_k·I | (1−s_k)·e_i in column α_i], so m_k J_kᵀ J_k has the blocks
  // m_k s_k² I, m_k s_k (1−s_k) e_i and m_k (1−s_k)² |e_i|²; their sums over
  // the points (pt_.pp, pt_.pa, pt_.aa) are formed once in configure().
  m.setZero();
  m.topLeftCorner<3, 3>().diagonal().setConstant(m_c_ + kNumArms * pt_.pp);
  for (int i = 0; i < kNumArms; ++i) {
    const Vec3& e = k[idx(i)].e;
    m.block<3, 1>(0, 3 + i) = pt_.pa * e;
    m.block<1, 3>(3 + i, 0) = pt_.pa * e.transpose();
    m(3 + i, 3 + i) = I_arm_ + pt_.aa * e.squaredNorm();
  }
}

void Plant::constraint_jacobian(const Kin& k, Mat36& g) {
  g.setZero();
  for (int i = 0; i < kNumArms; ++i) {
    g.block<1, 3>(i, 0) = k[idx(i)].d.transpose();
    g(i, 3 + i) = -k[idx(i)].d.dot(k[idx(i)].e);
  }
}

double Plant::axis_torque(int i, const State& y, double ad, State& dy, Eval& ev, double& p_drive,
                          double& p_gear) const {
  const DriveParams& dp = params_.drive;
  const DriveLoopOptions& dl = opt_.drive;
  const GearOptions& gr = opt_.gear;
  const bool elastic = J_motor_ > 0.0;
  const double half_play = 0.5 * gr.backlash_rad;
  // Velocity servo, seed eq. (10) (or a PI loop), saturated; disabled = free
  // (with brakes: once they hold). The loop is closed on the motor's rate.
  const double motor_rate = elastic ? y(kMotorVel + i) : ad;
  double tau = 0.0;
  bool sat = false;
  if (input_.enabled[idx(i)] || holding_for_brake(i)) {
    const double ref = input_.enabled[idx(i)] ? vel_ref_clamped_[idx(i)] : 0.0;
    const double err = ref - motor_rate;
    double demand = kp_ * err + ki_ * y(kIntegral + i);
    const double limit = dp.torque_limit_Nm * torque_scale_[idx(i)];
    const bool up = demand > limit;
    const bool down = demand < -limit;
    if (up || down) {
      demand = up ? limit : -limit;
      sat = true;
    }
    // Conditional integration: held while the demand is saturated and the error would push it further.
    if (ki_ > 0.0 && !((up && err > 0.0) || (down && err < 0.0))) dy(kIntegral + i) = err;
    if (dl.current_lag_s > 0.0) {
      tau = y(kTorque + i);
      dy(kTorque + i) = (demand - tau) / dl.current_lag_s;
    } else {
      tau = demand;
    }
  }
  ev.tau_drive[idx(i)] = tau;
  ev.saturated[idx(i)] = sat;
  p_drive += tau * motor_rate;
  double tau_arm = tau;
  if (elastic) {
    // Gear: a spring-damper with a smooth dead band between motor and arm.
    const double x = y(kMotorPos + i) - y(3 + i);
    const double xd = motor_rate - ad;
    double spring = gr.stiffness_Nm_per_rad * x;
    double engaged = 1.0;
    if (half_play > 0.0) {
      const double th = std::tanh(x / half_play);
      spring = gr.stiffness_Nm_per_rad * (x - half_play * th);
      engaged = th * th;
    }
    const double damper = gr.damping_Nms_per_rad * engaged * xd;
    tau_arm = spring + damper;
    p_gear += damper * xd;
    dy(kMotorPos + i) = motor_rate;
    dy(kMotorVel + i) = (tau - tau_arm) / J_motor_;
  }
  return tau_arm;
}

double Plant::joint_torque(int i, const State& y, double ad, State& dy, Eval& ev, double& p_drive, double& p_gear,
                           double& p_ext, double& p_fric, double& tau_f) const {
  const double tau_arm = axis_torque(i, y, ad, dy, ev, p_drive, p_gear);
  tau_f = opt_.friction_viscous_Nms_per_rad * ad;
  if (opt_.friction_coulomb_Nm > 0.0) tau_f += opt_.friction_coulomb_Nm * std::tanh(ad / opt_.coulomb_smoothing_rad_s);
  if (brake_engaged(i)) tau_f += opt_.brake_torque_Nm * std::tanh(ad / opt_.brake_smoothing_rad_s);
  const double tau_x = external_torque_[idx(i)];
  p_ext += tau_x * ad;
  p_fric += tau_f * ad;
  return tau_arm + tau_x - tau_f;
}

Plant::State Plant::derivative(const State& y, const Trig& trig, Eval& ev) const {
  const Vec6 q = y.head<6>();
  const Vec6 qd = y.segment<6>(6);
  Kin kin;
  arm_kinematics(q, trig, kin);

  Mat66 m;
  mass_matrix(kin, m);
  Mat36 g;
  constraint_jacobian(kin, g);

  // Generalised forces Q minus the velocity-product terms h = Σ m_k J_kᵀ J̇_k q̇.
  Vec6 rhs = Vec6::Zero();
  rhs(2) += m_c_ * g_;  // platform weight along +z
  State dy = State::Zero();
  double p_drive = 0.0, p_ext = 0.0, p_fric = 0.0, p_gear = 0.0;
  Eigen::Matrix<double, 3, 1> gamma;
  const double w = opt_.baumgarte_omega_rad_s;
  const double zeta = opt_.baumgarte_zeta;
  const double lb = params_.geometry.forearm_length_m;
  for (int i = 0; i < kNumArms; ++i) {
    const ArmKin& a = kin[idx(i)];
    const double ad = qd(3 + i);
    // Forearm points: J_kᵀ (m_k g ẑ − m_k J̇_k q̇), with J̇_k q̇ = (1−s_k) e′ α̇²
    // (the elbow's centripetal acceleration, scaled along the rod), summed
    // over the points with the sums formed in configure().
    const Vec3 cent = a.ep * (ad * ad);
    rhs.head<3>() += pt_.p * g_ * Vec3::UnitZ() - pt_.pa * cent;
    rhs(3 + i) += a.e.dot(pt_.a * g_ * Vec3::UnitZ() - pt_.aa * cent);
    // Arm weight, centre of mass at L_a/2: Q = ½ m_a g L_a cos α.
    rhs(3 + i) += 0.5 * m_a_ * g_ * a.e.z();
    double tau_f = 0.0;
    rhs(3 + i) += joint_torque(i, y, ad, dy, ev, p_drive, p_gear, p_ext, p_fric, tau_f);

    // Constraint acceleration with Baumgarte terms, for φ_i = ½(|d|² − L_b²):
    // d·p̈ − (d·e) α̈ = −|ḋ|² + (d·e′) α̇² − 2ζω φ̇ − ω² φ.
    const Vec3 dd = qd.head<3>() - a.e * ad;
    const double phi = 0.5 * (a.d.squaredNorm() - lb * lb);
    const double phid = a.d.dot(dd);
    gamma(i) = -dd.squaredNorm() + a.d.dot(a.ep) * ad * ad - 2.0 * zeta * w * phid - w * w * phi;
  }

  Vec3 mu;
  ev.solved = solve_augmented(m, g, rhs, gamma, ev.qdd, mu);

  dy.head<6>() = qd;
  dy.segment<6>(6) = ev.qdd;
  dy(kWDrive) = p_drive;
  dy(kWExt) = p_ext;
  dy(kWFric) = p_fric;
  dy(kWGear) = p_gear;
  return dy;
}

bool Plant::rk4_step(double h, std::array<bool, kNumArms>& saturated) {
  Eval ev;
  bool ok = true;
  const auto note = [&]() {
    ok = ok && ev.solved;
    for (int i = 0; i < kNumArms; ++i) saturated[idx(i)] = saturated[idx(i)] || ev.saturated[idx(i)];
  };
  const Vec6 q0 = y_.head<6>();
  Trig t0, t;
  trig_of(q0, t0);
  const State k1 = derivative(y_, t0, ev);
  note();
  State ys = y_ + (0.5 * h) * k1;
  trig_shift(t0, q0, ys.head<6>(), t);
  const State k2 = derivative(ys, t, ev);
  note();
  ys = y_ + (0.5 * h) * k2;
  trig_shift(t0, q0, ys.head<6>(), t);
  const State k3 = derivative(ys, t, ev);
  note();
  ys = y_ + h * k3;
  trig_shift(t0, q0, ys.head<6>(), t);
  const State k4 = derivative(ys, t, ev);
  note();
  y_ += (h / 6.0) * (k1 + 2.0 * k2 + 2.0 * k3 + k4);
  return ok;
}

void Plant::torque_slopes(int i, double ad, bool saturated, double& drive, double& friction) const {
  const bool driving = input_.enabled[idx(i)] || holding_for_brake(i);
  drive = driving && !saturated ? -kp_ : 0.0;
  friction = opt_.friction_viscous_Nms_per_rad;
  const auto tanh_slope = [ad](double torque, double eps) {
    const double t = std::tanh(ad / eps);
    return torque / eps * (1.0 - t * t);
  };
  if (opt_.friction_coulomb_Nm > 0.0) friction += tanh_slope(opt_.friction_coulomb_Nm, opt_.coulomb_smoothing_rad_s);
  if (brake_engaged(i)) friction += tanh_slope(opt_.brake_torque_Nm, opt_.brake_smoothing_rad_s);
}

bool Plant::engine_step(double h, std::array<bool, kNumArms>& saturated) {
  Eval ev{};
  State dy = State::Zero();  // the drive's and gear's states stay unused (P loop, rigid gear)
  double p_drive = 0.0, p_gear = 0.0, p_ext = 0.0, p_fric = 0.0;
  Vec3 tau, slope;
  std::array<double, kNumArms> tau_f{}, s_drive{}, s_fric{};
  for (int i = 0; i < kNumArms; ++i) {
    const double ad = y_(9 + i);
    tau(i) = joint_torque(i, y_, ad, dy, ev, p_drive, p_gear, p_ext, p_fric, tau_f[idx(i)]);
    saturated[idx(i)] = ev.saturated[idx(i)];
    torque_slopes(i, ad, ev.saturated[idx(i)], s_drive[idx(i)], s_fric[idx(i)]);
    slope(i) = s_drive[idx(i)] - s_fric[idx(i)];
  }
  Vec6 q, qd;
  if (!engine_->step(h, tau, slope, q, qd)) return false;
  // Work of each linearised torque τ0 + s (ω − ω0) over the step: (τ0 − s ω0) Δα + s ∫ω² dt, the
  // integral with ω linear over the step (the external torque is held: exact).
  for (int i = 0; i < kNumArms; ++i) {
    const double w0 = y_(9 + i);
    const double w1 = qd(3 + i);
    const double turned = q(3 + i) - y_(3 + i);
    const double w2 = h * (w0 * w0 + w0 * w1 + w1 * w1) / 3.0;
    y_(kWDrive) += (ev.tau_drive[idx(i)] - s_drive[idx(i)] * w0) * turned + s_drive[idx(i)] * w2;
    y_(kWExt) += external_torque_[idx(i)] * turned;
    y_(kWFric) += (tau_f[idx(i)] - s_fric[idx(i)] * w0) * turned + s_fric[idx(i)] * w2;
  }
  y_.head<6>() = q;
  y_.segment<6>(6) = qd;
  y_.segment<3>(kMotorPos) = q.tail<3>();
  y_.segment<3>(kMotorVel) = qd.tail<3>();
  stats_.max_constraint_drift_m = std::max(stats_.max_constraint_drift_m, engine_->loop_residual_m());
  return true;
}

void Plant::project() {
  // Gauss-Newton projection onto φ = 0 and onto G q̇ = 0: the smallest
  // correction in the metric W = diag(1, 1, 1, L_a², L_a², L_a²) (arm angles
  // weighted by the arm length, so that every coordinate counts in metres),
  // Δ = −W⁻¹ Gᵀ (G W⁻¹ Gᵀ)⁻¹ r. One Newton step suffices: the drift it
  // removes is ~1e-13 m after an RK4 step and convergence is quadratic. The
  // velocities use the same G: the change of G over the position correction
  // leaves G q̇ ~ 1e-13·|q̇|, far below the integration error.
  const double la = params_.geometry.arm_length_m;
  const double lb = params_.geometry.forearm_length_m;
  Kin kin;
  Mat36 g;
  Trig trig;
  trig_of(y_.head<6>(), trig);
  arm_kinematics(y_.head<6>(), trig, kin);
  constraint_jacobian(kin, g);
  Mat36 gw = g;
  gw.rightCols<3>() *= 1.0 / (la * la);
  Eigen::Matrix3d c;
  if (!inverse_spd3(gw * g.transpose(), c)) return;  // parallel singularity: leave the state
  Vec3 phi;
  for (int i = 0; i < kNumArms; ++i) {
    phi(i) = 0.5 * (kin[idx(i)].d.squaredNorm() - lb * lb);
    // |d| − L_b = φ / ((|d| + L_b) / 2) ≈ φ / L_b
    stats_.max_constraint_drift_m = std::max(stats_.max_constraint_drift_m, std::fabs(phi(i)) / lb);
  }
  y_.head<6>() -= gw.transpose() * (c * phi);
  const Vec3 gv = g * y_.segment<6>(6);
  y_.segment<6>(6) -= gw.transpose() * (c * gv);
}

void Plant::tick() {
  const int n = opt_.substeps;
  const double h = params_.control_period_s / static_cast<double>(n);
  std::array<bool, kNumArms> sat_tick{};
  for (int i = 0; i < kNumArms; ++i) {
    // A drive that is off keeps no integral and no current.
    if (!input_.enabled[idx(i)] && !holding_for_brake(i)) {
      y_(kIntegral + i) = 0.0;
      y_(kTorque + i) = 0.0;
    }
  }
  for (int s = 0; s < n; ++s) {
    std::array<bool, kNumArms> sat{};
    if (engine_) {
      if (!engine_step(h, sat)) ++stats_.singular_steps;
    } else {
      if (!rk4_step(h, sat)) ++stats_.singular_steps;
      project();
    }
    ++stats_.substeps;
    for (int i = 0; i < kNumArms; ++i) {
      if (sat[idx(i)]) {
        ++stats_.torque_saturated_substeps[idx(i)];
        sat_tick[idx(i)] = true;
      }
    }
  }
  const double lim = params_.drive.velocity_limit_rad_s;
  for (int i = 0; i < kNumArms; ++i) {
    if (sat_tick[idx(i)]) ++stats_.torque_saturated_ticks[idx(i)];
    if (input_.enabled[idx(i)] && std::fabs(input_.velocity_ref_rad_s[idx(i)]) > lim) {
      ++stats_.velocity_ref_clamped_ticks[idx(i)];
    }
  }
  for (int i = 0; i < kNumArms; ++i) {
    disabled_s_[idx(i)] = input_.enabled[idx(i)] ? 0.0 : disabled_s_[idx(i)] + params_.control_period_s;
  }
  ++stats_.ticks;
  ++tick_count_;
  evaluate_now();
  sample_encoders();
}

void Plant::evaluate_now() {
  Eval ev;
  if (engine_) {
    State dy = State::Zero();
    double p_drive = 0.0, p_gear = 0.0, p_ext = 0.0, p_fric = 0.0, tau_f = 0.0;
    Vec3 tau;
    for (int i = 0; i < kNumArms; ++i)
      tau(i) = joint_torque(i, y_, y_(9 + i), dy, ev, p_drive, p_gear, p_ext, p_fric, tau_f);
    engine_->accelerations(tau, ev.qdd);
    ev.solved = true;
    publish_truth(ev);
    return;
  }
  Trig t;
  trig_of(y_.head<6>(), t);
  (void)derivative(y_, t, ev);
  publish_truth(ev);
}

void Plant::publish_truth(const Eval& ev) {
  truth_.time_s = static_cast<double>(tick_count_) * params_.control_period_s;
  truth_.p_m = y_.head<3>();
  truth_.v_mps = y_.segment<3>(6);
  truth_.a_mps2 = ev.qdd.head<3>();
  for (int i = 0; i < kNumArms; ++i) {
    truth_.alpha_rad[idx(i)] = y_(3 + i);
    truth_.alpha_dot_rad_s[idx(i)] = y_(9 + i);
    truth_.alpha_ddot_rad_s2[idx(i)] = ev.qdd(3 + i);
    truth_.drive_torque_Nm[idx(i)] = ev.tau_drive[idx(i)];
    truth_.motor_rad[idx(i)] = elastic_gear() ? y_(kMotorPos + i) : y_(3 + i);
    truth_.motor_rad_s[idx(i)] = elastic_gear() ? y_(kMotorVel + i) : y_(9 + i);
  }
}

std::uint64_t Plant::next_random() {
  // splitmix64 (Steele, Lea, Flood 2014): tiny, fast, full period 2^64.
  std::uint64_t z = (rng_state_ += 0x9E3779B97F4A7C15ULL);
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ULL;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBULL;
  return z ^ (z >> 31);
}

void Plant::sample_encoders() {
  const double step = encoder_step_rad();
  for (int i = 0; i < kNumArms; ++i) {
    // The encoder is on the motor: the arm's angle through a rigid gear.
    const bool motor = elastic_gear();
    double angle = motor ? y_(kMotorPos + i) : y_(3 + i);
    if (opt_.feedback_jitter_s > 0.0) {
      const double u = static_cast<double>(next_random() >> 11) * 0x1.0p-53;
      angle += (2.0 * u - 1.0) * opt_.feedback_jitter_s * (motor ? y_(kMotorVel + i) : y_(9 + i));
    }
    double c = angle * counts_per_joint_rad_;
    if (opt_.encoder_noise_counts > 0.0) {
      // 53 random bits → u ∈ [0, 1), offset ∈ [−N, N).
      const double u = static_cast<double>(next_random() >> 11) * 0x1.0p-53;
      c += (2.0 * u - 1.0) * opt_.encoder_noise_counts;
    }
    if (!std::isfinite(c) || std::fabs(c) > 9.0e15) continue;  // keep the last good sample
    counts_[idx(i)] = static_cast<std::int64_t>(std::llround(c));
    measured_rad_[idx(i)] = static_cast<double>(counts_[idx(i)]) * step;
  }
}

double Plant::energy_J() const {
  // SPEC section 4 energies, written directly (not through the mass points).
  const Geometry& geo = params_.geometry;
  const double la = geo.arm_length_m;
  const Vec3 p = y_.head<3>();
  const Vec3 v = y_.segment<3>(6);
  double t = 0.5 * m_c_ * v.squaredNorm();
  double u = -m_c_ * g_ * p.z();
  for (int i = 0; i < kNumArms; ++i) {
    const double a = y_(3 + i);
    const double ad = y_(9 + i);
    const double sa = std::sin(a);
    const double ca = std::cos(a);
    const Vec3 vb = Vec3(-la * sa * cos_theta_[idx(i)], -la * sa * sin_theta_[idx(i)], la * ca) * ad;
    t += 0.5 * I_arm_ * ad * ad + (m_b_ / 6.0) * (vb.squaredNorm() + vb.dot(v) + v.squaredNorm());
    if (elastic_gear()) t += 0.5 * J_motor_ * y_(kMotorVel + i) * y_(kMotorVel + i);
    u += -0.5 * m_a_ * g_ * la * sa - 0.5 * m_b_ * g_ * (p.z() + la * sa);
  }
  return t + u + gear_spring_energy_J();
}

double Plant::gear_spring_energy_J() const {
  if (!elastic_gear()) return 0.0;
  const double k = opt_.gear.stiffness_Nm_per_rad;
  const double b = 0.5 * opt_.gear.backlash_rad;
  double e = 0.0;
  for (int i = 0; i < kNumArms; ++i) {
    const double x = y_(kMotorPos + i) - y_(3 + i);
    // ∫ (x − b tanh(x/b)) dx = x²/2 − b² ln cosh(x/b); ln cosh written to stay finite for large x/b.
    double v = 0.5 * x * x;
    if (b > 0.0) {
      const double a = std::fabs(x / b);
      v -= b * b * (a + std::log1p(std::exp(-2.0 * a)) - std::log(2.0));
    }
    e += k * v;
  }
  return e;
}

PlantOptions realistic_plant_options(const RobotParams& params) {
  PlantOptions o;
  const double kv = params.drive.velocity_gain_Nms_per_rad;
  o.drive.proportional_gain_Nms_per_rad = kv;
  const double ki = params.drive.velocity_integral_gain_Nm_per_rad;
  o.drive.integral_gain_Nm_per_rad = ki > 0.0 ? ki : 20.0 * kv;  // else the PI's corner at 20 rad/s
  o.drive.current_lag_s = 250e-6;
  // The robot file's, else about 29 N m/arcmin: a precision planetary gear of the 150 N m class.
  const double k = params.drive.gear_stiffness_Nm_per_rad;
  o.gear.stiffness_Nm_per_rad = k > 0.0 ? k : 1.0e5;
  o.gear.backlash_rad = 2.0 / 60.0 * kPi / 180.0;  // 2 arcmin
  // The rotor and gearbox: the robot file's, else a third of the reference robot's I_t (and never
  // more than half another robot's).
  const double rotor = params.drive.rotor_inertia_kgm2;
  o.gear.motor_inertia_kgm2 = rotor > 0.0 ? rotor : std::min(0.02, 0.5 * params.inertia.arm_motor_inertia_kgm2);
  // The robot file's damping, else about 5 % of critical damping for the rotor against the arm.
  const double j_m = o.gear.motor_inertia_kgm2;
  const double j_a = params.inertia.arm_motor_inertia_kgm2 - j_m;
  const double c = params.drive.gear_damping_Nms_per_rad;
  o.gear.damping_Nms_per_rad =
      c > 0.0 ? c : 2.0 * 0.05 * std::sqrt(o.gear.stiffness_Nm_per_rad * j_m * j_a / (j_m + j_a));
  o.friction_coulomb_Nm = 1.0;
  o.friction_viscous_Nms_per_rad = 0.2;
  o.payload_kg = 0.1;
  o.encoder_noise_counts = 1.0;
  o.feedback_jitter_s = 20e-6;
  return o;
}

double Plant::constraint_residual_m() const {
  if (engine_) return engine_->loop_residual_m();
  Kin kin;
  Trig trig;
  trig_of(y_.head<6>(), trig);
  arm_kinematics(y_.head<6>(), trig, kin);
  double r = 0.0;
  for (int i = 0; i < kNumArms; ++i) {
    r = std::max(r, std::fabs(kin[idx(i)].d.norm() - params_.geometry.forearm_length_m));
  }
  return r;
}

}  // namespace robotenis::host_sim
