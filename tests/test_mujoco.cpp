// MuJoCo as the independent multibody reference (host_sim/mujoco, issue 11):
//  - the generated MJCF against the robot file (masses, lengths, inertias, as
//    MuJoCo compiled them), so that a generator that drifts from the robot file fails;
//  - MuJoCo's own closed-loop forward kinematics against DeltaKinematics;
//  - the robot at rest: MuJoCo's torques against gravity alone, by hand;
//  - the seed's test motion: MuJoCo's torques against the `full` model;
//  - robotenis verify --mujoco on a bad --motion;
//  - MuJoCo as the plant's multibody engine (--plant mujoco): against the project's
//    plant under the same drive inputs, its energy balance, the table-tennis motion
//    flown against it, and the options it refuses.
#include <sys/wait.h>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <memory>
#include <sstream>
#include <string>

#include <mujoco/mujoco.h>
#include <Eigen/Geometry>
#include <nlohmann/json.hpp>

#include "config/motion_request.hpp"
#include "dynamics/inverse_dynamics.hpp"
#include "host_sim/mujoco/mjcf.hpp"
#include "host_sim/mujoco/mujoco_plant.hpp"
#include "host_sim/mujoco/mujoco_robot.hpp"
#include "host_sim/mujoco/torque_comparison.hpp"
#include "host_sim/plant.hpp"
#include "kinematics/kinematics.hpp"

#include <CppUTest/TestHarness.h>

using robotenis::DeltaKinematics;
using robotenis::DynamicsModel;
using robotenis::InverseDynamics;
using robotenis::JointMotion;
using robotenis::kNumArms;
using robotenis::Result;
using robotenis::RobotParams;
using robotenis::Vec3;
namespace mj = robotenis::mujoco;

namespace {

std::unique_ptr<mj::MujocoRobot> load(const RobotParams& p) {
  Result<std::unique_ptr<mj::MujocoRobot>> r = mj::MujocoRobot::load(p);
  CHECK_TEXT(r.ok(), r.ok() ? "" : r.error().what);
  return std::move(*r);
}

/// Row `id` of a MuJoCo array of `width` numbers a row.
template <typename T>
T* at(T* array, int width, int id) {
  return array + static_cast<std::ptrdiff_t>(width) * id;
}

Vec3 radial(const RobotParams& p, int i) {
  const double th = p.geometry.arm_azimuth_rad[static_cast<std::size_t>(i)];
  return {std::cos(th), std::sin(th), 0.0};
}

/// A robot unlike the reference one in every figure the MJCF takes.
RobotParams odd_robot() {
  RobotParams p;
  p.geometry.base_radius_m = 0.23;
  p.geometry.platform_radius_m = 0.06;
  p.geometry.arm_length_m = 0.37;
  p.geometry.forearm_length_m = 0.85;
  p.geometry.arm_azimuth_rad = {0.1, 0.1 + 2.0 * robotenis::kPi / 3.0, 0.1 + 4.0 * robotenis::kPi / 3.0};
  p.inertia.arm_mass_kg = 0.9;
  p.inertia.arm_motor_inertia_kgm2 = 0.07;
  p.inertia.forearm_mass_kg = 1.1;
  p.inertia.platform_mass_kg = 1.4;
  p.inertia.gravity_mps2 = 9.80665;
  return p;
}

}  // namespace

TEST_GROUP(MujocoModel){};

