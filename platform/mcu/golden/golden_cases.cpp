#include "golden/golden_cases.hpp"

#include <utility>

namespace robotenis::mcu::golden {
namespace {

Vec3 vec(const double (&a)[3]) { return Vec3(a[0], a[1], a[2]); }

void store(const Vec3& v, double (&out)[3]) {
  for (int i = 0; i < kNumArms; ++i) {
    out[i] = v[i];
  }
}

std::uint8_t code(Status s) { return static_cast<std::uint8_t>(s); }

constexpr DynamicsModel kModels[kDynamicsModels] = {DynamicsModel::kFull, DynamicsModel::kLumped,
                                                    DynamicsModel::kMassless};
constexpr ControlForm kForms[kControlForms] = {ControlForm::kFfpd, ControlForm::kFfpdVel, ControlForm::kPdVel,
                                               ControlForm::kPd};

// ControlLaw::make takes the drive's K_V and velocity limit either from the
// gains or, where RobotParams::drive is their one owner, as a second
// argument: the overload that compiles is the one the core has.
template <typename Law, typename Gains>
auto make_law(const Gains& gains, const RobotParams& params, int) -> decltype(Law::make(gains, params.drive)) {
  return Law::make(gains, params.drive);
}
template <typename Law, typename Gains>
auto make_law(Gains gains, const RobotParams& params, long) -> decltype(Law::make(gains)) {
  gains.velocity_gain_Nms_per_rad = params.drive.velocity_gain_Nms_per_rad;
  gains.velocity_limit_rad_s = params.drive.velocity_limit_rad_s;
  return Law::make(gains);
}

}  // namespace

void compute(const DeltaKinematics& kin, IkCase& c) {
  const Result<Vec3> r = kin.inverse(vec(c.p_m));
  c.status = code(r.status());
  store(r.ok() ? r.value() : Vec3::Zero(), c.alpha_rad);
}

void compute(const DeltaKinematics& kin, FkCase& c) {
  const Result<Vec3> r = kin.forward(vec(c.alpha_rad));
  c.status = code(r.status());
  store(r.ok() ? r.value() : Vec3::Zero(), c.p_m);
}

void compute(const DeltaKinematics& kin, JointMotionCase& c) {
  const Result<JointMotion> r = kin.inverse_motion(vec(c.p_m), vec(c.v_m_s), vec(c.a_m_s2));
  c.status = code(r.status());
  const JointMotion j = r.ok() ? r.value() : JointMotion{};
  store(j.alpha_rad, c.alpha_rad);
  store(j.alpha_dot_rad_s, c.alpha_dot_rad_s);
  store(j.alpha_ddot_rad_s2, c.alpha_ddot_rad_s2);
}

void compute(const DeltaKinematics& kin, const RobotParams& params, DynamicsCase& c) {
  for (int m = 0; m < kDynamicsModels; ++m) {
    const InverseDynamics dyn(params, kModels[m]);
    const Result<DynamicsResult> r = dyn.compute(kin, vec(c.p_m), vec(c.v_m_s), vec(c.a_m_s2));
    c.status[m] = code(r.status());
    const DynamicsResult d = r.ok() ? r.value() : DynamicsResult{};
    store(d.tau_Nm, c.tau_Nm[m]);
    store(d.lambda, c.lambda[m]);
  }
}

void compute(const Motion& motion, TrajectoryCase& c) {
  const CartesianSample s = motion.eval(c.t_s);
  store(s.p_m, c.p_m);
  store(s.v_m_s, c.v_m_s);
  store(s.a_m_s2, c.a_m_s2);
  store(s.j_m_s3, c.j_m_s3);
}

void compute(const RobotParams& params, ControlCase& c) {
  ControlInput in;
  in.alpha_d_rad = vec(c.alpha_d_rad);
  in.alpha_dot_d_rad_s = vec(c.alpha_dot_d_rad_s);
  in.alpha_dot_ff_rad_s = vec(c.alpha_dot_ff_rad_s);
  in.tau_d_Nm = vec(c.tau_d_Nm);
  in.alpha_rad = vec(c.alpha_rad);
  in.alpha_dot_rad_s = vec(c.alpha_dot_rad_s);
  for (int f = 0; f < kControlForms; ++f) {
    ControlGains gains{};
    gains.form = kForms[f];
    const Result<ControlLaw> law = make_law<ControlLaw>(gains, params, 0);
    const ControlOutput out = law.ok() ? law.value().update(in) : ControlOutput{};
    store(out.velocity_ref_rad_s, c.velocity_ref_rad_s[f]);
    for (int i = 0; i < kNumArms; ++i) {
      c.clamped[f][i] = out.clamped[static_cast<std::size_t>(i)] ? 1 : 0;
    }
  }
}

Result<void> build_motion(const MotionSpec& spec, Motion& motion) {
  Vec3 points[kMaxSpecWaypoints];
  if (spec.count > kMaxSpecWaypoints) {
    return Status::kCapacityExceeded;
  }
  for (int i = 0; i < spec.count; ++i) {
    points[i] = vec(spec.waypoints_m[i]);
  }
  return motion.build(points, spec.count, spec.v_max_m_s, spec.a_max_m_s2);
}

}  // namespace robotenis::mcu::golden
