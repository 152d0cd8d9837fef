// Tests of the host simulation's plant against physical laws and against
// derivations written here independently of the plant's formulation:
// energy conservation, power balance, static equilibrium by virtual work,
// drive saturation, encoder quantisation, mass scaling, determinism.
#include <Eigen/Dense>
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <vector>

#include "host_sim/plant.hpp"

#include <CppUTest/TestHarness.h>

using robotenis::Error;
using robotenis::kNumArms;
using robotenis::Result;
using robotenis::RobotParams;
using robotenis::Status;
using robotenis::host_sim::DriveInput;
using robotenis::host_sim::Plant;
using robotenis::host_sim::PlantOptions;
using robotenis::host_sim::PlantTruth;
using robotenis::host_sim::Vec3;

namespace {

constexpr double kTwoPi = 2.0 * robotenis::kPi;

std::size_t ix(int i) { return static_cast<std::size_t>(i); }

// ---- Independent model pieces, written from SPEC sections 2-4 ----------

struct ArmGeom {
  Vec3 b, c, e;  // elbow, platform joint, ∂B/∂α
};

ArmGeom arm_geom(const RobotParams& rp, int i, const Vec3& p, double alpha) {
  const double th = rp.geometry.arm_azimuth_rad[ix(i)];
  const double la = rp.geometry.arm_length_m;
  const double rb = rp.geometry.base_radius_m + la * std::cos(alpha);
  ArmGeom g;
  g.b = Vec3(rb * std::cos(th), rb * std::sin(th), la * std::sin(alpha));
  g.c = p + rp.geometry.platform_radius_m * Vec3(std::cos(th), std::sin(th), 0.0);
  g.e = Vec3(-la * std::sin(alpha) * std::cos(th), -la * std::sin(alpha) * std::sin(th), la * std::cos(alpha));
  return g;
}

// Elbow-out IK by the half-angle substitution t = tan(α/2): the loop
// equation u cos α + z sin α = K becomes (K + u) t² − 2 z t + (K − u) = 0.
std::array<double, kNumArms> ik_half_angle(const RobotParams& rp, const Vec3& p) {
  const double la = rp.geometry.arm_length_m;
  const double lb = rp.geometry.forearm_length_m;
  const double dr = rp.geometry.base_radius_m - rp.geometry.platform_radius_m;
  std::array<double, kNumArms> a{};
  for (int i = 0; i < kNumArms; ++i) {
    const double th = rp.geometry.arm_azimuth_rad[ix(i)];
    const double u = p.x() * std::cos(th) + p.y() * std::sin(th) - dr;
    const double w = -p.x() * std::sin(th) + p.y() * std::cos(th);
    const double z = p.z();
    const double k = (u * u + w * w + z * z + la * la - lb * lb) / (2.0 * la);
    const double disc = std::sqrt(z * z + u * u - k * k);
    const double a1 = 2.0 * std::atan((z + disc) / (k + u));
    const double a2 = 2.0 * std::atan((z - disc) / (k + u));
    a[ix(i)] = std::cos(a1) > std::cos(a2) ? a1 : a2;  // elbow out: larger R + L_a cos α
  }
  return a;
}

struct Energy {
  double kinetic = 0.0, potential = 0.0;
  double total() const { return kinetic + potential; }
};

// T and V with the forearm's kinetic energy by Simpson's rule (exact for the
// quadratic integrand), masses scaled by `f`.
Energy energy_parts(const RobotParams& rp, const PlantTruth& t, double f) {
  const double g = rp.inertia.gravity_mps2;
  const double ma = f * rp.inertia.arm_mass_kg, it = f * rp.inertia.arm_motor_inertia_kgm2;
  const double mb = f * rp.inertia.forearm_mass_kg, mc = f * rp.inertia.platform_mass_kg;
  const double la = rp.geometry.arm_length_m;
  Energy e;
  e.kinetic = 0.5 * mc * t.v_mps.squaredNorm();
  e.potential = -mc * g * t.p_m.z();
  for (int i = 0; i < kNumArms; ++i) {
    const double a = t.alpha_rad[ix(i)];
    const double ad = t.alpha_dot_rad_s[ix(i)];
    const ArmGeom ag = arm_geom(rp, i, t.p_m, a);
    const Vec3 vb = ag.e * ad;
    const Vec3 vc = t.v_mps;
    const Vec3 vm = 0.5 * (vb + vc);
    const double mean_v2 = (vb.squaredNorm() + 4.0 * vm.squaredNorm() + vc.squaredNorm()) / 6.0;
    e.kinetic += 0.5 * it * ad * ad + 0.5 * mb * mean_v2;
    // Heights are −z: the arm's centre at L_a/2, the rod's at its middle.
    e.potential -= ma * g * 0.5 * la * std::sin(a);
    e.potential -= mb * g * 0.5 * (ag.b.z() + ag.c.z());
  }
  return e;
}

double energy_simpson(const RobotParams& rp, const PlantTruth& t, double f) { return energy_parts(rp, t, f).total(); }

double residual(const RobotParams& rp, const PlantTruth& t) {
  double r = 0.0;
  for (int i = 0; i < kNumArms; ++i) {
    const ArmGeom ag = arm_geom(rp, i, t.p_m, t.alpha_rad[ix(i)]);
    r = std::max(r, std::fabs((ag.c - ag.b).norm() - rp.geometry.forearm_length_m));
  }
  return r;
}

// Smallest eigenvalue of G Gᵀ, G the constraint Jacobian with rows
// [d_iᵀ, −d_i·e_i at α_i] / L_b: zero at a singularity of the formulation.
double min_eig_ggt(const RobotParams& rp, const PlantTruth& t) {
  Eigen::Matrix<double, 3, 6> g = Eigen::Matrix<double, 3, 6>::Zero();
  for (int i = 0; i < kNumArms; ++i) {
    const ArmGeom ag = arm_geom(rp, i, t.p_m, t.alpha_rad[ix(i)]);
    const Vec3 d = ag.c - ag.b;
    g.block<1, 3>(i, 0) = d.transpose() / rp.geometry.forearm_length_m;
    g(i, 3 + i) = -d.dot(ag.e) / rp.geometry.forearm_length_m;
  }
  const Eigen::Matrix3d ggt = g * g.transpose();
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es(ggt, Eigen::EigenvaluesOnly);
  return es.eigenvalues()(0);
}

// Static joint torques by virtual work: τ·δα = δV for every admissible
// displacement, δα = J δp with J_i = d_iᵀ / (d_i·e_i), so
// τ = ∂V/∂α + J⁻ᵀ ∂V/∂p.
std::array<double, kNumArms> static_torque(const RobotParams& rp, const Vec3& p) {
  const double g = rp.inertia.gravity_mps2;
  const double la = rp.geometry.arm_length_m;
  const auto alpha = ik_half_angle(rp, p);
  Eigen::Matrix3d j;
  Vec3 v_alpha;
  for (int i = 0; i < kNumArms; ++i) {
    const ArmGeom ag = arm_geom(rp, i, p, alpha[ix(i)]);
    const Vec3 d = ag.c - ag.b;
    j.row(i) = d.transpose() / d.dot(ag.e);
    // V_a = −½ m_a g L_a sin α, forearm share −½ m_b g L_a sin α
    v_alpha(i) = -0.5 * (rp.inertia.arm_mass_kg + rp.inertia.forearm_mass_kg) * g * la * std::cos(alpha[ix(i)]);
  }
  // V_c = −m_c g z, forearm shares −½ m_b g z each.
  const Vec3 v_p(0.0, 0.0, -(rp.inertia.platform_mass_kg + 1.5 * rp.inertia.forearm_mass_kg) * g);
  const Vec3 tau = v_alpha + j.transpose().fullPivLu().solve(v_p);
  return {tau(0), tau(1), tau(2)};
}

DriveInput drives(double r1, double r2, double r3, bool on = true) {
  DriveInput in;
  in.velocity_ref_rad_s = {r1, r2, r3};
  in.enabled = {on, on, on};
  return in;
}

}  // namespace