TEST(MujocoModel, TheMjcfCarriesTheRobotFilesMassesLengthsAndInertias) {
  for (const RobotParams& p : {RobotParams{}, odd_robot()}) {
    auto robot = load(p);
    const mjModel* m = robot->model();
    LONGS_EQUAL(3 + 9 + 3, robot->nv());
    LONGS_EQUAL(3 + 12 + 3, robot->nq());
    LONGS_EQUAL(3, m->neq);
    const robotenis::Inertia& in = p.inertia;
    DOUBLES_EQUAL(3.0 * (in.arm_mass_kg + in.forearm_mass_kg) + in.platform_mass_kg, robot->total_mass(), 1e-12);
    DOUBLES_EQUAL(in.gravity_mps2, m->opt.gravity[2], 1e-15);
    DOUBLES_EQUAL(0.0, std::hypot(m->opt.gravity[0], m->opt.gravity[1]), 1e-15);
    for (int i = 0; i < kNumArms; ++i) {
      const int arm = mj_name2id(m, mjOBJ_BODY, mj::arm_body_name(i).c_str());
      const int fore = mj_name2id(m, mjOBJ_BODY, mj::forearm_body_name(i).c_str());
      // The motor axis at R, the arm's mass at L_a / 2, the elbow at L_a.
      const Vec3 motor(at(m->body_pos, 3, arm));
      CHECK((motor - p.geometry.base_radius_m * radial(p, i)).norm() < 1e-12);
      const Vec3 com(at(m->body_ipos, 3, arm));
      CHECK((com - 0.5 * p.geometry.arm_length_m * radial(p, i)).norm() < 1e-12);
      DOUBLES_EQUAL(in.arm_mass_kg, m->body_mass[arm], 1e-15);
      const Vec3 elbow(at(m->body_pos, 3, fore));
      CHECK((elbow - p.geometry.arm_length_m * radial(p, i)).norm() < 1e-12);
      // The arm's inertia about the motor axis, from MuJoCo's principal inertia: I_t.
      const mjtNum* iq = at(m->body_iquat, 4, arm);
      const Eigen::Matrix3d r = Eigen::Quaterniond(iq[0], iq[1], iq[2], iq[3]).toRotationMatrix();
      const Eigen::Matrix3d ic = r * Vec3(at(m->body_inertia, 3, arm)).asDiagonal() * r.transpose();
      const Vec3 axis(at(m->jnt_axis, 3, m->body_jntadr[arm]));
      const double half = 0.5 * p.geometry.arm_length_m;
      DOUBLES_EQUAL(in.arm_motor_inertia_kgm2, axis.dot(ic * axis) + in.arm_mass_kg * half * half, 1e-12);
      // The hinge turns the elbow down (+z) for alpha > 0.
      CHECK((axis.cross(radial(p, i)) - Vec3(0, 0, 1)).norm() < 1e-12);
      // The forearm: m_b at L_b / 2, m_b L_b^2 / 12 across, (almost) nothing along.
      const double lb = p.geometry.forearm_length_m;
      DOUBLES_EQUAL(in.forearm_mass_kg, m->body_mass[fore], 1e-15);
      DOUBLES_EQUAL(0.5 * lb, Vec3(at(m->body_ipos, 3, fore)).norm(), 1e-12);
      const Vec3 fi(at(m->body_inertia, 3, fore));
      const double across = in.forearm_mass_kg * lb * lb / 12.0;
      DOUBLES_EQUAL(across, fi.maxCoeff(), 1e-12);
      CHECK(fi.minCoeff() < 1e-5 * across);
      const int end = mj_name2id(m, mjOBJ_SITE, mj::forearm_end_site(i).c_str());
      DOUBLES_EQUAL(lb, Vec3(at(m->site_pos, 3, end)).norm(), 1e-12);
      const int ps = mj_name2id(m, mjOBJ_SITE, mj::platform_site(i).c_str());
      CHECK((Vec3(at(m->site_pos, 3, ps)) - p.geometry.platform_radius_m * radial(p, i)).norm() < 1e-12);
    }
    const int plat = mj_name2id(m, mjOBJ_BODY, mj::kPlatformBody);
    DOUBLES_EQUAL(in.platform_mass_kg, m->body_mass[plat], 1e-15);
  }
}

