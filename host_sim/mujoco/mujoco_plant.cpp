#include "host_sim/mujoco/mujoco_plant.hpp"

#include <cmath>

#include <mujoco/mujoco.h>

#include "host_sim/mujoco/mjcf.hpp"
#include "host_sim/mujoco/mujoco_robot.hpp"

namespace robotenis::mujoco {
namespace {

using host_sim::Vec6;

// The loops' equality constraints: impedance near 1 (MuJoCo's constraint force then
// delivers all but 1e-4 of the acceleration the loop needs) at every violation.
constexpr double kSolimp[mjNIMP] = {0.9999, 0.9999, 0.001, 0.5, 2.0};
// solref's time constant in substeps: 2 is the smallest MuJoCo keeps stable (mjDSBL_REFSAFE).
constexpr double kSolrefSteps = 2.0;
constexpr double kSolverTolerance = 1e-10;
constexpr int kSolverIterations = 100;

class MujocoEngine final : public host_sim::MultibodyEngine {
 public:
  explicit MujocoEngine(std::unique_ptr<MujocoRobot> robot) : robot_(std::move(robot)) {
    m_ = robot_->model();
    d_ = robot_->data();
    for (int i = 0; i < kNumArms; ++i) {
      const int h = mj_name2id(m_, mjOBJ_JOINT, hinge_name(i).c_str());
      hinge_dof_[i] = m_->jnt_dofadr[h];
      hinge_qpos_[i] = m_->jnt_qposadr[h];
      end_site_[i] = mj_name2id(m_, mjOBJ_SITE, forearm_end_site(i).c_str());
      platform_site_[i] = mj_name2id(m_, mjOBJ_SITE, platform_site(i).c_str());
    }
    for (int k = 0; k < 3; ++k) {
      const int s = mj_name2id(m_, mjOBJ_JOINT, kSlideNames[k]);
      slide_dof_[k] = m_->jnt_dofadr[s];
      slide_qpos_[k] = m_->jnt_qposadr[s];
    }
  }

  void configure(double h) {
    mjOption& o = m_->opt;
    o.timestep = h;
    o.integrator = mjINT_RK4;
    o.tolerance = kSolverTolerance;
    o.iterations = kSolverIterations;
    o.disableflags &= ~mjDSBL_CONSTRAINT;  // MujocoRobot::load turned them off for the inverse dynamics
    o.enableflags |= mjENBL_ENERGY;
    for (int e = 0; e < m_->neq; ++e) {
      mjtNum* ref = m_->eq_solref + static_cast<std::ptrdiff_t>(mjNREF) * e;
      ref[0] = kSolrefSteps * h;
      ref[1] = 1.0;
      mjtNum* imp = m_->eq_solimp + static_cast<std::ptrdiff_t>(mjNIMP) * e;
      for (int k = 0; k < mjNIMP; ++k) imp[k] = kSolimp[k];
    }
  }

  Result<void> reset(const Vec6& q, const Vec6& qd) override {
    mj_resetData(m_, d_);
    JointMotion joint{};
    for (int i = 0; i < kNumArms; ++i) {
      joint.alpha_rad[i] = q(3 + i);
      joint.alpha_dot_rad_s[i] = qd(3 + i);
    }
    robot_->set_state(q.head<3>(), qd.head<3>(), Vec3::Zero(), joint);
    mju_zero(d_->qacc, m_->nv);
    update_residual();
    if (!(residual_m_ < 1e-9)) {
      return make_error(Status::kInvalidArgument, "MuJoCo plant: the reset state leaves the loops %g m open",
                        residual_m_);
    }
    mj_forward(m_, d_);  // the constraint forces of the first step start from this state's
    return {};
  }