TEST_GROUP(Plant){};

TEST(Plant, ResetUsesElbowOutBranchWithConsistentVelocity) {
  Plant plant;
  const RobotParams rp;
  const Vec3 p(0.12, -0.2, 0.82);
  const Vec3 v(0.4, 0.3, -0.7);
  CHECK(plant.reset(p, v).status() == Status::kOk);
  const PlantTruth& t = plant.truth();
  const auto a = ik_half_angle(rp, p);
  for (int i = 0; i < kNumArms; ++i) {
    DOUBLES_EQUAL(a[ix(i)], t.alpha_rad[ix(i)], 1e-12);
    // Velocity consistent with the rigid forearm: d·(v_C − v_B) = 0.
    const ArmGeom ag = arm_geom(rp, i, t.p_m, t.alpha_rad[ix(i)]);
    DOUBLES_EQUAL(0.0, (ag.c - ag.b).dot(t.v_mps - ag.e * t.alpha_dot_rad_s[ix(i)]), 1e-12);
  }
  CHECK(residual(rp, t) < 1e-12);
  CHECK(plant.constraint_residual_m() < 1e-12);
  CHECK((t.v_mps - v).norm() < 1e-12);
}

TEST(Plant, RejectsBadOptionsAndUnreachablePoints) {
  Plant plant;
  PlantOptions o;
  o.mass_scale = 0.0;
  Error e = plant.configure(RobotParams{}, o);
  CHECK(e.code == Status::kInvalidArgument);
  STRCMP_CONTAINS("mass_scale", e.what);
  o = PlantOptions{};
  o.substeps = 0;
  e = plant.configure(RobotParams{}, o);
  CHECK(e.code == Status::kInvalidArgument);
  STRCMP_CONTAINS("substeps", e.what);
  o = PlantOptions{};
  o.friction_coulomb_Nm = std::nan("");
  CHECK(plant.configure(RobotParams{}, o).status() == Status::kInvalidArgument);
  CHECK(plant.configure(RobotParams{}, PlantOptions{}).status() == Status::kOk);
  e = plant.reset(Vec3(0.0, 0.0, 1.5));
  CHECK(e.code == Status::kUnreachable);
  CHECK(plant.reset(Vec3(0.0, std::nan(""), 0.7)).status() == Status::kInvalidArgument);
  CHECK(plant.set_drive_input(drives(0.0, std::nan(""), 0.0)) == Status::kInvalidArgument);
  CHECK(plant.set_external_torque_Nm({0.0, 0.0, HUGE_VAL}) == Status::kInvalidArgument);
}