TEST(MujocoModel, ItsForwardKinematicsIsDeltaKinematics) {
  for (const RobotParams& p : {RobotParams{}, odd_robot()}) {
    auto robot = load(p);
    const DeltaKinematics kin(p);
    const Vec3 angles[] = {{0.0, 0.0, 0.0}, {0.5, 0.5, 0.5}, {0.2, 0.7, 0.4}, {-0.3, 0.9, 1.2}, {1.0, 0.1, 0.6}};
    for (const Vec3& a : angles) {
      const Result<Vec3> ours = kin.forward(a);
      CHECK(ours.ok());
      const Result<Vec3> theirs = robot->forward_kinematics(a);
      CHECK_TEXT(theirs.ok(), theirs.ok() ? "" : theirs.error().what);
      const double gap = (*ours - *theirs).norm();
      CHECK_TEXT(gap < 1e-9,
                 ("gap " + std::to_string(gap) + " at " + std::to_string(a[0]) + "," + std::to_string(a[1]) + "," +
                  std::to_string(a[2]) + " z " + std::to_string(ours->z()) + " vs " + std::to_string(theirs->z()))
                     .c_str());
    }
  }
}

TEST(MujocoModel, AtRestTheTorquesHoldTheWeightAsAHandComputationSays) {
  // On the z axis the three arms share the load alike. With rho = R + L_a cos(alpha) - r and
  // h = z - L_a sin(alpha), rho^2 + h^2 = L_b^2 gives dz/dalpha (all arms together)
  // = L_a (cos alpha + rho sin(alpha) / h); each arm's share of the platform and of half the
  // forearms is a third of it: tau = -g [(m_c + 3/2 m_b)/3 dz/dalpha + (m_a + m_b)/2 L_a cos alpha].
  const RobotParams p;
  auto robot = load(p);
  const DeltaKinematics kin(p);
  const robotenis::Geometry& g = p.geometry;
  const robotenis::Inertia& in = p.inertia;
  for (const double z : {0.6, 0.75, 0.9}) {
    const Vec3 pos(0.0, 0.0, z);
    const Result<Vec3> alpha = kin.inverse(pos);
    CHECK(alpha.ok());
    const double al = (*alpha)[0];
    const double rho = g.base_radius_m + g.arm_length_m * std::cos(al) - g.platform_radius_m;
    const double h = z - g.arm_length_m * std::sin(al);
    const double dz = g.arm_length_m * (std::cos(al) + rho * std::sin(al) / h);
    const double hand =
        -in.gravity_mps2 * ((in.platform_mass_kg + 1.5 * in.forearm_mass_kg) / 3.0 * dz +
                            0.5 * (in.arm_mass_kg + in.forearm_mass_kg) * g.arm_length_m * std::cos(al));
    JointMotion j;
    j.alpha_rad = *alpha;
    robot->set_state(pos, Vec3::Zero(), Vec3::Zero(), j);
    const mj::InverseResult r = robot->inverse();
    for (int i = 0; i < kNumArms; ++i) DOUBLES_EQUAL(hand, r.tau_Nm[i], 1e-9 * std::fabs(hand));
    CHECK(r.force_residual < 1e-9);
  }
  // Off the axis, at rest: MuJoCo against the project's static torques (every model has the
  // same weights; massless drops the forearms').
  const InverseDynamics full(p, DynamicsModel::kFull);
  for (const Vec3& pos : {Vec3(0.25, -0.2, 0.65), Vec3(-0.3, 0.3, 0.9)}) {
    const Result<JointMotion> j = kin.inverse_motion(pos, Vec3::Zero(), Vec3::Zero());
    CHECK(j.ok());
    robot->set_state(pos, Vec3::Zero(), Vec3::Zero(), *j);
    const Vec3 ours = full.compute(kin, pos, Vec3::Zero(), Vec3::Zero())->tau_Nm;
    CHECK((robot->inverse().tau_Nm - ours).cwiseAbs().maxCoeff() < 1e-9 * ours.cwiseAbs().maxCoeff());
  }
}

