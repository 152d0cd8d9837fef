// The torque check before a motion is accepted and --time-scale auto, against
// a dense evaluation of the inverse dynamics (every 0.1 ms, ten times finer
// than the check, straight through InverseDynamics with no bound between
// samples): the check's figure is never below the dense peak and close above
// it; a slowed motion's dense peak is within what the drives may give.
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <memory>
#include <string>
#include <vector>

#include "config/motion_file.hpp"
#include "dynamics/inverse_dynamics.hpp"
#include "planning/target_planner.hpp"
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

namespace {

/// validate_path's torque verdict as its documentation has it, from the two
/// public checks run on their own: check_feasibility over the whole path every
/// sample period, then check_piece_feasibility over each piece shorter than
/// min_samples_per_segment periods at that many intervals (the first failure
/// or violation decides; `by_short_piece` says whether the second did).
Error torque_checks_alone(const MotionPath& path, const DeltaKinematics& kin, const MotionCheckOptions& o,
                          bool* by_short_piece = nullptr) {
  const InverseDynamics dyn(kin.params(), DynamicsModel::kFull);
  FeasibilityOptions fo;
  fo.torque_margin = o.torque_margin;
  fo.sample_period_s = o.sample_period_s;
  fo.check_rate = o.check_joint_velocity;
  if (by_short_piece != nullptr) *by_short_piece = false;
  Result<FeasibilityViolation> r = check_feasibility(path, kin, dyn, fo, nullptr, 0);
  if (!r.ok()) return r.error();
  FeasibilityViolation v = *r;
  for (int i = 0; i < path.piece_count() && v.segment == 0; ++i) {
    if (path.piece_start_s(i + 1) - path.piece_start_s(i) >= o.min_samples_per_segment * o.sample_period_s) continue;
    r = check_piece_feasibility(path, i, kin, dyn, fo, std::max(2, o.min_samples_per_segment));
    if (!r.ok()) return r.error();
    v = *r;
    if (by_short_piece != nullptr) *by_short_piece = v.segment != 0;
  }
  if (v.segment == 0) return Error{};
  Error e{Status::kDriveLimit, static_cast<std::int16_t>(v.arm), "", v.needed, v.limit, v.segment};
  return with_context(e, "at t = %.3f s", v.t_s);
}

/// The same error, to the bit of its numbers.
bool same_error(const Error& a, const Error& b) {
  return a.code == b.code && a.arm == b.arm && a.index == b.index && a.value == b.value && a.limit == b.limit &&
         std::strcmp(a.context.data(), b.context.data()) == 0;
}

}  // namespace