TEST(Plant, AugmentedSolverMatchesDenseLu) {
  // Random systems with the plant's zero pattern (diagonal arm blocks).
  Eigen::Matrix<double, 6, 6> m = Eigen::Matrix<double, 6, 6>::Zero();
  Eigen::Matrix<double, 3, 6> g = Eigen::Matrix<double, 3, 6>::Zero();
  std::srand(7);
  for (int trial = 0; trial < 20; ++trial) {
    const Eigen::Matrix3d a = Eigen::Matrix3d::Random();
    m.topLeftCorner<3, 3>() = a * a.transpose() + 3.0 * Eigen::Matrix3d::Identity();
    for (int i = 0; i < 3; ++i) {
      const Vec3 b = 0.3 * Vec3::Random();
      m.block<3, 1>(0, 3 + i) = b;
      m.block<1, 3>(3 + i, 0) = b.transpose();
      m(3 + i, 3 + i) = 1.0 + std::fabs(Vec3::Random()(0));
      g.block<1, 3>(i, 0) = Vec3::Random().transpose();
      g(i, 3 + i) = Vec3::Random()(0);
    }
    const Eigen::Matrix<double, 6, 1> r = Eigen::Matrix<double, 6, 1>::Random();
    const Vec3 gamma = Vec3::Random();
    Eigen::Matrix<double, 9, 9> k = Eigen::Matrix<double, 9, 9>::Zero();
    k.topLeftCorner<6, 6>() = m;
    k.topRightCorner<6, 3>() = g.transpose();
    k.bottomLeftCorner<3, 6>() = g;
    Eigen::Matrix<double, 9, 1> rhs;
    rhs << r, gamma;
    const Eigen::Matrix<double, 9, 1> ref = k.partialPivLu().solve(rhs);
    Eigen::Matrix<double, 6, 1> qdd;
    Vec3 mu;
    CHECK(robotenis::host_sim::solve_augmented(m, g, r, gamma, qdd, mu));
    CHECK((qdd - ref.head<6>()).norm() < 1e-10 * (1.0 + ref.norm()));
    CHECK((mu - ref.tail<3>()).norm() < 1e-10 * (1.0 + ref.norm()));
  }
  // A rank-deficient G (two identical constraints) is refused.
  g.row(1) = g.row(0);
  g(1, 4) = 0.0;
  g(0, 3) = 0.0;
  g.block<1, 3>(1, 0) = g.block<1, 3>(0, 0);
  Eigen::Matrix<double, 6, 1> qdd;
  Vec3 mu;
  CHECK_FALSE(robotenis::host_sim::solve_augmented(m, g, Eigen::Matrix<double, 6, 1>::Ones(), Vec3::Ones(), qdd, mu));
}

// Gravity on, drives disabled, no friction: from the workspace centre with a
// platform velocity the free robot falls and swings for 2 s, far outside the
// joint range and through elbow-flip poses (d·e = 0), which are regular for
// the redundant formulation; the test checks that G keeps full rank.
TEST(Plant, FreeMotionWithGravityConservesEnergy) {
  Plant plant;
  const RobotParams rp;
  CHECK(plant.reset(Vec3(0.0, 0.0, 0.75), Vec3(0.5, -0.3, -1.0)).status() == Status::kOk);
  const double e0 = energy_simpson(rp, plant.truth(), 1.0);
  DOUBLES_EQUAL(e0, plant.energy_J(), 1e-12 * std::fabs(e0));
  double max_drift = 0.0, max_res = 0.0, t_max = 0.0, min_eig = 1e9, z_max = 0.0;
  for (int k = 0; k < 2000; ++k) {
    plant.tick();
    const PlantTruth& t = plant.truth();
    const double e = energy_simpson(rp, t, 1.0);
    max_drift = std::max(max_drift, std::fabs(e - e0));
    max_res = std::max(max_res, residual(rp, t));
    min_eig = std::min(min_eig, min_eig_ggt(rp, t));
    z_max = std::max(z_max, t.p_m.z());
    t_max = std::max(t_max, energy_parts(rp, t, 1.0).kinetic);  // the energy exchanged
  }
  CHECK(z_max > 1.1);  // it did fall: the test exercises large motions
  CHECK(t_max > 5.0);
  CHECK(max_drift < 1e-6 * std::fabs(e0));
  CHECK(max_drift < 1e-6 * t_max);
  CHECK(max_res < 1e-9);
  CHECK(min_eig > 1e-3);
  LONGS_EQUAL(0, plant.stats().singular_steps);
}

// Gravity off: a slow coast that stays inside the workspace, clear of every
// singular pose; kinetic energy alone must be conserved.
TEST(Plant, FreeCoastWithoutGravityConservesKineticEnergy) {
  Plant plant;
  RobotParams rp;
  rp.inertia.gravity_mps2 = 0.0;
  CHECK(plant.configure(rp, PlantOptions{}).status() == Status::kOk);
  CHECK(plant.reset(Vec3(0.0, 0.0, 0.75), Vec3(0.1, -0.05, 0.08)).status() == Status::kOk);
  const double e0 = energy_simpson(rp, plant.truth(), 1.0);
  double max_drift = 0.0, max_res = 0.0, min_de = 1e9;
  for (int k = 0; k < 2000; ++k) {
    plant.tick();
    const PlantTruth& t = plant.truth();
    max_drift = std::max(max_drift, std::fabs(energy_simpson(rp, t, 1.0) - e0));
    max_res = std::max(max_res, residual(rp, t));
    for (int i = 0; i < kNumArms; ++i) {
      const ArmGeom ag = arm_geom(rp, i, t.p_m, t.alpha_rad[ix(i)]);
      min_de = std::min(min_de, (ag.c - ag.b).dot(ag.e) / (0.4 * 0.8));
    }
  }
  CHECK(std::fabs(plant.truth().p_m.z() - 0.75) > 0.05);  // it moved
  CHECK(min_de > 0.3);                                    // clear of singular poses
  CHECK(max_drift < 1e-6 * e0);
  CHECK(max_res < 1e-9);
}