TEST(MujocoModel, TheSeedMotionsTorquesAreTheFullModels) {
  const RobotParams p;
  robotenis::config::MotionRequest req;
  req.file = ROBOTENIS_SOURCE_DIR "/tools/data/motion-seed.csv";
  req.vmax = "2";
  req.amax = "39.24";
  auto store = std::make_unique<robotenis::config::MotionStore>();
  CHECK(robotenis::config::build_motion(req, p, *store).ok());
  auto robot = load(p);
  const Result<mj::TorqueComparison> c = mj::compare_torques(*robot, p, *store->path, p.control_period_s);
  CHECK(c.ok());
  std::printf(
      "\nseed motion: peak %.3f N m; full %.3g %%, lumped %.3g %%, massless %.3g %%; loops %.2g m %.2g m/s "
      "%.2g m/s^2, force residual %.2g\n",
      c->peak_mujoco_Nm, c->gaps[0].max_diff_percent, c->gaps[1].max_diff_percent, c->gaps[2].max_diff_percent,
      c->worst_loops.position_m, c->worst_loops.velocity_m_s, c->worst_loops.acceleration_m_s2,
      c->worst_force_residual);
  LONGS_EQUAL(static_cast<long>(std::ceil(store->path->duration_s() / 1e-3)) + 1, static_cast<long>(c->samples.size()));
  CHECK(c->gaps[0].max_diff_percent < 1e-10);  // measured 1.3e-13 %
  CHECK(c->worst_loops.position_m < 1e-12);
  CHECK(c->worst_loops.velocity_m_s < 1e-12);
  CHECK(c->worst_loops.acceleration_m_s2 < 1e-9);
  // The simpler models are farther off, as in the paper.
  CHECK(c->gaps[1].max_diff_percent > 1.0);
  CHECK(c->gaps[2].max_diff_percent > c->gaps[1].max_diff_percent);
}

TEST(MujocoModel, AOnePercentSlipInTheMjcfShowsInTheTorques) {
  // The check's power: an MJCF whose forearms, or whose arms' inertia, are 1 % off the robot
  // file that the project's model uses is seen, far above the agreement of the same files.
  const RobotParams p;
  robotenis::config::MotionRequest req;
  req.file = ROBOTENIS_SOURCE_DIR "/tools/data/motion-seed.csv";
  req.vmax = "2";
  req.amax = "39.24";
  auto store = std::make_unique<robotenis::config::MotionStore>();
  CHECK(robotenis::config::build_motion(req, p, *store).ok());
  RobotParams heavier_forearms = p;
  heavier_forearms.inertia.forearm_mass_kg *= 1.01;
  RobotParams heavier_arms = p;
  heavier_arms.inertia.arm_motor_inertia_kgm2 *= 1.01;
  // Measured: 0.60 % (m_b) and 0.071 % (I_t), against 1.3e-13 % with the same robot file.
  const struct {
    RobotParams params;
    double min_percent;
  } cases[] = {{heavier_forearms, 0.3}, {heavier_arms, 0.03}};
  for (const auto& k : cases) {
    auto robot = load(k.params);
    const Result<mj::TorqueComparison> c = mj::compare_torques(*robot, p, *store->path, p.control_period_s);
    CHECK(c.ok());
    CHECK_TEXT(c->gaps[0].max_diff_percent > k.min_percent, std::to_string(c->gaps[0].max_diff_percent).c_str());
  }
}

namespace {

struct Run {
  int status = -1;
  std::string out, err;
};

std::string slurp(const std::string& path) {
  std::ifstream f(path);
  std::ostringstream s;
  s << f.rdbuf();
  return s.str();
}

/// `robotenis <command> <args>`, its status and output, in a fresh folder of its own.
Run robotenis(const std::string& command, const std::string& args) {
  char tmpl[] = "/tmp/robotenis-mujoco-XXXXXX";
  const std::string dir = mkdtemp(tmpl) != nullptr ? tmpl : "/tmp";
  const std::string cmd =
      std::string(ROBOTENIS_CLI_PATH) + " " + command + " " + args + " >" + dir + "/out 2>" + dir + "/err";
  Run r;
  const int raw = std::system(cmd.c_str());
  r.status = WIFEXITED(raw) ? WEXITSTATUS(raw) : -1;
  r.out = slurp(dir + "/out");
  r.err = slurp(dir + "/err");
  return r;
}

Run verify(const std::string& args) { return robotenis("verify", args); }

}  // namespace

