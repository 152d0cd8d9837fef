// The torque check before a motion is accepted and --time-scale auto, against
// a dense evaluation of the inverse dynamics (every 0.1 ms, ten times finer
// than the check, straight through InverseDynamics with no bound between
// samples): the check's figure is never below the dense peak and close above
// it; a slowed motion's dense peak is within what the drives may give.
#include <array>
#include <cmath>
#include <cstdio>
#include <memory>
#include <vector>

#include "config/motion_file.hpp"
#include "dynamics/inverse_dynamics.hpp"
#include "planning/time_scale.hpp"

#include <CppUTest/TestHarness.h>

using namespace robotenis;

namespace {

constexpr int kCapacity = pass_through_pieces_for(Motion::kMaxWaypoints);
std::array<PlannedPiece, kCapacity> g_storage;

/// The largest |tau| of each drive along the path, sampled every 0.1 ms.
std::array<double, 3> dense_peak_torque(const MotionPath& path, const RobotParams& params) {
  const DeltaKinematics kin(params);
  const InverseDynamics dyn(params, DynamicsModel::kFull);
  std::array<double, 3> peak{};
  for (double t = 0.0; t <= path.duration_s(); t += 1e-4) {
    const CartesianSample c = path.eval(t, -1);
    const Result<JointMotion> j = kin.inverse_motion(c.p_m, c.v_m_s, c.a_m_s2);
    CHECK(j.ok());
    const Result<DynamicsResult> d = dyn.compute(kin.pose_terms(c.p_m, j->alpha_rad), *j, c.v_m_s, c.a_m_s2);
    CHECK(d.ok());
    for (std::size_t i = 0; i < 3; ++i) peak[i] = std::fmax(peak[i], std::fabs(d->tau_Nm[static_cast<int>(i)]));
  }
  return peak;
}

// Read before main(), so CppUTest's leak checker does not count the built-in motion's text against a test.
struct Waypoints {
  std::vector<Vec3> tabletennis, paper;
  Waypoints()
      : tabletennis(*config::load_waypoints("")),
        paper(*config::load_waypoints(ROBOTENIS_SOURCE_DIR "/tools/data/motion-paper.csv")) {}
};
const Waypoints kWaypoints;

double max_of(const std::array<double, 3>& a) { return std::fmax(a[0], std::fmax(a[1], a[2])); }

RobotParams with_torque_limit(double limit) {
  RobotParams p;
  p.drive.torque_limit_Nm = limit;
  return p;
}

}  // namespace

TEST_GROUP(TorqueCheck){};

TEST(TorqueCheck, APaperMotionTooStrongForItsDrivesIsRefusedWithTheSegmentDriveTimeAndTorque) {
  const std::vector<Vec3>& w = kWaypoints.paper;
  PassThroughMotion m(g_storage.data(), kCapacity);
  CHECK(m.plan(w.data(), static_cast<int>(w.size()), PassThroughLimits{}).ok());
  const std::array<double, 3> dense = dense_peak_torque(m, RobotParams{});
  std::printf("\n  paper motion: dense peak torque %.2f %.2f %.2f N m", dense[0], dense[1], dense[2]);
  CHECK(validate_path(m, DeltaKinematics(RobotParams{})).ok());  // 126 N m < 0.9 x 150 N m
  // Drives of 130 N m: 117 N m allowed, the motion needs ~126.
  const RobotParams weak = with_torque_limit(130.0);
  const Result<void> r = validate_path(m, DeltaKinematics(weak));
  CHECK_FALSE(r.ok());
  const Error& e = r.error();
  LONGS_EQUAL(static_cast<int>(Status::kDriveLimit), static_cast<int>(e.code));
  DOUBLES_EQUAL(117.0, e.limit, 1e-9);
  CHECK(e.arm >= 1 && e.arm <= 3);
  CHECK(e.index >= 1 && e.index <= m.segment_count());
  CHECK(e.value > e.limit);
  CHECK(std::string(e.context.data()).find("at t = ") != std::string::npos);
  // The first violation is where the dense samples first pass 117 N m on that drive, to the sample period.
  const DeltaKinematics kin(weak);
  const InverseDynamics dyn(weak, DynamicsModel::kFull);
  double first_t = -1.0;
  for (double t = 0.0; t <= m.duration_s() && first_t < 0.0; t += 1e-4) {
    const CartesianSample c = m.eval(t, -1);
    const Result<JointMotion> j = kin.inverse_motion(c.p_m, c.v_m_s, c.a_m_s2);
    const Result<DynamicsResult> d = dyn.compute(kin.pose_terms(c.p_m, j->alpha_rad), *j, c.v_m_s, c.a_m_s2);
    for (int i = 0; i < 3; ++i)
      if (std::fabs(d->tau_Nm[i]) > 117.0 && first_t < 0.0) first_t = t;
  }
  CHECK(first_t > 0.0);
  const double t_reported = std::stod(std::string(e.context.data()).substr(7));
  CHECK(std::fabs(t_reported - first_t) <= 2e-3);
}