// dE/dt = Σ τ α̇ − friction power. Drives on with time-varying references,
// friction on, an external torque on arm 3.
TEST(Plant, PowerBalanceWithDrivesAndFriction) {
  Plant plant;
  const RobotParams rp;
  PlantOptions o;
  o.friction_viscous_Nms_per_rad = 0.4;
  o.friction_coulomb_Nm = 0.8;
  CHECK(plant.configure(rp, o).status() == Status::kOk);
  CHECK(plant.reset(Vec3(0.05, 0.0, 0.75)).status() == Status::kOk);
  CHECK(plant.set_external_torque_Nm({0.0, 0.0, 1.5}) == Status::kOk);
  const auto hold = static_torque(rp, Vec3(0.05, 0.0, 0.75));
  const double kv = rp.drive.velocity_gain_Nms_per_rad;
  const double dt = rp.control_period_s;
  const double e0 = energy_simpson(rp, plant.truth(), 1.0);
  double w_trap = 0.0, w_abs = 0.0;
  const auto net_power = [&](const PlantTruth& t) {
    double pw = 0.0;
    for (int i = 0; i < kNumArms; ++i) {
      const double ad = t.alpha_dot_rad_s[ix(i)];
      const double tau_f =
          o.friction_viscous_Nms_per_rad * ad + o.friction_coulomb_Nm * std::tanh(ad / o.coulomb_smoothing_rad_s);
      const double tau_x = i == 2 ? 1.5 : 0.0;
      pw += (t.drive_torque_Nm[ix(i)] + tau_x - tau_f) * ad;
    }
    return pw;
  };
  for (int k = 0; k < 800; ++k) {
    const double t = k * dt;
    // Hold against gravity plus a smooth excitation of a few hertz.
    CHECK(plant.set_drive_input(drives(hold[0] / kv + 1.2 * std::sin(9.0 * t), hold[1] / kv + 0.8 * std::sin(14.0 * t),
                                       hold[2] / kv - 1.0 * std::sin(6.0 * t))) == Status::kOk);
    plant.evaluate_now();  // torques at the start of the tick, with this tick's input
    const double p0 = net_power(plant.truth());
    plant.tick();
    const double p1 = net_power(plant.truth());
    w_trap += 0.5 * (p0 + p1) * dt;
    w_abs += 0.5 * (std::fabs(p0) + std::fabs(p1)) * dt;
  }
  const double de = energy_simpson(rp, plant.truth(), 1.0) - e0;
  // The excitation does real work and friction takes some.
  CHECK(w_abs > 1.0);
  CHECK(plant.friction_work_J() > 0.05);
  // (1) Against the plant's own work integrals, integrated with the state by
  // the same RK4: the difference is integration error only (~1e-9 relative).
  const double w_plant = plant.drive_work_J() + plant.external_work_J() - plant.friction_work_J();
  CHECK(std::fabs(de - w_plant) < 1e-6 * w_abs);
  // (2) Against the trapezoidal rule over the 1 ms samples taken here: its
  // error is about (ω dt)²/12 relative for content at ω; the fastest content
  // is the servo pole K_V / I ≈ 30 / 0.1 = 300 rad/s at the transients, so
  // (0.3)²/12 ≈ 8e-3 of the work at most, much less for the 6-14 rad/s
  // excitation. A wrong velocity-product or friction term is an O(1) error.
  CHECK(std::fabs(de - w_trap) < 1e-2 * w_abs);
  CHECK(plant.stats().max_constraint_drift_m < 1e-9);
}

// Static equilibrium: the robot stays put under the torques derived by
// virtual work, and only under them.
TEST(Plant, StaticTorqueFromVirtualWorkHoldsThePlatform) {
  const RobotParams rp;
  const double kv = rp.drive.velocity_gain_Nms_per_rad;
  const std::array<Vec3, 4> points{Vec3(0.0, 0.0, 0.75), Vec3(0.2, -0.1, 0.65), Vec3(-0.25, 0.2, 0.88),
                                   Vec3(0.1, 0.28, 0.7)};
  for (const Vec3& p : points) {
    const auto tau = static_torque(rp, p);
    Plant plant;
    CHECK(plant.reset(p).status() == Status::kOk);
    // At rest the servo torque is K_V · α̇_ref exactly.
    CHECK(plant.set_drive_input(drives(tau[0] / kv, tau[1] / kv, tau[2] / kv)) == Status::kOk);
    plant.evaluate_now();
    CHECK(plant.truth().a_mps2.norm() < 1e-9);
    for (int i = 0; i < kNumArms; ++i) DOUBLES_EQUAL(tau[ix(i)], plant.truth().drive_torque_Nm[ix(i)], 1e-12);
    for (int k = 0; k < 300; ++k) plant.tick();
    CHECK((plant.truth().p_m - p).norm() < 1e-9);

    // 1 % less torque on one arm: the platform accelerates away.
    for (int arm = 0; arm < kNumArms; ++arm) {
      std::array<double, kNumArms> off = tau;
      off[ix(arm)] *= 0.99;
      CHECK(plant.reset(p).status() == Status::kOk);
      CHECK(plant.set_drive_input(drives(off[0] / kv, off[1] / kv, off[2] / kv)) == Status::kOk);
      plant.evaluate_now();
      CHECK(plant.truth().a_mps2.norm() > 0.01);
    }
  }
}

