// mcu_golden: the control core on the Cortex-M7 against the host build.
// Replays every golden case (golden_data.cpp, written by the host's
// make_golden), recomputes it here and compares: the same status, and every
// number within kRelativeTolerance of the host's, relative to the size of the
// vector it belongs to. Prints one line per family and exits 0 when all agree.
#include <cmath>
#include <cstdint>

#include "common/console.hpp"
#include "common/runtime.hpp"
#include "golden/golden_cases.hpp"

namespace robotenis::mcu {
namespace {

using namespace golden;

/// Different libm, same algorithms: the host and the target may differ in
/// the last bits of a transcendental function, amplified a little by the
/// kinematics; 1e-12 relative is about 4500 ulp.
constexpr double kRelativeTolerance = 1e-12;
/// Errors are printed in units of 1e-18 (integers: the image has no printf).
constexpr double kPrintScale = 1e18;
constexpr double kPrintCap = 1e19;  // within the range of a uint64

struct Tally {
  const char* name;
  std::uint32_t cases = 0;
  std::uint32_t failures = 0;
  double max_relative_error = 0.0;
  std::int32_t first_failure = -1;
};

/// max |got - want| / max(max |want|, floor) over a vector; 0 when equal.
/// `floor` is the quantity's own scale where a vector may pass through zero.
double relative_error(const double (&got)[3], const double (&want)[3], double floor = 0.0) {
  double diff = 0.0;
  double scale = floor;
  for (int i = 0; i < kNumArms; ++i) {
    diff = std::fmax(diff, std::fabs(got[i] - want[i]));
    scale = std::fmax(scale, std::fabs(want[i]));
  }
  if (diff == 0.0) {
    return 0.0;
  }
  return scale > 0.0 ? diff / scale : HUGE_VAL;
}

void record(Tally& t, std::int32_t index, bool ok) {
  ++t.cases;
  if (!ok) {
    ++t.failures;
    if (t.first_failure < 0) {
      t.first_failure = index;
    }
  }
}

bool close(Tally& t, const double (&got)[3], const double (&want)[3], double floor = 0.0) {
  const double e = relative_error(got, want, floor);
  t.max_relative_error = std::fmax(t.max_relative_error, e);
  return e <= kRelativeTolerance;
}

bool report(const Tally& t) {
  put(t.failures == 0 ? "PASS " : "FAIL ");
  put(t.name);
  put(" cases=");
  put_u64(t.cases);
  put(" failures=");
  put_u64(t.failures);
  put(" max_rel_err_e18=");
  put_u64(static_cast<std::uint64_t>(std::fmin(t.max_relative_error * kPrintScale, kPrintCap)));
  if (t.first_failure >= 0) {
    put(" first_failure=");
    put_i64(t.first_failure);
  }
  put("\n");
  return t.failures == 0 && t.cases > 0;
}

bool check_kinematics(const DeltaKinematics& kin) {
  Tally ik{"inverse_kinematics"};
  for (int i = 0; i < kIkCount; ++i) {
    IkCase c = kIkCases[i];
    compute(kin, c);
    record(ik, i, c.status == kIkCases[i].status && close(ik, c.alpha_rad, kIkCases[i].alpha_rad));
  }
  Tally fk{"forward_kinematics"};
  for (int i = 0; i < kFkCount; ++i) {
    FkCase c = kFkCases[i];
    compute(kin, c);
    record(fk, i, c.status == kFkCases[i].status && close(fk, c.p_m, kFkCases[i].p_m));
  }
  Tally jm{"joint_motion"};
  for (int i = 0; i < kJointMotionCount; ++i) {
    JointMotionCase c = kJointMotionCases[i];
    compute(kin, c);
    const JointMotionCase& w = kJointMotionCases[i];
    const bool ok = close(jm, c.alpha_rad, w.alpha_rad) & close(jm, c.alpha_dot_rad_s, w.alpha_dot_rad_s) &
                    close(jm, c.alpha_ddot_rad_s2, w.alpha_ddot_rad_s2);
    record(jm, i, c.status == w.status && ok);
  }
  const bool ok_ik = report(ik);
  const bool ok_fk = report(fk);
  const bool ok_jm = report(jm);
  return ok_ik && ok_fk && ok_jm;
}

bool check_dynamics(const DeltaKinematics& kin, const RobotParams& params) {
  static const char* const kNames[kDynamicsModels] = {"dynamics_full", "dynamics_lumped", "dynamics_massless"};
  Tally t[kDynamicsModels] = {{kNames[0]}, {kNames[1]}, {kNames[2]}};
  for (int i = 0; i < kDynamicsCount; ++i) {
    DynamicsCase c = kDynamicsCases[i];
    compute(kin, params, c);
    const DynamicsCase& w = kDynamicsCases[i];
    for (int m = 0; m < kDynamicsModels; ++m) {
      const bool ok = close(t[m], c.tau_Nm[m], w.tau_Nm[m]) & close(t[m], c.lambda[m], w.lambda[m]);
      record(t[m], i, c.status[m] == w.status[m] && ok);
    }
  }
  bool all = true;
  for (const Tally& m : t) {
    all = report(m) && all;
  }
  return all;
}

/// The largest magnitude of one quantity (`field`) over the trajectory samples.
double peak(const double (TrajectoryCase::*field)[3]) {
  double m = 0.0;
  for (int i = 0; i < kTrajectoryCount; ++i) {
    for (double v : kTrajectoryCases[i].*field) {
      m = std::fmax(m, std::fabs(v));
    }
  }
  return m;
}

// Velocity, acceleration and jerk pass through zero along a segment, where
// their own size is no measure (the jerk's polynomial cancels near its roots,
// and the target's fused multiply-adds round differently from the host's
// separate ones): they are compared relative to their peak along the motion.
bool check_trajectory() {
  static Motion motion;  // 16 KB: static, not on the stack
  Tally seg{"segment_durations"};
  Tally tr{"trajectory"};
  if (!build_motion(kMotion, motion).ok()) {
    record(seg, 0, false);
    return report(seg);
  }
  for (int i = 0; i < motion.segment_count(); ++i) {
    const double got[3] = {motion.segment(i).duration_s(), 0.0, 0.0};
    const double want[3] = {kSegmentDurations_s[i], 0.0, 0.0};
    record(seg, i, close(seg, got, want));
  }
  const double v_peak = peak(&TrajectoryCase::v_m_s);
  const double a_peak = peak(&TrajectoryCase::a_m_s2);
  const double j_peak = peak(&TrajectoryCase::j_m_s3);
  for (int i = 0; i < kTrajectoryCount; ++i) {
    TrajectoryCase c = kTrajectoryCases[i];
    compute(motion, c);
    const TrajectoryCase& w = kTrajectoryCases[i];
    const bool ok = close(tr, c.p_m, w.p_m) & close(tr, c.v_m_s, w.v_m_s, v_peak) &
                    close(tr, c.a_m_s2, w.a_m_s2, a_peak) & close(tr, c.j_m_s3, w.j_m_s3, j_peak);
    record(tr, i, ok);
  }
  const bool ok_seg = report(seg) && seg.cases == static_cast<std::uint32_t>(kMotion.count - 1);
  const bool ok_tr = report(tr);
  return ok_seg && ok_tr;
}

bool check_control(const RobotParams& params) {
  Tally t{"control_law"};
  for (int i = 0; i < kControlCount; ++i) {
    ControlCase c = kControlCases[i];
    compute(params, c);
    const ControlCase& w = kControlCases[i];
    bool ok = true;
    for (int f = 0; f < kControlForms; ++f) {
      ok = close(t, c.velocity_ref_rad_s[f], w.velocity_ref_rad_s[f]) && ok;
      for (int a = 0; a < kNumArms; ++a) {
        ok = ok && c.clamped[f][a] == w.clamped[f][a];
      }
    }
    record(t, i, ok);
  }
  return report(t);
}

// The comparison must be able to fail: a case off by 1e-10 relative is refused.
bool check_comparator() {
  Tally t{"comparator_self_check"};
  IkCase off = kIkCases[0];
  off.alpha_rad[1] *= 1.0 + 1e-10;
  const bool refuses_value = !close(t, off.alpha_rad, kIkCases[0].alpha_rad);
  const bool accepts_equal = close(t, kIkCases[0].alpha_rad, kIkCases[0].alpha_rad);
  t.max_relative_error = 0.0;
  record(t, 0, refuses_value && accepts_equal);
  return report(t);
}

}  // namespace
}  // namespace robotenis::mcu

int mcu_main() {
  using namespace robotenis;
  using namespace robotenis::mcu;
  put("mcu_golden: the control core on the Cortex-M7 against the host build\n");
  const RobotParams params{};
  const DeltaKinematics kin(params);
  const bool ok_kin = check_kinematics(kin);
  const bool ok_dyn = check_dynamics(kin, params);
  const bool ok_traj = check_trajectory();
  const bool ok_ctl = check_control(params);
  const bool ok_cmp = check_comparator();
  put_kv("stack_high_water_bytes", stack_high_water_bytes());
  const bool ok_stack = !stack_exhausted();
  const bool ok = ok_kin && ok_dyn && ok_traj && ok_ctl && ok_cmp && ok_stack;
  put(ok ? "mcu_golden: PASS\n" : "mcu_golden: FAIL\n");
  return static_cast<int>(ok ? kExitOk : kExitTestFailed);
}
