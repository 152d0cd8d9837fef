#include "host_sim/mujoco/torque_comparison.hpp"

#include <algorithm>
#include <cmath>

namespace robotenis::mujoco {
namespace {

LoopResiduals worst(const LoopResiduals& a, const LoopResiduals& b) {
  return {std::max(a.position_m, b.position_m), std::max(a.velocity_m_s, b.velocity_m_s),
          std::max(a.acceleration_m_s2, b.acceleration_m_s2)};
}

}  // namespace

Result<TorqueComparison> compare_torques(MujocoRobot& robot, const RobotParams& params, const MotionPath& motion,
                                         double period_s) {
  const DeltaKinematics kin(params);
  const std::array<InverseDynamics, 3> dyn{InverseDynamics(params, kModels[0]), InverseDynamics(params, kModels[1]),
                                           InverseDynamics(params, kModels[2])};
  TorqueComparison out;
  const double duration = motion.duration_s();
  const auto steps = static_cast<long>(std::floor(duration / period_s + 1e-9));
  out.samples.reserve(static_cast<std::size_t>(steps) + 2);
  int hint = -1;
  for (long k = 0; k <= steps + 1; ++k) {
    double t = static_cast<double>(k) * period_s;
    if (t > duration - 1e-12) t = duration;
    hint = motion.piece_at(t, hint);
    const CartesianSample s = motion.eval(t, hint);
    const Result<JointMotion> j = kin.inverse_motion(s.p_m, s.v_m_s, s.a_m_s2);
    if (!j.ok()) return with_context(j.error(), "inverse kinematics failed at t = %g", t);
    TorqueSample row;
    row.t_s = t;
    row.p_m = s.p_m;
    const PoseTerms terms = kin.pose_terms(s.p_m, j->alpha_rad);
    for (std::size_t m = 0; m < kModels.size(); ++m) {
      const Result<DynamicsResult> d = dyn[m].compute(terms, *j, s.v_m_s, s.a_m_s2);
      if (!d.ok()) return with_context(d.error(), "inverse dynamics failed at t = %g", t);
      row.tau_model_Nm[m] = d->tau_Nm;
    }
    robot.set_state(s.p_m, s.v_m_s, s.a_m_s2, *j);
    const InverseResult mj = robot.inverse();
    row.tau_mujoco_Nm = mj.tau_Nm;
    out.worst_loops = worst(out.worst_loops, mj.loops);
    out.worst_force_residual = std::max(out.worst_force_residual, mj.force_residual);
    out.peak_mujoco_Nm = std::max(out.peak_mujoco_Nm, mj.tau_Nm.cwiseAbs().maxCoeff());
    out.samples.push_back(row);
    if (t == duration) break;
  }
  for (std::size_t m = 0; m < kModels.size(); ++m) {
    ModelGap& g = out.gaps[m];
    g.model = kModels[m];
    for (const TorqueSample& r : out.samples) {
      g.max_diff_Nm = std::max(g.max_diff_Nm, (r.tau_model_Nm[m] - r.tau_mujoco_Nm).cwiseAbs().maxCoeff());
    }
    g.max_diff_percent = out.peak_mujoco_Nm > 0.0 ? 100.0 * g.max_diff_Nm / out.peak_mujoco_Nm : 0.0;
  }
  return out;
}

}  // namespace robotenis::mujoco
