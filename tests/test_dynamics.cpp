// Inverse dynamics (Lagrange multipliers in firmware/) checked against
//  - the principle of virtual power with each forearm as a continuum of points
//    (tests/support/reference_dynamics.*), for all three forearm models;
//  - Newton's law for the platform and for each arm, with the forearm's end
//    loads from the rod's own dynamics, for the multipliers lambda;
//  - the static torques as derivatives of the potential energy;
//  - the power balance sum tau alpha_dot = dE/dt along a trajectory, and its
//    integral over a rest-to-rest segment.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <random>

#include <Eigen/Core>

#include "core/status.hpp"
#include "dynamics/inverse_dynamics.hpp"
#include "kinematics/kinematics.hpp"
#include "params/robot_params.hpp"
#include "support/reference_dynamics.hpp"
#include "trajectory/trajectory.hpp"

#include <CppUTest/TestHarness.h>

using robotenis::CartesianSample;
using robotenis::DeltaKinematics;
using robotenis::DynamicsModel;
using robotenis::DynamicsResult;
using robotenis::InverseDynamics;
using robotenis::JointMotion;
using robotenis::PoseTerms;
using robotenis::Result;
using robotenis::RobotParams;
using robotenis::Segment;
using robotenis::Status;
using robotenis::Vec3;

namespace {

#define CHECK_STATUS(expected, actual) STRCMP_EQUAL(robotenis::to_string(expected), robotenis::to_string(actual))

constexpr DynamicsModel kModels[] = {DynamicsModel::kFull, DynamicsModel::kLumped, DynamicsModel::kMassless};

struct RandomState {
  Vec3 p, v, a;
};

// p uniform in the workspace box, |p_dot| up to 4 m/s, |p_ddot| up to 100 m/s^2.
RandomState random_state(std::mt19937_64& rng) {
  std::uniform_real_distribution<double> xy(-0.3, 0.3);
  std::uniform_real_distribution<double> z(0.6, 0.9);
  std::uniform_real_distribution<double> mag(0.0, 1.0);
  std::normal_distribution<double> n(0.0, 1.0);
  auto unit = [&]() { return Vec3(n(rng), n(rng), n(rng)).normalized(); };
  RandomState s;
  s.p = Vec3(xy(rng), xy(rng), z(rng));
  s.v = 4.0 * mag(rng) * unit();
  s.a = 100.0 * mag(rng) * unit();
  return s;
}

double energy(const RobotParams& params, DynamicsModel model, const reference::State& s) {
  return reference::kinetic_energy(params, model, s) + reference::potential_energy(params, model, s);
}

reference::State ref_state(const RobotParams& params, const CartesianSample& c) {
  reference::State s;
  CHECK(reference::solve_state(params, c.p_m, c.v_m_s, c.a_m_s2, s));
  return s;
}

}  // namespace

TEST_GROUP(Dynamics) {
  RobotParams params;
  DeltaKinematics kin{params};
};

TEST(Dynamics, EveryModelMatchesVirtualPower) {
  for (DynamicsModel model : kModels) {
    const InverseDynamics dyn(params, model);
    std::mt19937_64 rng(10);
    double worst_rel = 0.0;
    double peak_tau = 0.0;
    for (int n = 0; n < 500; ++n) {
      const RandomState st = random_state(rng);
      const Result<DynamicsResult> r = dyn.compute(kin, st.p, st.v, st.a);
      CHECK_TEXT(r.ok(), robotenis::to_string(r.status()));
      reference::State s;
      CHECK(reference::solve_state(params, st.p, st.v, st.a, s));
      const Vec3 tau_ref = reference::virtual_power_torques(params, model, s);
      const double scale = std::max(1.0, tau_ref.cwiseAbs().maxCoeff());
      worst_rel = std::max(worst_rel, (r->tau_Nm - tau_ref).cwiseAbs().maxCoeff() / scale);
      peak_tau = std::max(peak_tau, tau_ref.cwiseAbs().maxCoeff());
    }
    std::printf("\n  dynamics %-8s: tau vs virtual power, 500 random states: max rel. error %.3g (peak |tau| %.1f N m)",
                robotenis::to_string(model), worst_rel, peak_tau);
    CHECK(worst_rel < 1e-9);
  }
  std::printf("\n");
}