TEST(TorqueCheck, ValidatePathGivesTheVerdictOfTheTorqueChecksRunOnTheirOwn) {
  // validate_path shares each sample's inverse kinematics between its
  // kinematic check and its torque check where their grids meet: its torque
  // verdict must be that of the torque checks run alone, to the bit of the
  // torque it reports, on paths whose pieces are long, short (checked again on
  // their own grid) and many, at margins where it binds early, late or never.
  const RobotParams params;
  const DeltaKinematics kin(params);
  const Vec3 ready(0.0, 0.0, 0.75);
  TargetPlanner planner(params, TargetPlannerConfig{});
  planner.begin(ready, 0);
  TargetRequest hit;
  hit.p_m = Vec3(0.15, -0.12, 0.70);
  hit.v_m_s = Vec3(2.0, 0.0, -0.5);
  hit.t_arrive_s = 0.3;
  CHECK(planner.plan(hit, 0) == TargetRejection::kNone);
  const TargetPlan whole_plan = planner.in_force();  // two pieces: 0.299 s there, the way back
  std::array<TargetPlan, 9> alone{};
  alone[0].set_piece(whole_plan.piece(0));
  alone[1].set_piece(whole_plan.piece(1));
  BoundaryState a;
  a.p_m = ready;
  BoundaryState b;
  b.p_m = Vec3(0.03, 0.01, 0.74);
  b.v_m_s = Vec3(1.2, 0.3, 0.0);
  const Result<PolySegment> brisk = PolySegment::make(a, b, 0.05);  // short: 25 periods of 2 ms
  CHECK(brisk.ok());
  alone[2].set_piece(*brisk);
  const Result<PolySegment> shorter = PolySegment::make(a, b, 0.0371);
  CHECK(shorter.ok());
  alone[3].set_piece(*shorter);
  // Two pieces that meet in position but not in acceleration, on a grid of
  // binary fractions of a second: the sample at the joint belongs to the second
  // piece, and only its inverse kinematics may be shared there.
  const Result<PolySegment> gentle = PolySegment::rest_to_rest(ready, ready + Vec3(0.02, 0.0, 0.0), 0.25);
  BoundaryState kick;
  kick.p_m = ready + Vec3(0.02, 0.0, 0.0);
  kick.a_m_s2 = Vec3(0.0, 30.0, -60.0);
  const Result<PolySegment> kicked = PolySegment::make(kick, a, 0.25);
  CHECK(gentle.ok() && kicked.ok());
  alone[4].set(*gentle, *kicked, ready);
  // A few milliseconds to a target close by, as a last refinement before the
  // hit: two or three periods, which the whole path's grid steps over.
  BoundaryState close;
  close.p_m = ready + Vec3(0.002, 0.001, 0.0);
  close.v_m_s = Vec3(0.5, 0.0, 0.0);
  for (std::size_t k = 0; k < 3; ++k) {
    const Result<PolySegment> last = PolySegment::make(a, close, 0.004 + 0.003 * static_cast<double>(k));
    CHECK(last.ok());
    alone[5 + k].set_piece(*last);
  }
  // Rest to rest in two periods: at the whole path's three samples the
  // acceleration is zero (the 4-5-6-7 profile's is at both ends and midway),
  // its peaks between them; the piece's own grid sees them.
  const Result<PolySegment> blip = PolySegment::rest_to_rest(ready, ready + Vec3(0.0005, 0.0, 0.0), 0.004);
  CHECK(blip.ok());
  alone[8].set_piece(*blip);
  auto motion = std::make_unique<Motion>();
  CHECK(motion->build(kWaypoints.tabletennis.data(), 6, 4.0, 98.1).ok());
  PassThroughMotion pass(g_storage.data(), kCapacity);
  CHECK(pass.plan(kWaypoints.paper.data(), static_cast<int>(kWaypoints.paper.size()), PassThroughLimits{}).ok());
  std::vector<double> coarse{0.15, 0.3, 0.45, 0.55, 0.65, 0.75, 0.8, 0.85, 0.9, 1.0};
  std::vector<double> fine;
  for (int k = 10; k <= 100; ++k) fine.push_back(0.01 * k);
  struct Case {
    const MotionPath* path;
    std::array<double, 2> periods;
    const std::vector<double>* margins;
  };
  constexpr double kBinary = 1.0 / 512.0;  // 1.953125 ms, exactly
  const Case cases[] = {{&alone[0], {1e-3, 2e-3}, &coarse},         {&alone[1], {1e-3, 2e-3}, &coarse},
                        {&alone[2], {1e-3, 2e-3}, &fine},           {&alone[3], {1e-3, 2e-3}, &fine},
                        {&alone[4], {kBinary, kBinary / 2}, &fine}, {&whole_plan, {1e-3, 2e-3}, &coarse},
                        {motion.get(), {1e-3, 2e-3}, &coarse},      {&pass, {1e-3, 2e-3}, &coarse},
                        {&alone[5], {1e-3, 2e-3}, &fine},           {&alone[6], {1e-3, 2e-3}, &fine},
                        {&alone[7], {1e-3, 2e-3}, &fine},           {&alone[8], {2e-3, 2e-3}, &fine}};
  int passed = 0;
  int violated = 0;
  int by_short_piece = 0;
  for (const Case& c : cases) {
    for (const double period : c.periods) {
      for (const bool rate : {true, false}) {
        for (const double margin : *c.margins) {
          MotionCheckOptions o;
          o.sample_period_s = period;
          o.check_joint_velocity = rate;
          o.torque_margin = margin;
          MotionCheckOptions kinematics_only = o;
          kinematics_only.check_torque = false;
          CHECK(validate_path(*c.path, kin, kinematics_only).ok());
          bool short_decided = false;
          const Error expected = torque_checks_alone(*c.path, kin, o, &short_decided);
          const Result<void> got = validate_path(*c.path, kin, o);
          CHECK_TEXT(same_error(expected, got.error()), expected.context.data());
          (got.ok() ? passed : violated) += 1;
          by_short_piece += short_decided ? 1 : 0;
        }
      }
    }
  }
  std::printf(
      "\n  validate_path against the torque checks alone: %d passed, %d refused (%d by a short piece's own grid)",
      passed, violated, by_short_piece);
  CHECK(passed >= 20);
  CHECK(violated >= 20);
  CHECK(by_short_piece >= 1);
}

TEST(TorqueCheck, AKinematicFailureIsTheVerdictEvenWhenTheTorqueFailsEarlier) {
  // Down from the ready point to rest 30 mm below the box's floor, briskly:
  // the path leaves the box late; at a low margin the torque fails early, as
  // it accelerates.
  // The kinematic check decides, as when it ran first over the whole path.
  const RobotParams params;
  const DeltaKinematics kin(params);
  const Result<PolySegment> s = PolySegment::rest_to_rest(Vec3(0.0, 0.0, 0.75), Vec3(0.0, 0.0, 0.93), 0.12);
  CHECK(s.ok());
  TargetPlan plan;
  plan.set_piece(*s);
  double first_out_s = -1.0;
  for (double t = 0.0; t <= 0.12 && first_out_s < 0.0; t += 1e-4) {
    if (s->eval(t).p_m.z() > params.limits.workspace_max_m[2]) first_out_s = t;
  }
  CHECK(first_out_s > 0.06);
  MotionCheckOptions kinematics_only;
  kinematics_only.check_torque = false;
  const Result<void> k = validate_path(plan, kin, kinematics_only);
  CHECK_FALSE(k.ok());
  LONGS_EQUAL(static_cast<int>(Status::kOutsideWorkspace), static_cast<int>(k.error().code));
  MotionCheckOptions low;
  low.torque_margin = 0.1;
  const Error torque = torque_checks_alone(plan, kin, low);
  CHECK(torque.code == Status::kDriveLimit);
  CHECK(std::stod(std::string(torque.context.data()).substr(7)) < first_out_s - 0.03);
  const Result<void> both = validate_path(plan, kin, low);
  CHECK(same_error(k.error(), both.error()));
  STRCMP_EQUAL(k.error().what, both.error().what);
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