TEST(Plant, TorqueSaturationIsCountedPerDrive) {
  const RobotParams rp;
  Plant a;
  Plant b;
  CHECK(a.reset(Vec3(0.0, 0.0, 0.75)).status() == Status::kOk);
  CHECK(b.reset(Vec3(0.0, 0.0, 0.75)).status() == Status::kOk);
  // Arm 1 asked for 20 rad/s (clamped to 15: K_V·15 = 450 N·m > 150 N·m);
  // arms 2, 3 hold still with small references.
  CHECK(a.set_drive_input(drives(20.0, 0.0, 0.0)) == Status::kOk);
  CHECK(b.set_drive_input(drives(rp.drive.velocity_limit_rad_s, 0.0, 0.0)) == Status::kOk);
  std::uint64_t saturated_at_end = 0;
  for (int k = 0; k < 40; ++k) {
    a.tick();
    b.tick();
    const double tau = a.truth().drive_torque_Nm[0];
    CHECK(std::fabs(tau) <= rp.drive.torque_limit_Nm);
    if (tau == rp.drive.torque_limit_Nm) ++saturated_at_end;
  }
  const auto& s = a.stats();
  // The arm accelerates at the limit until K_V (15 − α̇) < 150, α̇ > 10 rad/s.
  CHECK(saturated_at_end > 5);
  CHECK(saturated_at_end < 40);
  // Every tick that ended saturated counts, plus at most the one in which
  // saturation ended.
  CHECK(s.torque_saturated_ticks[0] >= saturated_at_end);
  CHECK(s.torque_saturated_ticks[0] <= saturated_at_end + 1);
  CHECK(s.torque_saturated_substeps[0] >= 10 * saturated_at_end);
  CHECK(s.torque_saturated_substeps[0] <= 10 * (saturated_at_end + 1));
  LONGS_EQUAL(0, s.torque_saturated_ticks[1]);
  LONGS_EQUAL(0, s.torque_saturated_ticks[2]);
  LONGS_EQUAL(40, s.velocity_ref_clamped_ticks[0]);
  LONGS_EQUAL(0, s.velocity_ref_clamped_ticks[1]);
  LONGS_EQUAL(0, b.stats().velocity_ref_clamped_ticks[0]);
  // Clamping 20 → 15 rad/s: the same motion as asking 15 rad/s.
  CHECK(a.truth().alpha_rad == b.truth().alpha_rad);
  CHECK(a.truth().alpha_dot_rad_s[0] > 10.0);
}

TEST(Plant, DisabledDrivesProduceNoTorque) {
  Plant a;
  Plant b;
  CHECK(a.reset(Vec3(0.1, 0.0, 0.7)).status() == Status::kOk);
  CHECK(b.reset(Vec3(0.1, 0.0, 0.7)).status() == Status::kOk);
  CHECK(a.set_drive_input(drives(5.0, -3.0, 2.0, false)) == Status::kOk);
  for (int k = 0; k < 50; ++k) {
    a.tick();
    b.tick();
    for (int i = 0; i < kNumArms; ++i) DOUBLES_EQUAL(0.0, a.truth().drive_torque_Nm[ix(i)], 0.0);
  }
  CHECK(a.truth().alpha_rad == b.truth().alpha_rad);
  DOUBLES_EQUAL(0.0, a.drive_work_J(), 0.0);
}

TEST(Plant, EncoderQuantisesToOneMotorCount) {
  const RobotParams rp;
  Plant plant;
  const double step = kTwoPi / (131072.0 * 10.0);
  DOUBLES_EQUAL(step, plant.encoder_step_rad(), 1e-18);
  double max_err = 0.0;
  std::vector<double> seen;
  // Sweep the platform in z by 0.2 µm: α changes by a fraction of a count.
  for (int k = 0; k < 400; ++k) {
    CHECK(plant.reset(Vec3(0.0, 0.0, 0.75 + 2e-7 * k)).status() == Status::kOk);
    for (int i = 0; i < kNumArms; ++i) {
      const double m = plant.measured_joint_rad()[ix(i)];
      const double n = m / step;
      DOUBLES_EQUAL(std::round(n), n, 1e-6);  // a whole number of counts
      DOUBLES_EQUAL(static_cast<double>(plant.encoder_counts()[ix(i)]), n, 1e-6);
      max_err = std::max(max_err, std::fabs(m - plant.truth().alpha_rad[ix(i)]));
    }
    seen.push_back(plant.measured_joint_rad()[0]);
  }
  CHECK(max_err <= 0.5 * step * (1.0 + 1e-9));
  CHECK(max_err > 0.4 * step);  // uniform rounding error reaches almost half a count
  // Successive distinct readings differ by exactly one count.
  int changes = 0;
  for (std::size_t k = 1; k < seen.size(); ++k) {
    const double d = seen[k] - seen[k - 1];
    if (d != 0.0) {
      ++changes;
      DOUBLES_EQUAL(step, std::fabs(d), 1e-3 * step);
    }
  }
  CHECK(changes > 3);

  // Noise of ±3 counts: within 3.5 counts, deterministic per seed.
  PlantOptions o;
  o.encoder_noise_counts = 3.0;
  o.seed = 11;
  Plant n1, n2, n3;
  CHECK(n1.configure(rp, o).status() == Status::kOk);
  CHECK(n2.configure(rp, o).status() == Status::kOk);
  o.seed = 12;
  CHECK(n3.configure(rp, o).status() == Status::kOk);
  double max_noise = 0.0;
  bool differs = false;
  for (int k = 0; k < 200; ++k) {
    n1.tick();
    n2.tick();
    n3.tick();
    for (int i = 0; i < kNumArms; ++i) {
      max_noise = std::max(max_noise, std::fabs(n1.measured_joint_rad()[ix(i)] - n1.truth().alpha_rad[ix(i)]));
      CHECK(n1.encoder_counts()[ix(i)] == n2.encoder_counts()[ix(i)]);
      differs = differs || n1.encoder_counts()[ix(i)] != n3.encoder_counts()[ix(i)];
    }
  }
  CHECK(max_noise <= 3.5 * step * (1.0 + 1e-9));
  CHECK(max_noise > 2.5 * step);
  CHECK(differs);
}