TEST(Dynamics, TheModelsDifferByTheForearmInertia) {
  // The check above must be able to tell the models apart: on the same states
  // full, lumped and massless give clearly different torques.
  const InverseDynamics full(params, DynamicsModel::kFull);
  const InverseDynamics lumped(params, DynamicsModel::kLumped);
  const InverseDynamics massless(params, DynamicsModel::kMassless);
  std::mt19937_64 rng(11);
  double max_lumped = 0.0;
  double max_massless = 0.0;
  for (int n = 0; n < 200; ++n) {
    const RandomState st = random_state(rng);
    const Vec3 tf = full.compute(kin, st.p, st.v, st.a)->tau_Nm;
    max_lumped = std::max(max_lumped, (lumped.compute(kin, st.p, st.v, st.a)->tau_Nm - tf).cwiseAbs().maxCoeff());
    max_massless = std::max(max_massless, (massless.compute(kin, st.p, st.v, st.a)->tau_Nm - tf).cwiseAbs().maxCoeff());
  }
  std::printf("\n  dynamics: max |tau_lumped - tau_full| %.2f N m, max |tau_massless - tau_full| %.2f N m\n",
              max_lumped, max_massless);
  CHECK(max_lumped > 0.1);
  CHECK(max_massless > 1.0);
}

TEST(Dynamics, MultipliersAreTheForearmForces) {
  // Forearm i pushes on the platform with 2 lambda_i d_i - Q_C,i, where Q_C is
  // the share of the rod's own inertial and gravity load that its end C carries
  // (virtual power of the rod alone). Then:
  //   platform:  m_c (p_ddot - g z^) = sum_i (2 lambda_i d_i - Q_C,i)
  //   arm i:     I_t alpha_ddot_i = tau_i + 1/2 m_a g L_a cos(alpha_i) - (Q_B,i + 2 lambda_i d_i) . e_i
  const double g = params.inertia.gravity_mps2;
  for (DynamicsModel model : kModels) {
    const InverseDynamics dyn(params, model);
    std::mt19937_64 rng(12);
    double worst_platform = 0.0;
    double worst_arm = 0.0;
    for (int n = 0; n < 300; ++n) {
      const RandomState st = random_state(rng);
      const Result<DynamicsResult> r = dyn.compute(kin, st.p, st.v, st.a);
      CHECK(r.ok());
      reference::State s;
      CHECK(reference::solve_state(params, st.p, st.v, st.a, s));
      const Vec3 inertial = params.inertia.platform_mass_kg * (st.a - Vec3(0.0, 0.0, g));
      Vec3 forces = Vec3::Zero();
      double scale = inertial.norm();
      for (int i = 0; i < 3; ++i) {
        const std::size_t k = static_cast<std::size_t>(i);
        const Vec3 axial = 2.0 * r->lambda[i] * s.d[k];
        forces += axial - reference::rod_load_at_platform(params, model, s, i);
        scale = std::max(scale, axial.norm());
        const double arm_residual =
            params.inertia.arm_motor_inertia_kgm2 * s.alpha_ddot_rad_s2[i] - r->tau_Nm[i] -
            0.5 * params.inertia.arm_mass_kg * g * params.geometry.arm_length_m * std::cos(s.alpha_rad[i]) +
            (reference::rod_load_at_elbow(params, model, s, i) + axial).dot(s.e[k]);
        worst_arm = std::max(worst_arm, std::fabs(arm_residual) / std::max(1.0, std::fabs(r->tau_Nm[i])));
      }
      worst_platform = std::max(worst_platform, (inertial - forces).norm() / scale);
    }
    std::printf("\n  dynamics %-8s: lambda in Newton's law: platform rel. residual %.3g, arm rel. residual %.3g",
                robotenis::to_string(model), worst_platform, worst_arm);
    CHECK(worst_platform < 1e-9);
    CHECK(worst_arm < 1e-9);
  }
  std::printf("\n");
}

TEST(Dynamics, StaticTorquesAreTheGradientOfThePotential) {
  // At rest the actuators hold the weight: tau_i = dV/dalpha_i with V evaluated
  // at the platform position forward(alpha) (virtual work, energy form).
  const double h = 1e-6;
  for (DynamicsModel model : kModels) {
    const InverseDynamics dyn(params, model);
    std::mt19937_64 rng(13);
    double worst = 0.0;
    for (int n = 0; n < 100; ++n) {
      const RandomState st = random_state(rng);
      const Result<Vec3> al = kin.inverse(st.p);
      CHECK(al.ok());
      const Result<DynamicsResult> r = dyn.compute(kin, st.p, Vec3::Zero(), Vec3::Zero());
      CHECK(r.ok());
      for (int k = 0; k < 3; ++k) {
        auto potential_at = [&](double delta) {
          Vec3 a = *al;
          a[k] += delta;
          const Result<Vec3> p = kin.forward(a);
          CHECK(p.ok());
          reference::State s;
          s.p_m = *p;
          s.alpha_rad = a;
          return reference::potential_energy(params, model, s);
        };
        const double grad = (potential_at(h) - potential_at(-h)) / (2.0 * h);
        worst = std::max(worst, std::fabs(grad - r->tau_Nm[k]));
      }
    }
    std::printf("\n  dynamics %-8s: static tau vs dV/dalpha: max error %.3g N m", robotenis::to_string(model), worst);
    CHECK(worst < 1e-6);
  }
  std::printf("\n");
}