  bool step(double h, const Vec3& tau, const Vec3& slope, Vec6& q, Vec6& qd) override {
    if (h != m_->opt.timestep) return false;  // made for another substep
    // τ0 + s (ω − ω0) = (τ0 − s ω0) − s ω: the constant part applied, the rest as the hinge's
    // damping −s, which MuJoCo evaluates at each RK4 stage (a passive force).
    Vec3 held;
    for (int i = 0; i < kNumArms; ++i) {
      held[i] = tau[i] - slope[i] * d_->qvel[hinge_dof_[i]];
      m_->dof_damping[hinge_dof_[i]] = -slope[i];
    }
    apply(held);
    mj_step(m_, d_);
    read(q, qd);
    // mj_step leaves the kinematics of the state it started from: the new state's for the residual.
    mj_kinematics(m_, d_);
    update_residual();
    return q.allFinite() && qd.allFinite();
  }

  void accelerations(const Vec3& tau, Vec6& qdd) override {
    for (int i = 0; i < kNumArms; ++i) m_->dof_damping[hinge_dof_[i]] = 0.0;
    apply(tau);
    mj_forward(m_, d_);
    for (int k = 0; k < 3; ++k) qdd(k) = d_->qacc[slide_dof_[k]];
    for (int i = 0; i < kNumArms; ++i) qdd(3 + i) = d_->qacc[hinge_dof_[i]];
  }

  double loop_residual_m() const override { return residual_m_; }

  double energy_J() override {
    mj_forward(m_, d_);  // energy at the current state (mjENBL_ENERGY)
    return d_->energy[0] + d_->energy[1];
  }

 private:
  void apply(const Vec3& tau) {
    mju_zero(d_->qfrc_applied, m_->nv);
    for (int i = 0; i < kNumArms; ++i) d_->qfrc_applied[hinge_dof_[i]] = tau[i];
  }

  void read(Vec6& q, Vec6& qd) const {
    for (int k = 0; k < 3; ++k) {
      q(k) = d_->qpos[slide_qpos_[k]];
      qd(k) = d_->qvel[slide_dof_[k]];
    }
    for (int i = 0; i < kNumArms; ++i) {
      q(3 + i) = d_->qpos[hinge_qpos_[i]];
      qd(3 + i) = d_->qvel[hinge_dof_[i]];
    }
  }

  void update_residual() {
    residual_m_ = 0.0;
    for (int i = 0; i < kNumArms; ++i) {
      const mjtNum* a = d_->site_xpos + static_cast<std::ptrdiff_t>(3) * end_site_[i];
      const mjtNum* b = d_->site_xpos + static_cast<std::ptrdiff_t>(3) * platform_site_[i];
      residual_m_ = std::max(residual_m_, std::hypot(a[0] - b[0], a[1] - b[1], a[2] - b[2]));
    }
  }

  std::unique_ptr<MujocoRobot> robot_;
  mjModel* m_ = nullptr;
  mjData* d_ = nullptr;
  int hinge_dof_[kNumArms]{};
  int hinge_qpos_[kNumArms]{};
  int slide_dof_[3]{};
  int slide_qpos_[3]{};
  int end_site_[kNumArms]{};
  int platform_site_[kNumArms]{};
  double residual_m_ = 0.0;
};

class MujocoEngineFactory final : public host_sim::MultibodyEngineFactory {
 public:
  Result<std::unique_ptr<host_sim::MultibodyEngine>> make(const RobotParams& scaled, double substep_s) const override {
    ROBOTENIS_ASSIGN_OR_RETURN(std::unique_ptr<MujocoRobot> robot, MujocoRobot::load(scaled));
    auto engine = std::make_unique<MujocoEngine>(std::move(robot));
    engine->configure(substep_s);
    return std::unique_ptr<host_sim::MultibodyEngine>(std::move(engine));
  }
  const char* name() const override { return "mujoco"; }
};

}  // namespace

std::shared_ptr<const host_sim::MultibodyEngineFactory> mujoco_engine_factory() {
  return std::make_shared<const MujocoEngineFactory>();
}

}  // namespace robotenis::mujoco