TEST(Plant, MassScaleScalesTheResponse) {
  RobotParams rp;
  PlantOptions o;
  Plant nominal, heavy;
  // (1) Gravity alone, at rest, drives off: every force scales with the
  // masses, so the accelerations do not change (free-fall-like).
  o.mass_scale = 2.5;
  CHECK(heavy.configure(rp, o).status() == Status::kOk);
  CHECK(nominal.reset(Vec3(0.1, -0.1, 0.8)).status() == Status::kOk);
  CHECK(heavy.reset(Vec3(0.1, -0.1, 0.8)).status() == Status::kOk);
  CHECK(nominal.truth().a_mps2.norm() > 1.0);
  CHECK((heavy.truth().a_mps2 - nominal.truth().a_mps2).norm() < 1e-12 * nominal.truth().a_mps2.norm());
  DOUBLES_EQUAL(2.5 * energy_simpson(rp, nominal.truth(), 1.0), heavy.energy_J(), 1e-9);
  DOUBLES_EQUAL(energy_simpson(rp, heavy.truth(), 2.5), heavy.energy_J(), 1e-9);

  // (2) Gravity off, the same drive torques at rest: accelerations ∝ 1/F.
  rp.inertia.gravity_mps2 = 0.0;
  o.mass_scale = 1.0;
  CHECK(nominal.configure(rp, o).status() == Status::kOk);
  o.mass_scale = 2.0;
  CHECK(heavy.configure(rp, o).status() == Status::kOk);
  for (Plant* p : {&nominal, &heavy}) {
    CHECK(p->reset(Vec3(0.1, -0.1, 0.8)).status() == Status::kOk);
    CHECK(p->set_drive_input(drives(0.2, -0.1, 0.05)) == Status::kOk);
    p->evaluate_now();
  }
  const Vec3 a1 = nominal.truth().a_mps2;
  const Vec3 a2 = heavy.truth().a_mps2;
  CHECK(a1.norm() > 1.0);
  CHECK((a1 - 2.0 * a2).norm() < 1e-12 * a1.norm());
  for (int i = 0; i < kNumArms; ++i) {
    DOUBLES_EQUAL(nominal.truth().alpha_ddot_rad_s2[ix(i)], 2.0 * heavy.truth().alpha_ddot_rad_s2[ix(i)], 1e-9);
  }
}

TEST(Plant, TwoRunsAreIdenticalBitForBit) {
  PlantOptions o;
  o.encoder_noise_counts = 2.0;
  o.friction_coulomb_Nm = 0.5;
  o.friction_viscous_Nms_per_rad = 0.1;
  o.seed = 99;
  Plant a, b;
  CHECK(a.configure(RobotParams{}, o).status() == Status::kOk);
  CHECK(b.configure(RobotParams{}, o).status() == Status::kOk);
  for (int k = 0; k < 300; ++k) {
    const double t = 1e-3 * k;
    const DriveInput in = drives(-0.3 + std::sin(20.0 * t), -0.3 + std::cos(11.0 * t), -0.3);
    CHECK(a.set_drive_input(in) == Status::kOk);
    CHECK(b.set_drive_input(in) == Status::kOk);
    a.tick();
    b.tick();
    const PlantTruth& ta = a.truth();
    const PlantTruth& tb = b.truth();
    // Bit for bit, not by value: the determinism a replayed run relies on.
    // NOLINTBEGIN(bugprone-suspicious-memory-comparison)
    CHECK(std::memcmp(ta.p_m.data(), tb.p_m.data(), sizeof(double) * 3) == 0);
    CHECK(std::memcmp(ta.v_mps.data(), tb.v_mps.data(), sizeof(double) * 3) == 0);
    CHECK(std::memcmp(ta.a_mps2.data(), tb.a_mps2.data(), sizeof(double) * 3) == 0);
    CHECK(std::memcmp(ta.alpha_rad.data(), tb.alpha_rad.data(), sizeof(double) * 3) == 0);
    CHECK(std::memcmp(ta.alpha_dot_rad_s.data(), tb.alpha_dot_rad_s.data(), sizeof(double) * 3) == 0);
    CHECK(std::memcmp(ta.drive_torque_Nm.data(), tb.drive_torque_Nm.data(), sizeof(double) * 3) == 0);
    // NOLINTEND(bugprone-suspicious-memory-comparison)
    CHECK(a.encoder_counts() == b.encoder_counts());
  }
  CHECK(a.energy_J() == b.energy_J());
}

// ---- Drives and gears as they behave (PlantOptions::drive, ::gear) ---------

namespace {

// The gear spring's law, written from PlantOptions::gear's text.
double gear_spring(double k, double half_play, double x) {
  return half_play > 0.0 ? k * (x - half_play * std::tanh(x / half_play)) : k * x;
}

// Its stored energy by Simpson's rule on the law itself (not the closed form the plant uses).
double gear_energy_quadrature(double k, double half_play, double x) {
  constexpr int kIntervals = 400;
  const double h = x / kIntervals;
  double s = gear_spring(k, half_play, 0.0) + gear_spring(k, half_play, x);
  for (int j = 1; j < kIntervals; ++j) s += (j % 2 ? 4.0 : 2.0) * gear_spring(k, half_play, j * h);
  return s * h / 3.0;
}

// The deflection x that carries torque `tau` through the spring, by bisection.
double gear_deflection(double k, double half_play, double tau) {
  double lo = -1.0, hi = 1.0;
  for (int j = 0; j < 200; ++j) {
    const double mid = 0.5 * (lo + hi);
    (gear_spring(k, half_play, mid) < tau ? lo : hi) = mid;
  }
  return 0.5 * (lo + hi);
}

PlantOptions elastic_options() {
  PlantOptions o;
  o.drive.integral_gain_Nm_per_rad = 600.0;
  o.drive.current_lag_s = 250e-6;
  o.gear.stiffness_Nm_per_rad = 3.0e4;
  o.gear.damping_Nms_per_rad = 2.0;
  o.gear.backlash_rad = 6e-4;
  o.gear.motor_inertia_kgm2 = 0.02;
  return o;
}

}  // namespace