TEST(Dynamics, PowerBalanceAlongASegment) {
  // sum tau_i alpha_dot_i = dE/dt, E = T + V from the energy formulas of SPEC
  // section 4, dE/dt by central differences with h = 1e-5 s. The truncation
  // error h^2/6 E''' stays below 1e-4 W here and rounding (1e-16 |E| / h)
  // near 1e-10 W, against a peak power of a few hundred W; the tolerance is
  // 1e-6 of the peak power.
  const Result<Segment> seg = Segment::make(Vec3(-0.2, 0.15, 0.65), Vec3(0.25, -0.2, 0.88), 4.0, 98.1);
  CHECK(seg.ok());
  const double duration = seg->duration_s();
  const double h = 1e-5;
  for (DynamicsModel model : kModels) {
    const InverseDynamics dyn(params, model);
    double worst = 0.0;
    double peak_power = 0.0;
    const int steps = 400;
    for (int n = 1; n < steps; ++n) {
      const double t = duration * n / steps;
      const CartesianSample c = seg->eval(t);
      const Result<DynamicsResult> r = dyn.compute(kin, c.p_m, c.v_m_s, c.a_m_s2);
      CHECK(r.ok());
      const reference::State s = ref_state(params, c);
      const double power = r->tau_Nm.dot(s.alpha_dot_rad_s);
      const double de_dt = (energy(params, model, ref_state(params, seg->eval(t + h))) -
                            energy(params, model, ref_state(params, seg->eval(t - h)))) /
                           (2.0 * h);
      worst = std::max(worst, std::fabs(power - de_dt));
      peak_power = std::max(peak_power, std::fabs(power));
    }
    std::printf("\n  dynamics %-8s: |sum tau alpha_dot - dE/dt| <= %.3g W (peak power %.1f W)",
                robotenis::to_string(model), worst, peak_power);
    CHECK(peak_power > 10.0);
    CHECK(worst < 1e-6 * peak_power);
  }
  // The balance is sharp: the rod model's torques against the lumped model's
  // energy miss by watts.
  const InverseDynamics full(params, DynamicsModel::kFull);
  double cross = 0.0;
  for (int n = 1; n < 100; ++n) {
    const double t = duration * n / 100;
    const CartesianSample c = seg->eval(t);
    const double power = full.compute(kin, c.p_m, c.v_m_s, c.a_m_s2)->tau_Nm.dot(ref_state(params, c).alpha_dot_rad_s);
    const double de_dt = (energy(params, DynamicsModel::kLumped, ref_state(params, seg->eval(t + h))) -
                          energy(params, DynamicsModel::kLumped, ref_state(params, seg->eval(t - h)))) /
                         (2.0 * h);
    cross = std::max(cross, std::fabs(power - de_dt));
  }
  std::printf("\n  dynamics: full torques vs lumped energy: %.2f W apart\n", cross);
  CHECK(cross > 1.0);
}

TEST(Dynamics, WorkOverARestToRestSegmentIsThePotentialChange) {
  // Composite Simpson with 4000 intervals of sum tau alpha_dot over the whole
  // segment; the kinetic energy is zero at both ends.
  const Result<Segment> seg = Segment::make(Vec3(0.1, -0.25, 0.62), Vec3(-0.2, 0.2, 0.89), 4.0, 98.1);
  CHECK(seg.ok());
  const double duration = seg->duration_s();
  for (DynamicsModel model : kModels) {
    const InverseDynamics dyn(params, model);
    const int intervals = 4000;
    const double dt = duration / intervals;
    double work = 0.0;
    double abs_work = 0.0;
    for (int n = 0; n <= intervals; ++n) {
      const CartesianSample c = seg->eval(n * dt);
      const Result<DynamicsResult> r = dyn.compute(kin, c.p_m, c.v_m_s, c.a_m_s2);
      CHECK(r.ok());
      const double power = r->tau_Nm.dot(ref_state(params, c).alpha_dot_rad_s);
      const double w = (n == 0 || n == intervals) ? 1.0 : (n % 2 == 1 ? 4.0 : 2.0);
      work += w * power;
      abs_work += w * std::fabs(power);
    }
    work *= dt / 3.0;
    abs_work *= dt / 3.0;
    const reference::State s0 = ref_state(params, seg->eval(0.0));
    const reference::State s1 = ref_state(params, seg->eval(duration));
    const double dv = reference::potential_energy(params, model, s1) - reference::potential_energy(params, model, s0);
    DOUBLES_EQUAL(0.0, reference::kinetic_energy(params, model, s0), 1e-20);
    DOUBLES_EQUAL(0.0, reference::kinetic_energy(params, model, s1), 1e-20);
    std::printf("\n  dynamics %-8s: work %.9f J, potential change %.9f J (|work| flow %.2f J)",
                robotenis::to_string(model), work, dv, abs_work);
    CHECK(std::fabs(dv) > 1.0);
    CHECK(std::fabs(work - dv) < 1e-8 * abs_work);
  }
  std::printf("\n");
}