TEST_GROUP(MujocoCli){};

TEST(MujocoCli, ABadMotionIsRefusedNamingTheOption) {
  const Run r = verify("--mujoco --motion no-such-motion");
  LONGS_EQUAL_TEXT(2, r.status, r.err.c_str());
  CHECK(r.out.empty());
  CHECK_TEXT(r.err.find("--motion") != std::string::npos, r.err.c_str());
  CHECK_TEXT(r.err.find("no-such-motion") != std::string::npos, r.err.c_str());
  const Run none = verify("");
  LONGS_EQUAL(2, none.status);
  CHECK(none.err.find("--mujoco") != std::string::npos);
}

TEST(MujocoCli, TheSeedMotionsTableAndJson) {
  char tmpl[] = "/tmp/robotenis-mujoco-json-XXXXXX";
  CHECK(mkdtemp(tmpl) != nullptr);
  const std::string json = std::string(tmpl) + "/verify.json";
  const Run r = verify("--mujoco --motion seed --json " + json);
  LONGS_EQUAL_TEXT(0, r.status, r.err.c_str());
  CHECK(r.out.find("massless") != std::string::npos);
  const nlohmann::json j = nlohmann::json::parse(slurp(json));
  LONGS_EQUAL(3, static_cast<long>(j.size()));
  STRCMP_EQUAL("seed", j[0]["motion"].get<std::string>().c_str());
  STRCMP_EQUAL("full", j[0]["model"].get<std::string>().c_str());
  CHECK(j[0]["max_diff_percent"].get<double>() < 1e-6);
  STRCMP_EQUAL("massless", j[2]["model"].get<std::string>().c_str());
  CHECK(j[2]["max_diff_percent"].get<double>() > 10.0);
}

namespace {

Run sim(const std::string& args) { return robotenis("sim", args); }

namespace hs = robotenis::host_sim;

hs::PlantOptions mujoco_plant_options() {
  hs::PlantOptions o;
  o.engine = mj::mujoco_engine_factory();
  return o;
}

std::unique_ptr<hs::Plant> configured(const hs::PlantOptions& o) {
  auto plant = std::make_unique<hs::Plant>();
  const Result<void> r = plant->configure(RobotParams{}, o);
  CHECK_TEXT(r.ok(), r.ok() ? "" : r.error().what);
  return plant;
}

/// The drives' input at time t: each arm swung open loop, 2 rad/s at 3 Hz with its own phase (the
/// motion's peak arm rates are of this order), so the mechanism goes through a range of poses.
hs::DriveInput swing(double t) {
  hs::DriveInput in;
  for (int i = 0; i < kNumArms; ++i) {
    in.velocity_ref_rad_s[static_cast<std::size_t>(i)] = 2.0 * std::sin(2.0 * robotenis::kPi * 3.0 * t + 2.0 * i);
    in.enabled[static_cast<std::size_t>(i)] = true;
  }
  return in;
}

constexpr int kSwingTicks = 500;  // 0.5 s

}  // namespace

TEST_GROUP(MujocoPlant){};