TEST(TorqueCheck, TheFigureBoundsTheDensePeakFromAboveAndClosely) {
  const std::vector<Vec3>& w = kWaypoints.tabletennis;
  auto m = std::make_unique<Motion>();
  CHECK(m->build(w.data(), static_cast<int>(w.size()), 4.0, 98.1).ok());
  std::array<SegmentFeasibility, Motion::kMaxSegments> seg{};
  const RobotParams p;
  const Result<FeasibilityViolation> r =
      check_feasibility(*m, DeltaKinematics(p), InverseDynamics(p, DynamicsModel::kFull), FeasibilityOptions{},
                        seg.data(), Motion::kMaxSegments);
  CHECK(r.ok());
  LONGS_EQUAL(0, r->segment);
  std::array<double, 3> checked{};
  for (int s = 0; s < m->segment_count(); ++s)
    for (std::size_t i = 0; i < 3; ++i)
      checked[i] = std::fmax(checked[i], seg[static_cast<std::size_t>(s)].peak_torque_Nm[i]);
  const std::array<double, 3> dense = dense_peak_torque(*m, p);
  for (std::size_t i = 0; i < 3; ++i) {
    std::printf("\n  drive %zu: checked %.3f N m, dense %.3f N m", i + 1, checked[i], dense[i]);
    CHECK(checked[i] >= dense[i]);
    CHECK(checked[i] <= dense[i] + 1.0);  // the README's figures: 88.87 / 102.59 / 101.54 N m
  }
}

TEST_GROUP(TimeScaleAuto){};

TEST(TimeScaleAuto, SlowsOnlyTheSegmentsThatNeedItUntilTheDrivesSuffice) {
  const std::vector<Vec3>& w = kWaypoints.tabletennis;
  auto m = std::make_unique<Motion>();
  CHECK(m->build(w.data(), static_cast<int>(w.size()), 4.0, 98.1).ok());
  const double before = m->duration_s();
  const RobotParams weak = with_torque_limit(100.0);  // 90 N m allowed; the motion needs up to ~103
  const DeltaKinematics kin(weak);
  const InverseDynamics dyn(weak, DynamicsModel::kFull);
  CHECK_FALSE(validate_path(*m, kin).ok());
  const Result<TimeScaleReport> rep = time_scale_auto(*m, kin, dyn, FeasibilityOptions{});
  CHECK_TEXT(rep.ok(), rep.ok() ? "" : rep.error().what);
  std::printf("\n  %d of %d segments slowed in %d rounds; %.3f s -> %.3f s", rep->slowed, rep->segments, rep->rounds,
              before, m->duration_s());
  CHECK(rep->slowed > 0 && rep->slowed < rep->segments);
  CHECK(validate_path(*m, kin).ok());
  CHECK(max_of(dense_peak_torque(*m, weak)) <= 90.0);
  int untouched = 0;
  for (int s = 0; s < rep->segments; ++s) {
    const double k = rep->factor[static_cast<std::size_t>(s)];
    CHECK(k >= 1.0 && k < 1.5);
    if (k == 1.0) ++untouched;
  }
  LONGS_EQUAL(rep->segments - rep->slowed, untouched);
  CHECK(m->duration_s() > before);
}

TEST(TimeScaleAuto, APassThroughPlanIsPlannedAgainUnderLowerLimits) {
  const std::vector<Vec3>& w = kWaypoints.paper;
  PassThroughMotion m(g_storage.data(), kCapacity);
  PassThroughLimits lim;
  const RobotParams weak = with_torque_limit(130.0);
  const DeltaKinematics kin(weak);
  const InverseDynamics dyn(weak, DynamicsModel::kFull);
  const Result<TimeScaleReport> rep =
      time_scale_auto(m, w.data(), static_cast<int>(w.size()), lim, kin, dyn, FeasibilityOptions{});
  CHECK_TEXT(rep.ok(), rep.ok() ? "" : rep.error().what);
  std::printf("\n  paper motion on 130 N m drives: slowed x%.3f, %.3f s, limits %.3f m/s %.2f m/s^2", rep->factor[0],
              m.duration_s(), lim.v_max_m_s, lim.a_max_m_s2);
  CHECK(rep->factor[0] > 1.0 && rep->factor[0] < 1.2);
  LONGS_EQUAL(rep->segments, rep->slowed);
  CHECK(validate_path(m, kin).ok());
  CHECK(max_of(dense_peak_torque(m, weak)) <= 117.0);
}

TEST(TimeScaleAuto, GravityAloneAboveTheDrivesIsHopelessAndSaysSo) {
  const std::vector<Vec3>& w = kWaypoints.tabletennis;
  auto m = std::make_unique<Motion>();
  CHECK(m->build(w.data(), static_cast<int>(w.size()), 4.0, 98.1).ok());
  const RobotParams feeble = with_torque_limit(5.0);  // the arms' weight alone needs more
  const Result<TimeScaleReport> rep =
      time_scale_auto(*m, DeltaKinematics(feeble), InverseDynamics(feeble, DynamicsModel::kFull), FeasibilityOptions{});
  CHECK_FALSE(rep.ok());
  CHECK(std::string(rep.error().context.data()).find("no slowing makes the motion feasible") != std::string::npos);
}
