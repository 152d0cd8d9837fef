#include "host_sim/mujoco/mujoco_robot.hpp"

#include <cmath>
#include <cstring>
#include <vector>

#include <mujoco/mujoco.h>
#include <Eigen/Cholesky>
#include <Eigen/Geometry>
#include <Eigen/QR>

#include "host_sim/mujoco/mjcf.hpp"

namespace robotenis::mujoco {
namespace {

using Mat3 = Eigen::Matrix3d;
// The model's degrees of freedom: the three arms' hinges, the three forearms' ball joints, the
// platform's three slides. Fixed-size matrices throughout: the project builds Eigen with
// EIGEN_NO_MALLOC (the firmware's rule), which a dynamic matrix breaks in the builds with assertions.
constexpr int kNv = kNumArms + 3 * kNumArms + 3;
constexpr int kUnknowns = kNumArms + 3 * kNumArms;  // the motor torques and the loops' forces
using VecNv = Eigen::Matrix<double, kNv, 1>;
using MatA = Eigen::Matrix<double, kNv, kUnknowns>;
using VecUnknowns = Eigen::Matrix<double, kUnknowns, 1>;
using MatLoops = Eigen::Matrix<double, 3 * kNumArms, kNv>;
using VecLoops = Eigen::Matrix<double, 3 * kNumArms, 1>;

constexpr const char* kFileName = "robotenis.xml";
constexpr int kFkStages = 20;
constexpr int kFkIterations = 30;
constexpr double kFkTolerance_m = 1e-12;

std::size_t idx(int i) { return static_cast<std::size_t>(i); }

Vec3 radial(const RobotParams& p, int arm) {
  const double th = p.geometry.arm_azimuth_rad[idx(arm)];
  return {std::cos(th), std::sin(th), 0.0};
}

Vec3 hinge_axis(const RobotParams& p, int arm) {
  const Vec3 w = radial(p, arm);
  return {w.y(), -w.x(), 0.0};
}

Mat3 quat_matrix(const Eigen::Vector4d& q) { return Eigen::Quaterniond(q[0], q[1], q[2], q[3]).toRotationMatrix(); }

int id_of(const mjModel* m, mjtObj type, const std::string& name) { return mj_name2id(m, type, name.c_str()); }

Vec3 vec(const mjtNum* v) { return {v[0], v[1], v[2]}; }

/// Row `id` of a MuJoCo array of `width` numbers a row.
template <typename T>
T* at(T* array, int width, int id) {
  return array + static_cast<std::ptrdiff_t>(width) * id;
}

}  // namespace

Result<std::unique_ptr<MujocoRobot>> MujocoRobot::load(const RobotParams& params) {
  ROBOTENIS_ASSIGN_OR_RETURN(std::string xml, generate_mjcf(params));
  auto vfs = std::make_unique<mjVFS>();
  mj_defaultVFS(vfs.get());
  if (mj_makeEmptyFileVFS(vfs.get(), kFileName, static_cast<int>(xml.size())) != 0) {
    return make_error(Status::kInvalidArgument, "MuJoCo: cannot make the model's file in memory");
  }
  const int f = mj_findFileVFS(vfs.get(), kFileName);
  std::memcpy(vfs->filedata[f], xml.data(), xml.size());
  char err[1000] = "";
  mjModel* m = mj_loadXML(kFileName, vfs.get(), err, sizeof err);
  mj_deleteVFS(vfs.get());
  if (m == nullptr) return make_error(Status::kInvalidArgument, "MuJoCo refuses the generated model: %s", err);
  if (m->nv != kNv) {
    const int nv = m->nv;
    mj_deleteModel(m);
    return make_error(Status::kInvalidArgument, "MuJoCo: the generated model has %d degrees of freedom, not %d", nv,
                      kNv);
  }
  mjData* d = mj_makeData(m);
  if (d == nullptr) {
    mj_deleteModel(m);
    return make_error(Status::kInvalidArgument, "MuJoCo: cannot make the model's data");
  }
  // The closed loops are imposed by the least-squares projection of inverse(), not by
  // MuJoCo's soft constraint solver.
  m->opt.disableflags |= mjDSBL_CONSTRAINT;
  return std::unique_ptr<MujocoRobot>(new MujocoRobot(params, std::move(xml), m, d));
}

MujocoRobot::MujocoRobot(const RobotParams& params, std::string mjcf, mjModel* m, mjData* d)
    : params_(params), mjcf_(std::move(mjcf)), m_(m), d_(d) {
  index_model();
}

MujocoRobot::~MujocoRobot() {
  mj_deleteData(d_);
  mj_deleteModel(m_);
}

void MujocoRobot::index_model() {
  for (int i = 0; i < kNumArms; ++i) {
    const int h = id_of(m_, mjOBJ_JOINT, hinge_name(i));
    const int b = id_of(m_, mjOBJ_JOINT, ball_name(i));
    hinge_dof_[i] = m_->jnt_dofadr[h];
    hinge_qpos_[i] = m_->jnt_qposadr[h];
    ball_dof_[i] = m_->jnt_dofadr[b];
    ball_qpos_[i] = m_->jnt_qposadr[b];
    forearm_body_[i] = id_of(m_, mjOBJ_BODY, forearm_body_name(i));
    end_site_[i] = id_of(m_, mjOBJ_SITE, forearm_end_site(i));
    platform_site_[i] = id_of(m_, mjOBJ_SITE, platform_site(i));
    const mjtNum* q = at(m_->body_quat, 4, forearm_body_[i]);
    home_rot_[i] = quat_matrix(Eigen::Vector4d(q[0], q[1], q[2], q[3]));
  }
  for (int k = 0; k < 3; ++k) {
    const int s = id_of(m_, mjOBJ_JOINT, kSlideNames[k]);
    slide_dof_[k] = m_->jnt_dofadr[s];
    slide_qpos_[k] = m_->jnt_qposadr[s];
  }
  platform_body_ = id_of(m_, mjOBJ_BODY, kPlatformBody);
}

int MujocoRobot::nv() const { return m_->nv; }
int MujocoRobot::nq() const { return m_->nq; }
const double* MujocoRobot::open_tree_forces() const { return d_->qfrc_inverse; }

double MujocoRobot::total_mass() const {
  double sum = 0.0;
  for (int b = 1; b < m_->nbody; ++b) sum += m_->body_mass[b];
  return sum;
}

Vec3 MujocoRobot::body_position(const std::string& body) const {
  return vec(at(d_->xpos, 3, id_of(m_, mjOBJ_BODY, body)));
}

Vec3 MujocoRobot::site_position(const std::string& site) const {
  return vec(at(d_->site_xpos, 3, id_of(m_, mjOBJ_SITE, site)));
}

void MujocoRobot::set_state(const Vec3& p, const Vec3& v, const Vec3& a, const JointMotion& joint) {
  const Geometry& g = params_.geometry;
  const double la = g.arm_length_m;
  const double lb = g.forearm_length_m;
  for (int k = 0; k < 3; ++k) {
    d_->qpos[slide_qpos_[k]] = p[k];
    d_->qvel[slide_dof_[k]] = v[k];
    d_->qacc[slide_dof_[k]] = a[k];
  }
  for (int i = 0; i < kNumArms; ++i) {
    const double al = joint.alpha_rad[i];
    const double ad = joint.alpha_dot_rad_s[i];
    const double add = joint.alpha_ddot_rad_s2[i];
    d_->qpos[hinge_qpos_[i]] = al;
    d_->qvel[hinge_dof_[i]] = ad;
    d_->qacc[hinge_dof_[i]] = add;
    const Vec3 w = radial(params_, i);
    const Vec3 z(0.0, 0.0, 1.0);
    const Vec3 axis = hinge_axis(params_, i);
    const Vec3 b = g.base_radius_m * w + la * (std::cos(al) * w + std::sin(al) * z);
    const Vec3 e = la * (-std::sin(al) * w + std::cos(al) * z);
    const Vec3 e2 = -la * (std::cos(al) * w + std::sin(al) * z);
    const Vec3 d = p + g.platform_radius_m * w - b;
    const Vec3 u = d.normalized();
    const Vec3 u_dot = (v - e * ad) / lb;
    const Vec3 u_ddot = (a - e * add - e2 * (ad * ad)) / lb;
    const Vec3 omega = u.cross(u_dot);  // the rod's angular velocity, no spin
    const Vec3 omega_dot = u.cross(u_ddot);
    // The forearm's frame: its default (home) frame carried by the arm, then the ball's turn.
    const Mat3 r_default = Eigen::AngleAxisd(al, axis).toRotationMatrix() * home_rot_[i];
    const Eigen::Vector4d q = quat_z_to(r_default.transpose() * u);
    const Mat3 r_forearm = r_default * quat_matrix(q);
    for (int k = 0; k < 4; ++k) d_->qpos[ball_qpos_[i] + k] = q[k];
    // Ball dofs: the angular velocity relative to the arm, in the forearm's frame, and its
    // time derivative in that frame (MuJoCo's cdof_dot = parent velocity x cdof).
    const Vec3 arm_omega = ad * axis;
    const Vec3 rel = omega - arm_omega;
    const Vec3 qv = r_forearm.transpose() * rel;
    const Vec3 qa = r_forearm.transpose() * (omega_dot - add * axis - arm_omega.cross(rel));
    for (int k = 0; k < 3; ++k) {
      d_->qvel[ball_dof_[i] + k] = qv[k];
      d_->qacc[ball_dof_[i] + k] = qa[k];
    }
  }
  // Kinematics, com, velocities; not mj_forward, which would overwrite qacc.
  mj_fwdPosition(m_, d_);
  mj_fwdVelocity(m_, d_);
}

LoopResiduals MujocoRobot::loop_residuals() {
  LoopResiduals r;
  // Accelerations from qacc (MuJoCo's cacc); gravity offsets both ends alike.
  mj_rnePostConstraint(m_, d_);
  for (int i = 0; i < kNumArms; ++i) {
    mjtNum v1[6];
    mjtNum v2[6];
    mjtNum a1[6];
    mjtNum a2[6];
    mj_objectVelocity(m_, d_, mjOBJ_SITE, end_site_[i], v1, 0);
    mj_objectVelocity(m_, d_, mjOBJ_SITE, platform_site_[i], v2, 0);
    mj_objectAcceleration(m_, d_, mjOBJ_SITE, end_site_[i], a1, 0);
    mj_objectAcceleration(m_, d_, mjOBJ_SITE, platform_site_[i], a2, 0);
    const Vec3 dp = vec(at(d_->site_xpos, 3, end_site_[i])) - vec(at(d_->site_xpos, 3, platform_site_[i]));
    r.position_m = std::max(r.position_m, dp.norm());
    r.velocity_m_s = std::max(r.velocity_m_s, (vec(v1 + 3) - vec(v2 + 3)).norm());
    r.acceleration_m_s2 = std::max(r.acceleration_m_s2, (vec(a1 + 3) - vec(a2 + 3)).norm());
  }
  return r;
}

InverseResult MujocoRobot::inverse() {
  const int nv = m_->nv;
  mj_inverse(m_, d_);  // qfrc_inverse = M qacc + c - g of the open tree (constraints off)
  const Eigen::Map<const VecNv> q_inv(d_->qfrc_inverse);
  // [B  J^T] (tau, f) = qfrc_inverse
  MatA a = MatA::Zero();
  std::vector<mjtNum> jac_end(static_cast<std::size_t>(3 * nv));
  std::vector<mjtNum> jac_plat(static_cast<std::size_t>(3 * nv));
  for (int i = 0; i < kNumArms; ++i) {
    a(hinge_dof_[i], i) = 1.0;
    const mjtNum* point = at(d_->site_xpos, 3, end_site_[i]);
    mj_jac(m_, d_, jac_end.data(), nullptr, point, forearm_body_[i]);
    mj_jac(m_, d_, jac_plat.data(), nullptr, point, platform_body_);
    for (int r = 0; r < 3; ++r) {
      for (int c = 0; c < nv; ++c) {
        // f acts on the forearm's end, -f on the platform.
        a(c, kNumArms + 3 * i + r) = jac_end[idx(r * nv + c)] - jac_plat[idx(r * nv + c)];
      }
    }
  }
  const VecUnknowns x = a.colPivHouseholderQr().solve(q_inv);
  InverseResult out;
  out.force_residual = (a * x - q_inv).cwiseAbs().maxCoeff();
  for (int i = 0; i < kNumArms; ++i) {
    out.tau_Nm[i] = x[i];
    out.loop_force_N[i] = x.segment<3>(kNumArms + 3 * i);
  }
  out.loops = loop_residuals();
  return out;
}

Result<Vec3> MujocoRobot::forward_kinematics(const Vec3& alpha_rad) {
  const int nv = m_->nv;
  mj_resetData(m_, d_);  // home: qpos0 closes the loops at alpha = 0
  std::vector<mjtNum> jac_end(static_cast<std::size_t>(3 * nv));
  std::vector<mjtNum> jac_plat(static_cast<std::size_t>(3 * nv));
  double residual = 0.0;
  // From home to alpha in small steps of the arms (so that Gauss-Newton stays on the
  // branch below the base), closing the loops after each.
  for (int stage = 1; stage <= kFkStages; ++stage) {
    for (int i = 0; i < kNumArms; ++i) d_->qpos[hinge_qpos_[i]] = alpha_rad[i] * stage / kFkStages;
    for (int it = 0; it < kFkIterations; ++it) {
      mj_kinematics(m_, d_);
      mj_comPos(m_, d_);
      MatLoops j = MatLoops::Zero();
      VecLoops err = VecLoops::Zero();
      for (int i = 0; i < kNumArms; ++i) {
        const mjtNum* point = at(d_->site_xpos, 3, end_site_[i]);
        mj_jac(m_, d_, jac_end.data(), nullptr, point, forearm_body_[i]);
        mj_jac(m_, d_, jac_plat.data(), nullptr, point, platform_body_);
        for (int r = 0; r < 3; ++r) {
          err[3 * i + r] = point[r] - at(d_->site_xpos, 3, platform_site_[i])[r];
          for (int c = 0; c < nv; ++c) j(3 * i + r, c) = jac_end[idx(r * nv + c)] - jac_plat[idx(r * nv + c)];
        }
      }
      residual = err.cwiseAbs().maxCoeff();
      if (residual < kFkTolerance_m) break;
      // The arms are held: their columns out; the minimum-norm step of the rest.
      for (int i = 0; i < kNumArms; ++i) j.col(hinge_dof_[i]).setZero();
      // The minimum-norm step J^T (J J^T)^-1 (-err): the loops' Jacobian has full row rank off the singularities.
      const VecLoops y = (j * j.transpose()).ldlt().solve(-err);
      const VecNv step = j.transpose() * y;
      std::vector<mjtNum> dq(step.data(), step.data() + nv);
      mj_integratePos(m_, d_->qpos, dq.data(), 1.0);
    }
    if (!(residual < kFkTolerance_m)) break;
  }
  if (!(residual < kFkTolerance_m)) {
    return make_error(Status::kUnreachable, "MuJoCo's loops did not close at these arm angles (residual %g m)",
                      residual);
  }
  return vec(at(d_->xpos, 3, platform_body_));
}

}  // namespace robotenis::mujoco