// T + V of the robot with the rotor on its own shaft, plus the spring, against
// the work the drives and external torques did and what friction and the gear's
// damper took: one law for every new element (PI, lag, spring, dead band, damper).
TEST(Plant, PowerBalanceWithElasticGearPiDriveAndCurrentLag) {
  const RobotParams rp;
  PlantOptions o = elastic_options();
  o.friction_viscous_Nms_per_rad = 0.3;
  o.friction_coulomb_Nm = 0.5;
  o.payload_kg = 0.2;
  Plant plant;
  CHECK(plant.configure(rp, o).status() == Status::kOk);
  CHECK(plant.elastic_gear());
  const Vec3 p0(0.05, -0.03, 0.75);
  CHECK(plant.reset(p0).status() == Status::kOk);
  CHECK(plant.set_external_torque_Nm({0.0, -1.0, 0.0}) == Status::kOk);
  // The arm without the rotor, the payload on the platform: the same formula as the rigid robot's.
  RobotParams arm_only = rp;
  arm_only.inertia.arm_motor_inertia_kgm2 -= o.gear.motor_inertia_kgm2;
  arm_only.inertia.platform_mass_kg += o.payload_kg;
  const double half_play = 0.5 * o.gear.backlash_rad;
  const auto energy = [&](const Plant& p) {
    const PlantTruth& t = p.truth();
    double e = energy_simpson(arm_only, t, 1.0);
    for (int i = 0; i < kNumArms; ++i) {
      e += 0.5 * o.gear.motor_inertia_kgm2 * t.motor_rad_s[ix(i)] * t.motor_rad_s[ix(i)];
      e += gear_energy_quadrature(o.gear.stiffness_Nm_per_rad, half_play, t.motor_rad[ix(i)] - t.alpha_rad[ix(i)]);
    }
    return e;
  };
  const double e0 = energy(plant);
  DOUBLES_EQUAL(e0, plant.energy_J(), 1e-9 * std::fabs(e0));
  double max_deflection = 0.0;
  for (int k = 0; k < 1500; ++k) {
    const double t = k * rp.control_period_s;
    CHECK(plant.set_drive_input(drives(0.8 * std::sin(7.0 * t), -0.6 * std::sin(11.0 * t), 0.5 * std::cos(5.0 * t))) ==
          Status::kOk);
    plant.tick();
    for (int i = 0; i < kNumArms; ++i) {
      max_deflection =
          std::max(max_deflection, std::fabs(plant.truth().motor_rad[ix(i)] - plant.truth().alpha_rad[ix(i)]));
    }
  }
  const double de = energy(plant) - e0;
  DOUBLES_EQUAL(energy(plant), plant.energy_J(), 1e-9 * std::fabs(e0));
  const double w =
      plant.drive_work_J() + plant.external_work_J() - plant.friction_work_J() - plant.gear_damping_work_J();
  const double scale = std::fabs(plant.drive_work_J()) + plant.friction_work_J() + plant.gear_damping_work_J();
  // Every term is at work: the gear winds through its play and its damper takes energy.
  CHECK(max_deflection > 2.0 * half_play);
  CHECK(plant.gear_damping_work_J() > 1e-4);
  CHECK(plant.friction_work_J() > 0.05);
  CHECK(scale > 0.5);
  // Integration error only (measured 1.7e-7 of the scale): a missing term is larger than 1e-4 of it
  // (the damper's work 2e-4, the spring's energy 2e-3, the rotor's kinetic energy more).
  CHECK(std::fabs(de - w) < 1e-6 * scale);
  CHECK(plant.stats().max_constraint_drift_m < 1e-9);
}

// A saturated demand reaches the arm through the current loop as 1 − e^(−t/T_c).
TEST(Plant, CurrentLoopLagsTheTorqueByItsTimeConstant) {
  const RobotParams rp;
  PlantOptions o;
  o.drive.current_lag_s = 400e-6;
  Plant lag, ideal;
  CHECK(lag.configure(rp, o).status() == Status::kOk);
  CHECK(ideal.configure(rp, PlantOptions{}).status() == Status::kOk);
  // 15 rad/s asked at rest: the demand K_V·15 = 450 N m is held at the 150 N m limit for several ticks.
  for (Plant* p : {&lag, &ideal}) {
    CHECK(p->set_drive_input(drives(15.0, 0.0, 0.0)) == Status::kOk);
    p->tick();
  }
  const double limit = rp.drive.torque_limit_Nm;
  // RK4 on τ̇ = (τ* − τ)/T_c multiplies the gap by R(z) = 1 + z + z²/2 + z³/6 + z⁴/24 a step, z = −h/T_c,
  // exactly (the demand is constant while saturated); against e^z its error is z⁵/120 a step.
  const double z = -1e-4 / 400e-6;
  const double r = 1.0 + z + z * z / 2.0 + z * z * z / 6.0 + z * z * z * z / 24.0;
  DOUBLES_EQUAL(limit * (1.0 - std::pow(r, 10)), lag.truth().drive_torque_Nm[0], 1e-12 * limit);
  DOUBLES_EQUAL(limit * (1.0 - std::exp(-1e-3 / 400e-6)), lag.truth().drive_torque_Nm[0], 1.2e-5 * limit);
  DOUBLES_EQUAL(limit, ideal.truth().drive_torque_Nm[0], 0.0);
  lag.tick();
  DOUBLES_EQUAL(limit * (1.0 - std::pow(r, 20)), lag.truth().drive_torque_Nm[0], 1e-12 * limit);
  // Off: no torque at once, and none stored for the next enable.
  CHECK(lag.set_drive_input(drives(15.0, 0.0, 0.0, false)) == Status::kOk);
  lag.tick();
  DOUBLES_EQUAL(0.0, lag.truth().drive_torque_Nm[0], 0.0);
  CHECK(lag.set_drive_input(drives(15.0, 0.0, 0.0)) == Status::kOk);
  lag.evaluate_now();
  DOUBLES_EQUAL(0.0, lag.truth().drive_torque_Nm[0], 0.0);
}

