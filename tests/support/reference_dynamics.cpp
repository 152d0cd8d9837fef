#include "support/reference_dynamics.hpp"

#include <cmath>

#include <Eigen/LU>

namespace reference {
namespace {

std::size_t u(int i) { return static_cast<std::size_t>(i); }

Vec3 down() { return Vec3(0.0, 0.0, 1.0); }  // gravity direction: z points down

}  // namespace

Vec3 radial(const RobotParams& p, int arm) {
  const double th = p.geometry.arm_azimuth_rad[u(arm)];
  return Vec3(std::cos(th), std::sin(th), 0.0);
}

Vec3 elbow(const RobotParams& p, int arm, double alpha_rad) {
  const double la = p.geometry.arm_length_m;
  return (p.geometry.base_radius_m + la * std::cos(alpha_rad)) * radial(p, arm) + la * std::sin(alpha_rad) * down();
}

Vec3 elbow_tangent(const RobotParams& p, int arm, double alpha_rad) {
  const double la = p.geometry.arm_length_m;
  return -la * std::sin(alpha_rad) * radial(p, arm) + la * std::cos(alpha_rad) * down();
}

Vec3 elbow_curvature(const RobotParams& p, int arm, double alpha_rad) {
  const double la = p.geometry.arm_length_m;
  return -la * std::cos(alpha_rad) * radial(p, arm) - la * std::sin(alpha_rad) * down();
}

Vec3 platform_joint(const RobotParams& p, int arm, const Vec3& p_m) {
  return p_m + p.geometry.platform_radius_m * radial(p, arm);
}

ArmRoots arm_roots(const RobotParams& p, int arm, const Vec3& p_m) {
  const double la = p.geometry.arm_length_m;
  const double lb = p.geometry.forearm_length_m;
  const Vec3 w = radial(p, arm);
  const Vec3 c = platform_joint(p, arm, p_m);
  const Vec3 motor = p.geometry.base_radius_m * w;
  const Vec3 rel = c - motor;
  const double a = rel.dot(w);                          // along the arm's half-plane
  const double z = rel.z();                             // depth
  const double n2 = rel.squaredNorm() - a * a - z * z;  // squared offset normal to the plane
  // |C - B|^2 = L_b^2 with B - motor = L_a (cos, 0, sin) in (radial, normal, down):
  //   a cos + z sin = k
  const double k = (a * a + z * z + n2 + la * la - lb * lb) / (2.0 * la);
  ArmRoots r;
  r.discriminant = z * z + a * a - k * k;
  if (r.discriminant < 0.0) return r;
  r.reachable = true;
  // (k + a) t^2 - 2 z t + (k - a) = 0, in the cancellation-free form.
  const double qa = k + a;
  const double qb = -2.0 * z;
  const double qc = k - a;
  const double sq = 2.0 * std::sqrt(r.discriminant);
  const double q = -0.5 * (qb + (qb >= 0.0 ? sq : -sq));
  double t1 = 0.0;
  double t2 = 0.0;
  if (std::fabs(qa) > 1e-14) {
    t1 = q / qa;
    t2 = qc / q;
  } else {  // one root at t = infinity (alpha = pi)
    t1 = qc / q;
    t2 = 1e300;
  }
  const double a1 = 2.0 * std::atan(t1);
  const double a2 = 2.0 * std::atan(t2);
  const bool first_out = std::cos(a1) >= std::cos(a2);
  r.alpha_out_rad = first_out ? a1 : a2;
  r.alpha_in_rad = first_out ? a2 : a1;
  return r;
}

bool solve_state(const RobotParams& p, const Vec3& p_m, const Vec3& v_m_s, const Vec3& a_m_s2, State& out) {
  out.p_m = p_m;
  out.v_m_s = v_m_s;
  out.a_m_s2 = a_m_s2;
  for (int i = 0; i < 3; ++i) {
    const ArmRoots r = arm_roots(p, i, p_m);
    if (!r.reachable) return false;
    const double al = r.alpha_out_rad;
    const Vec3 d = platform_joint(p, i, p_m) - elbow(p, i, al);
    const Vec3 e = elbow_tangent(p, i, al);
    const Vec3 e2 = elbow_curvature(p, i, al);
    // Rigid forearm: d.(v_C - e w) = 0 gives w; its derivative
    // |v_C - v_B|^2 + d.(a_C - e w' - e2 w^2) = 0 gives w'.
    const double w = d.dot(v_m_s) / d.dot(e);
    const Vec3 rel_v = v_m_s - e * w;
    const double wd = (rel_v.squaredNorm() + d.dot(a_m_s2 - e2 * (w * w))) / d.dot(e);
    out.alpha_rad[i] = al;
    out.alpha_dot_rad_s[i] = w;
    out.alpha_ddot_rad_s2[i] = wd;
    out.d[u(i)] = d;
    out.e[u(i)] = e;
    out.e2[u(i)] = e2;
    out.v_elbow[u(i)] = e * w;
    out.a_elbow[u(i)] = e * wd + e2 * (w * w);
  }
  return true;
}

Mat3 jacobian(const State& s) {
  Mat3 rows;
  Mat3 rhs = Mat3::Zero();
  for (int i = 0; i < 3; ++i) {
    rows.row(i) = s.d[u(i)].transpose();
    rhs(i, i) = s.d[u(i)].dot(s.e[u(i)]);
  }
  return rows.fullPivLu().solve(rhs);
}

ForearmMasses forearm_masses(const RobotParams& p, DynamicsModel model) {
  const double mb = p.inertia.forearm_mass_kg;
  ForearmMasses f;
  switch (model) {
    case DynamicsModel::kFull: {
      // 3-point Gauss-Legendre on [0, 1].
      const double h = 0.5 * std::sqrt(3.0 / 5.0);
      f.points[0] = {0.5 - h, mb * 5.0 / 18.0};
      f.points[1] = {0.5, mb * 8.0 / 18.0};
      f.points[2] = {0.5 + h, mb * 5.0 / 18.0};
      f.count = 3;
      break;
    }
    case DynamicsModel::kLumped:
      f.points[0] = {0.0, 0.5 * mb};
      f.points[1] = {1.0, 0.5 * mb};
      f.count = 2;
      break;
    case DynamicsModel::kMassless: f.count = 0; break;
  }
  return f;
}

Vec3 virtual_power_torques(const RobotParams& p, DynamicsModel model, const State& s) {
  const robotenis::Inertia& in = p.inertia;
  const double g = in.gravity_mps2;
  const double la = p.geometry.arm_length_m;
  const Mat3 jac = jacobian(s);
  const ForearmMasses fm = forearm_masses(p, model);
  Vec3 tau = Vec3::Zero();
  for (int k = 0; k < 3; ++k) {
    // Virtual motion: unit rate of arm k, the others still.
    const Vec3 dp = jac.col(k);
    double power = 0.0;
    // Arm k: rotation about a fixed axis, weight at L_a / 2.
    power += in.arm_motor_inertia_kgm2 * s.alpha_ddot_rad_s2[k];
    power -= 0.5 * in.arm_mass_kg * g * la * std::cos(s.alpha_rad[k]);
    // Platform.
    power += in.platform_mass_kg * (s.a_m_s2 - g * down()).dot(dp);
    // Forearms.
    for (int i = 0; i < 3; ++i) {
      const Vec3 dv_b = i == k ? s.e[u(i)] : Vec3::Zero();
      for (int q = 0; q < fm.count; ++q) {
        const MassPoint& mp = fm.points[u(q)];
        const Vec3 acc = (1.0 - mp.s) * s.a_elbow[u(i)] + mp.s * s.a_m_s2;
        const Vec3 dv = (1.0 - mp.s) * dv_b + mp.s * dp;
        power += mp.mass_kg * (acc - g * down()).dot(dv);
      }
    }
    tau[k] = power;
  }
  return tau;
}

namespace {

Vec3 rod_load(const RobotParams& p, DynamicsModel model, const State& s, int arm, bool at_platform) {
  const double g = p.inertia.gravity_mps2;
  const ForearmMasses fm = forearm_masses(p, model);
  Vec3 q_load = Vec3::Zero();
  for (int q = 0; q < fm.count; ++q) {
    const MassPoint& mp = fm.points[u(q)];
    const Vec3 acc = (1.0 - mp.s) * s.a_elbow[u(arm)] + mp.s * s.a_m_s2;
    const double share = at_platform ? mp.s : 1.0 - mp.s;
    q_load += mp.mass_kg * share * (acc - g * down());
  }
  return q_load;
}

}  // namespace

Vec3 rod_load_at_elbow(const RobotParams& p, DynamicsModel model, const State& s, int arm) {
  return rod_load(p, model, s, arm, false);
}

Vec3 rod_load_at_platform(const RobotParams& p, DynamicsModel model, const State& s, int arm) {
  return rod_load(p, model, s, arm, true);
}

double kinetic_energy(const RobotParams& p, DynamicsModel model, const State& s) {
  const robotenis::Inertia& in = p.inertia;
  const double mb = in.forearm_mass_kg;
  double t = 0.5 * in.platform_mass_kg * s.v_m_s.squaredNorm();
  for (int i = 0; i < 3; ++i) {
    const double w = s.alpha_dot_rad_s[i];
    t += 0.5 * in.arm_motor_inertia_kgm2 * w * w;
    const Vec3& vb = s.v_elbow[u(i)];
    const Vec3& vc = s.v_m_s;
    switch (model) {
      case DynamicsModel::kFull: t += mb / 6.0 * (vb.squaredNorm() + vb.dot(vc) + vc.squaredNorm()); break;
      case DynamicsModel::kLumped: t += mb / 4.0 * (vb.squaredNorm() + vc.squaredNorm()); break;
      case DynamicsModel::kMassless: break;
    }
  }
  return t;
}

double potential_energy(const RobotParams& p, DynamicsModel model, const State& s) {
  const robotenis::Inertia& in = p.inertia;
  const double g = in.gravity_mps2;
  const double la = p.geometry.arm_length_m;
  const double mb = model == DynamicsModel::kMassless ? 0.0 : in.forearm_mass_kg;
  const double z = s.p_m.z();
  double v = -in.platform_mass_kg * g * z;
  for (int i = 0; i < 3; ++i) {
    const double sa = std::sin(s.alpha_rad[i]);
    v += -0.5 * in.arm_mass_kg * g * la * sa - 0.5 * mb * g * (z + la * sa);
  }
  return v;
}

}  // namespace reference