TEST(Dynamics, CoplanarForearmsAreNearSingular) {
  // Forearm directions in one plane: the x, y, z equations do not fix lambda.
  const InverseDynamics dyn(params, DynamicsModel::kFull);
  PoseTerms t;
  t.d = {Vec3(0.8, 0.0, 0.0), Vec3(0.0, 0.8, 0.0), Vec3(0.5657, 0.5657, 0.0)};
  t.e = {Vec3(0.0, 0.0, 0.4), Vec3(0.0, 0.0, 0.4), Vec3(0.0, 0.0, 0.4)};
  t.de_da = {Vec3(-0.4, 0.0, 0.0), Vec3(0.0, -0.4, 0.0), Vec3(0.3, 0.3, 0.0)};
  t.d_dot_e = {0.1, 0.1, 0.1};
  JointMotion j;
  const Result<DynamicsResult> r = dyn.compute(t, j, Vec3::Zero(), Vec3::Zero());
  CHECK_STATUS(Status::kNearSingular, r.status());
}

TEST(Dynamics, BadStatesAreRejected) {
  const InverseDynamics dyn(params, DynamicsModel::kFull);
  const double nan = std::numeric_limits<double>::quiet_NaN();
  CHECK_STATUS(Status::kUnreachable, dyn.compute(kin, Vec3(0.0, 0.0, 3.0), Vec3::Zero(), Vec3::Zero()).status());
  CHECK_STATUS(Status::kInvalidArgument, dyn.compute(kin, Vec3(nan, 0.0, 0.75), Vec3::Zero(), Vec3::Zero()).status());
  CHECK_STATUS(Status::kInvalidArgument,
               dyn.compute(kin, Vec3(0.0, 0.0, 0.75), Vec3(0.0, nan, 0.0), Vec3::Zero()).status());
  CHECK_STATUS(Status::kInvalidArgument,
               dyn.compute(kin, Vec3(0.0, 0.0, 0.75), Vec3::Zero(), Vec3(0.0, 0.0, nan)).status());
}

TEST(Dynamics, SeedTestMotionModelComparison) {
  // The paper's comparison on its test motion (SPEC section 7): how far the
  // simplified forearm models are from the rod model, in peak torque.
  const Result<Segment> seg = Segment::make(Vec3(0.0, 0.0, 0.75), Vec3(-0.2, 0.2, 0.75), 2.0, 39.24);
  CHECK(seg.ok());
  const InverseDynamics full(params, DynamicsModel::kFull);
  const InverseDynamics lumped(params, DynamicsModel::kLumped);
  const InverseDynamics massless(params, DynamicsModel::kMassless);
  double peak = 0.0;
  double d_lumped = 0.0;
  double d_massless = 0.0;
  for (int n = 0; n <= 1000; ++n) {
    const CartesianSample c = seg->eval(seg->duration_s() * n / 1000.0);
    const Vec3 tf = full.compute(kin, c.p_m, c.v_m_s, c.a_m_s2)->tau_Nm;
    peak = std::max(peak, tf.cwiseAbs().maxCoeff());
    d_lumped = std::max(d_lumped, (lumped.compute(kin, c.p_m, c.v_m_s, c.a_m_s2)->tau_Nm - tf).cwiseAbs().maxCoeff());
    d_massless =
        std::max(d_massless, (massless.compute(kin, c.p_m, c.v_m_s, c.a_m_s2)->tau_Nm - tf).cwiseAbs().maxCoeff());
  }
  std::printf(
      "\n  dynamics: seed motion peak |tau_full| %.2f N m; max difference lumped %.2f N m (%.1f %%), "
      "massless %.2f N m (%.1f %%)\n",
      peak, d_lumped, 100.0 * d_lumped / peak, d_massless, 100.0 * d_massless / peak);
  CHECK(d_massless > d_lumped);
}
