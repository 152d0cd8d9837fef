// The loop's stability boundary and the stops, measured in the host
// simulation (an independent plant: forward multibody dynamics behind the
// velocity-servo drives) rather than in the controller's own model.
//
// Stability: the robot holds at a pose after a 10 mm nudge; a gain is
// unstable there if the run ends in a following-error stop or the joint error
// keeps growing during the hold. The boundary found by bisection is compared
// with LoopStability's prediction for the eigenvalues of the mass matrix at
// that pose (robustness 1: the loop itself, no margin).
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include "control/loop_stability.hpp"
#include "controller/controller.hpp"
#include "host_sim/simulation.hpp"

#include <Eigen/Eigenvalues>

#include <CppUTest/TestHarness.h>

using namespace robotenis;
using robotenis::host_sim::LogRow;
using robotenis::host_sim::SimOptions;
using robotenis::host_sim::SimSummary;

namespace {

constexpr double kNudge_m = 0.010;
constexpr double kHold_s = 0.6;

struct Probe {
  Vec3 pose;
  Motion motion;
};

Motion nudge_at(const Vec3& p) {
  Motion m;
  const Vec3 w[2] = {p, p + Vec3(kNudge_m, 0.0, 0.0)};
  CHECK(m.build(w, 2, 0.2, 5.0).ok());
  return m;
}

// True if the loop with (kp, kd) does not settle at the motion's end.
bool unstable_in_sim(const Motion& motion, double kp, double kd) {
  SimOptions o;
  o.controller.gains.kp_per_s = kp;
  o.controller.gains.kd = kd;
  o.controller.refuse_unstable_gains = false;
  o.controller.settle_s = kHold_s;
  SimSummary s;
  std::vector<LogRow> log;
  const Result<void> r = host_sim::run_simulation(RobotParams{}, motion, o, s, &log);
  CHECK_TEXT(r.ok(), r.error().what);
  if (!s.completed) return true;  // a following-error stop: the loop ran away
  // The joint error over the first and the last third of the hold.
  const double end = log.back().t_s;
  double early = 0.0;
  double late = 0.0;
  for (const LogRow& row : log) {
    const double age = end - row.t_s;
    double e = 0.0;
    for (std::size_t i = 0; i < 3; ++i) e = std::max(e, std::fabs(row.alpha_d_rad[i] - row.alpha_rad[i]));
    if (age < kHold_s / 3.0) late = std::max(late, e);
    if (age > 2.0 * kHold_s / 3.0 && age < kHold_s) early = std::max(early, e);
  }
  constexpr double kNoise_rad = 2e-5;  // ~4 encoder counts: a quantisation limit cycle is not a growth
  // Unstable: not decaying (growing, or a limit cycle that the drives'
  // saturation bounds). A stable loop near its boundary still decays: at
  // 0.9 x the boundary the error halves over the hold.
  return late > kNoise_rad && late > 0.9 * early;
}

// Bisection between a stable lo and an unstable hi.
template <typename Unstable>
double boundary(double lo, double hi, const Unstable& unstable) {
  CHECK_FALSE(unstable(lo));
  CHECK(unstable(hi));
  for (int i = 0; i < 9; ++i) {
    const double mid = 0.5 * (lo + hi);
    (unstable(mid) ? hi : lo) = mid;
  }
  return 0.5 * (lo + hi);
}

LoopStability nominal_at(const Vec3& p) {
  const RobotParams params;
  const Result<Mat3> m = joint_mass_matrix(params, p);
  CHECK(m.ok());
  Eigen::SelfAdjointEigenSolver<Mat3> eig(*m);
  const JointInertiaRange range{eig.eigenvalues().minCoeff(), eig.eigenvalues().maxCoeff()};
  return LoopStability(range, LoopRobustness{1.0, 1.0, 1.0}, params.drive.velocity_gain_Nms_per_rad,
                       params.control_period_s);
}

}  // namespace

TEST_GROUP(LoopBoundaryInSim){};

// Predicted and measured within 2 % (measured: within 0.5 %; the bisection
// resolves 0.2 %): the model leaves out the velocity terms, the pose's change
// over the nudge and the encoder quantisation.
TEST(LoopBoundaryInSim, PredictedBoundaryMatchesTheSimulatedRobot) {
  const Vec3 poses[] = {Vec3(0.0, 0.0, 0.75), Vec3(0.2, -0.2, 0.62)};
  for (const Vec3& p : poses) {
    const Motion motion = nudge_at(p);
    const LoopStability nominal = nominal_at(p);
    const double kp_pred = nominal.max_kp_per_s(2.0);
    const double kd_pred = nominal.max_kd(400.0);
    const double kp0_pred = nominal.max_kp_per_s(0.0);
    const double kp_sim =
        boundary(0.6 * kp_pred, 1.6 * kp_pred, [&](double kp) { return unstable_in_sim(motion, kp, 2.0); });
    const double kd_sim =
        boundary(0.6 * kd_pred, 1.6 * kd_pred, [&](double kd) { return unstable_in_sim(motion, 400.0, kd); });
    const double kp0_sim =
        boundary(0.6 * kp0_pred, 1.6 * kp0_pred, [&](double kp) { return unstable_in_sim(motion, kp, 0.0); });
    std::printf(
        "\n  pose (%.2f, %.2f, %.2f) m, inertia %.3f..%.3f kg m^2: Kp(Kd=2) predicted %.0f, simulated %.0f; "
        "Kd(Kp=400) predicted %.2f, simulated %.2f; Kp(Kd=0) predicted %.0f, simulated %.0f",
        p.x(), p.y(), p.z(), nominal.model().min_kgm2, nominal.model().max_kgm2, kp_pred, kp_sim, kd_pred, kd_sim,
        kp0_pred, kp0_sim);
    DOUBLES_EQUAL(1.0, kp_sim / kp_pred, 0.02);
    DOUBLES_EQUAL(1.0, kd_sim / kd_pred, 0.02);
    DOUBLES_EQUAL(1.0, kp0_sim / kp0_pred, 0.02);
  }
}