TEST(MujocoPlant, UnderTheSameDriveInputsItFollowsTheProjectsPlant) {
  // Two integrators of the same ideal mechanism: the project's RK4 in redundant coordinates with
  // projection, and MuJoCo's RK4 with the loops as soft equalities (solref 2 h). Measured at 5, 10
  // and 20 substeps a tick: |dp| 3.0e-7, 7.5e-8, 1.9e-8 m, |dalpha| 7.7e-8, 1.9e-8, 4.8e-9 rad:
  // the gap falls as h^2, as the loops' softness does (their residual is of the same size), so it
  // is MuJoCo's constraint model, not a difference of mechanism. A drive torque held over the
  // substep instead of linearised (MultibodyEngine) gives 5.6e-5 m, first order in h.
  auto own = configured(hs::PlantOptions{});
  auto mjp = configured(mujoco_plant_options());
  double max_dp = 0.0, max_da = 0.0, max_dv = 0.0, max_loop = 0.0, max_dtau = 0.0;
  for (int k = 0; k < kSwingTicks; ++k) {
    const hs::DriveInput in = swing(k * 1e-3);
    CHECK(own->set_drive_input(in) == robotenis::Status::kOk);
    CHECK(mjp->set_drive_input(in) == robotenis::Status::kOk);
    own->tick();
    mjp->tick();
    const hs::PlantTruth& a = own->truth();
    const hs::PlantTruth& b = mjp->truth();
    max_dp = std::max(max_dp, (a.p_m - b.p_m).norm());
    max_dv = std::max(max_dv, (a.v_mps - b.v_mps).norm());
    for (std::size_t i = 0; i < kNumArms; ++i) {
      max_da = std::max(max_da, std::fabs(a.alpha_rad[i] - b.alpha_rad[i]));
      max_dtau = std::max(max_dtau, std::fabs(a.drive_torque_Nm[i] - b.drive_torque_Nm[i]));
    }
    max_loop = std::max(max_loop, mjp->constraint_residual_m());
  }
  std::printf(
      "\n  mujoco vs own plant over 0.5 s: |dp| %.3g m, |dv| %.3g m/s, |dalpha| %.3g rad, |dtau| %.3g N m, "
      "loop %.3g m, platform moved to (%.3f %.3f %.3f)\n",
      max_dp, max_dv, max_da, max_dtau, max_loop, own->truth().p_m.x(), own->truth().p_m.y(), own->truth().p_m.z());
  CHECK(mjp->stats().singular_steps == 0);
  CHECK(max_dp < 2e-7);    // measured 7.5e-8 m
  CHECK(max_da < 5e-8);    // measured 1.9e-8 rad
  CHECK(max_loop < 2e-7);  // measured 7.7e-8 m
  CHECK(mjp->stats().max_constraint_drift_m < 2e-7);
}

TEST(MujocoPlant, TheDrivesWorkIsTheMechanismsEnergy) {
  // E(t) - E(0) = W_drive + W_ext - W_friction, E by MuJoCo's own model (mjENBL_ENERGY) and by the
  // project's formula on MuJoCo's state; what is left is what MuJoCo's integration and its soft
  // loop constraints gain or lose.
  hs::PlantOptions o = mujoco_plant_options();
  o.friction_viscous_Nms_per_rad = 0.5;
  auto p = configured(o);
  hs::MultibodyEngine* engine = p->engine();
  CHECK(engine != nullptr);
  const double e0_mj = engine->energy_J();
  const double e0 = p->energy_J();
  double max_gap_mj = 0.0, max_gap = 0.0, max_work = 0.0;
  for (int k = 0; k < kSwingTicks; ++k) {
    CHECK(p->set_drive_input(swing(k * 1e-3)) == robotenis::Status::kOk);
    p->tick();
    const double work = p->drive_work_J() + p->external_work_J() - p->friction_work_J();
    max_work = std::max(max_work, std::fabs(work));
    max_gap_mj = std::max(max_gap_mj, std::fabs(engine->energy_J() - e0_mj - work));
    max_gap = std::max(max_gap, std::fabs(p->energy_J() - e0 - work));
  }
  std::printf(
      "\n  mujoco plant energy balance: |work| up to %.4g J, gap %.3g J (MuJoCo's energy), %.3g J (project's)\n",
      max_work, max_gap_mj, max_gap);
  CHECK(p->friction_work_J() > 0.0);
  // Measured 1.5e-5 J (1e-5 of the work): the work's quadrature over each substep and the soft
  // loops' damping. The two energies are of one mechanism: MuJoCo's and the project's formula agree.
  CHECK(max_gap_mj < 4e-5);
  CHECK(max_gap < 4e-5);
  CHECK(max_work > 1.0);
}