// At rest with a zero reference a P drive (eq. 10) lets gravity move the arm at
// −τ/K_V; the PI's integral takes the load instead and the robot stands still on
// the virtual-work torques, with the gear wound up by the spring law's deflection
// for that torque and the encoder reading the motor.
TEST(Plant, PiDriveHoldsTheLoadAndTheGearDeflectsByItsLaw) {
  RobotParams rp;
  PlantOptions o = elastic_options();
  o.payload_kg = 0.3;
  Plant plant;
  CHECK(plant.configure(rp, o).status() == Status::kOk);
  const Vec3 p0(0.1, 0.05, 0.7);
  CHECK(plant.reset(p0).status() == Status::kOk);
  CHECK(plant.set_drive_input(drives(0.0, 0.0, 0.0)) == Status::kOk);
  for (int k = 0; k < 4000; ++k) plant.tick();
  const PlantTruth& t = plant.truth();
  CHECK(t.v_mps.norm() < 1e-7);
  // Sagged a little while the integral built up; the torques for where it stands.
  // It sagged while the integral built up (the P part lets the arm move at −τ/K_V).
  CHECK((t.p_m - p0).norm() > 1e-3);
  RobotParams loaded = rp;
  loaded.inertia.platform_mass_kg += o.payload_kg;
  const auto hold = static_torque(loaded, t.p_m);
  const auto hold_unloaded = static_torque(rp, t.p_m);
  for (int i = 0; i < kNumArms; ++i) {
    DOUBLES_EQUAL(hold[ix(i)], t.drive_torque_Nm[ix(i)], 1e-6 * std::fabs(hold[ix(i)]));
    CHECK(std::fabs(hold[ix(i)] - hold_unloaded[ix(i)]) > 0.3);  // the payload shows
    const double x = gear_deflection(o.gear.stiffness_Nm_per_rad, 0.5 * o.gear.backlash_rad, hold[ix(i)]);
    DOUBLES_EQUAL(x, t.motor_rad[ix(i)] - t.alpha_rad[ix(i)], 1e-9);
    CHECK(std::fabs(x) > 0.5 * o.gear.backlash_rad);  // through the play
    DOUBLES_EQUAL(t.motor_rad[ix(i)], plant.measured_joint_rad()[ix(i)], 0.5 * plant.encoder_step_rad() + 1e-15);
    // At rest the error is zero and the torque is all integral: K_I ∫(0 − ω) dt = −K_I (θ − θ(0)) = τ,
    // the motor starting at the arm's reset angle.
    const double theta0 = ik_half_angle(rp, p0)[ix(i)];
    DOUBLES_EQUAL(-hold[ix(i)] / o.drive.integral_gain_Nm_per_rad, t.motor_rad[ix(i)] - theta0,
                  1e-6 * std::fabs(hold[ix(i)] / o.drive.integral_gain_Nm_per_rad));
  }
  // A P drive at the same reference: the arms keep moving.
  Plant p_drive;
  CHECK(p_drive.reset(p0).status() == Status::kOk);
  CHECK(p_drive.set_drive_input(drives(0.0, 0.0, 0.0)) == Status::kOk);
  for (int k = 0; k < 500; ++k) p_drive.tick();
  CHECK(p_drive.truth().v_mps.norm() > 0.05);
}

// The feedback sample's time jitter: the reading is off by the rate times an
// offset within ±J, and it does vary.
TEST(Plant, FeedbackJitterOffsetsTheSampleByRateTimesJitter) {
  const RobotParams rp;
  PlantOptions o;
  o.feedback_jitter_s = 50e-6;
  Plant plant;
  CHECK(plant.configure(rp, o).status() == Status::kOk);
  const double step = plant.encoder_step_rad();
  double worst = 0.0, worst_bound = 0.0;
  for (int k = 0; k < 300; ++k) {
    CHECK(plant.set_drive_input(drives(2.0, -1.0, 0.5)) == Status::kOk);
    plant.tick();
    for (int i = 0; i < kNumArms; ++i) {
      const double off = std::fabs(plant.measured_joint_rad()[ix(i)] - plant.truth().alpha_rad[ix(i)]);
      const double bound = o.feedback_jitter_s * std::fabs(plant.truth().alpha_dot_rad_s[ix(i)]) + 0.5 * step;
      CHECK(off <= bound * (1.0 + 1e-9));
      worst = std::max(worst, off / bound);
      worst_bound = std::max(worst_bound, bound);
    }
  }
  CHECK(worst_bound > 20.0 * step);  // the rate makes the jitter many counts wide
  CHECK(worst > 0.9);                // and the offsets reach across it
}

TEST(Plant, RejectsBadDriveAndGearOptions) {
  const RobotParams rp;
  Plant plant;
  const auto refused = [&](PlantOptions o, const char* what) {
    const Result<void> r = plant.configure(rp, o);
    CHECK(r.status() == Status::kInvalidArgument);
    if (!r.ok()) STRCMP_CONTAINS(what, r.error().what);
  };
  PlantOptions o;
  o.drive.integral_gain_Nm_per_rad = std::nan("");
  refused(o, "integral_gain");
  o = PlantOptions{};
  o.drive.current_lag_s = std::nan("");
  refused(o, "current_lag");
  o = PlantOptions{};
  o.gear.backlash_rad = 1e-3;  // no stiffness
  refused(o, "need a stiffness");
  o = elastic_options();
  o.gear.motor_inertia_kgm2 = rp.inertia.arm_motor_inertia_kgm2;  // nothing left for the arm
  refused(o, "motor_inertia");
  o = PlantOptions{};
  o.feedback_jitter_s = 1e-3;
  refused(o, "feedback_jitter");
  o = PlantOptions{};
  o.payload_kg = -0.1;
  refused(o, "payload");
  CHECK(plant.configure(rp, robotenis::host_sim::realistic_plant_options(rp)).ok());
}