TEST(MujocoPlant, TheTableTennisMotionFliesAgainstIt) {
  char tmpl[] = "/tmp/robotenis-mujoco-sim-json-XXXXXX";
  CHECK(mkdtemp(tmpl) != nullptr);
  const std::string json = std::string(tmpl) + "/sim.json";
  // The project's plant: max 0.0025 mm, rms 0.0011 mm. Against MuJoCo (measured): 0.0029 and
  // 0.0012 mm over the in-process drives, 0.0030 and 0.0012 mm over CAN; the tolerance is a sixth
  // of the figure, so that a plant that lags or drifts by a micrometre fails.
  for (const char* bus : {"direct", "can"}) {
    const Run r = sim(std::string("--plant mujoco --bus ") + bus + " --json " + json);
    LONGS_EQUAL_TEXT(0, r.status, r.err.c_str());
    CHECK(r.out.find("plant: mujoco") != std::string::npos);
    const nlohmann::json j = nlohmann::json::parse(slurp(json));
    const double max_mm = j["max_position_error_mm"].get<double>();
    const double rms_mm = j["rms_position_error_mm"].get<double>();
    std::printf("\n  sim --plant mujoco --bus %s: max %.4f mm, rms %.4f mm, real-time x%.1f\n", bus, max_mm, rms_mm,
                j["realtime_factor"].get<double>());
    DOUBLES_EQUAL(0.0030, max_mm, 0.0005);
    DOUBLES_EQUAL(0.0012, rms_mm, 0.0002);
  }
}

TEST(MujocoPlant, OptionsItDoesNotModelAreRefusedByName) {
  for (const char* option : {"--current-lag 100", "--drive-integral-gain 5", "--gear-stiffness 100000"}) {
    const Run r = sim(std::string("--plant mujoco ") + option);
    LONGS_EQUAL_TEXT(2, r.status, r.err.c_str());
    const std::string name = std::string(option).substr(0, std::string(option).find(' '));
    CHECK_TEXT(r.err.find(name) != std::string::npos, r.err.c_str());
    CHECK(r.err.find("mujoco") != std::string::npos);
  }
  const Run bad = sim("--plant mujocoo");
  LONGS_EQUAL(2, bad.status);
  CHECK_TEXT(bad.err.find("ideal, realistic, mujoco") != std::string::npos, bad.err.c_str());
}

TEST(MujocoPlant, ABrakedStopEndsAsOnTheProjectsPlant) {
  // SimulatedRobot turns the brakes on: the plant applies them as the same tanh torque, linearised
  // for MuJoCo like the drive's. The project's plant, measured: 15.02 mm in 0.054 s.
  char tmpl[] = "/tmp/robotenis-mujoco-stop-XXXXXX";
  CHECK(mkdtemp(tmpl) != nullptr);
  const std::string json = std::string(tmpl) + "/stop.json";
  const Run r = sim("--plant mujoco --bus can --fault heartbeat --json " + json);
  LONGS_EQUAL_TEXT(3, r.status, r.err.c_str());  // the motion was not completed
  const nlohmann::json stop = nlohmann::json::parse(slurp(json))["stop"];
  STRCMP_EQUAL("controlled_stop", stop["outcome"].get<std::string>().c_str());
  CHECK(stop["standstill"].get<bool>());
  DOUBLES_EQUAL(15.02, stop["stop_distance_mm"].get<double>(), 0.01);  // measured 15.022 mm
  DOUBLES_EQUAL(0.054, stop["stop_time_s"].get<double>(), 1e-9);
}
