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

#include "config/motion_file.hpp"
#include "control/loop_stability.hpp"
#include "controller/controller.hpp"
#include "host_sim/drive_side.hpp"
#include "host_sim/simulation.hpp"
#include "support/tick_clock.hpp"
#include "system/controller_stack.hpp"

#include <Eigen/Eigenvalues>

#include <CppUTest/TestHarness.h>

using namespace robotenis;
using robotenis::host_sim::LogRow;
using robotenis::host_sim::SimOptions;
using robotenis::host_sim::SimSummary;

namespace {

constexpr double kNudge_m = 0.010;
constexpr double kHold_s = 1.0;

struct Probe {
  Vec3 pose;
  Motion motion;
};

Motion nudge_at(const Vec3& p) {
  Motion m;
  const Vec3 w[2] = {p, p + Vec3(kNudge_m, 0.0, 0.0)};
  CHECK(m.build(w, 2, 1.0, 50.0).ok());  // brisk enough to excite the loop well above the encoder's resolution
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
  // The joint error over the first and the last third of the hold (the motion done, before the
  // finishing stop that the run flies after it).
  double end = 0.0;
  for (const LogRow& row : log)
    if (row.state == static_cast<std::uint8_t>(ControllerState::kDone)) end = row.t_s;
  double early = 0.0;
  double late = 0.0;
  for (const LogRow& row : log) {
    if (row.t_s > end) break;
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

// Predicted and measured within 2 % (measured: within 0.7 %; the bisection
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

// ---------------------------------------------------------------------------
// The stops, flown on the simulated robot: from a trigger at a chosen instant
// of the table-tennis motion to the drives' disable, the plant truth against
// the workspace box and the joint limits.

namespace {

const std::vector<Vec3> kWaypoints = [] {
  const Result<std::vector<Vec3>> w = config::load_waypoints("");
  return w.ok() ? *w : std::vector<Vec3>{};
}();

const Motion& tabletennis() {
  static Motion motion;
  static bool built = false;
  if (!built) {
    CHECK(kWaypoints.size() == 21);
    CHECK(motion.build(kWaypoints.data(), static_cast<int>(kWaypoints.size()), 4.0, 98.1).ok());
    built = true;
  }
  return motion;
}

using test::TickClock;

struct StopCase {
  const char* name;
  host_sim::SimBus bus = host_sim::SimBus::kDirect;
  host_sim::BusFault fault{};              // with kCan
  StopReason request = StopReason::kNone;  // requested of the controller at `at_s`
  double at_s = 0.0;
  double mass_scale = 1.0;
  const Motion* motion = nullptr;  // default: the table-tennis motion
  Vec3 kick_m_s = Vec3::Zero();    // at `at_s` the plant is set moving at this velocity
  int request_after_ticks = 0;     // the request this many ticks after `at_s`
};

struct StopOutcome {
  bool stopped = false;
  std::string reason;
  double t_stop_s = -1.0;
  double speed0_m_s = 0.0;         // plant speed when the stop began
  double edge0_mm = 0.0;           // distance to the box's nearest face then
  double box_excursion_mm = -1e9;  // largest distance outside the box after the stop began (< 0: inside)
  double joint_excursion_deg = -1e9;
  double path_mm = 0.0;  // distance travelled after the stop began
  double stop_s = 0.0;   // to the drives' disable
  double speed_at_end_m_s = 0.0;
  ControllerCounters counters{};
};

double outside_box_m(const Limits& l, const Vec3& p) {
  double e = -1e9;
  for (int k = 0; k < 3; ++k) {
    const auto uk = static_cast<std::size_t>(k);
    e = std::max({e, l.workspace_min_m[uk] - p[k], p[k] - l.workspace_max_m[uk]});
  }
  return e;
}

StopOutcome fly_stop(const StopCase& c, const ControllerConfig& config = {}) {
  const RobotParams params;
  const Motion& motion = c.motion != nullptr ? *c.motion : tabletennis();
  host_sim::PlantOptions po;
  po.mass_scale = c.mass_scale;
  auto robot = host_sim::SimulatedRobot::make(params, po, motion.segment(0).start(), c.bus);
  CHECK(robot.ok());
  TickClock clock;
  ControllerStack stack;
  CHECK(stack.assemble(params, config, (*robot)->port(), clock).ok());
  CHECK(stack.load_motion(motion).ok());
  CHECK(stack.start().ok());
  const double period = params.control_period_s;
  const auto trigger = static_cast<std::uint64_t>(std::llround(c.at_s / period));
  const auto max_ticks = static_cast<std::uint64_t>((motion.duration_s() + 3.0) / period);
  StopOutcome out;
  Vec3 last = Vec3::Zero();
  const double jmin = params.limits.joint_min_rad;
  const double jmax = params.limits.joint_max_rad;
  for (std::uint64_t tick = 0; tick < max_ticks && !stack.controller().finished(); ++tick) {
    clock.set(tick * stack.period_ns());
    (*robot)->begin_tick(tick * 1000U);
    if (tick == trigger) {
      if (c.fault.kind != host_sim::BusFault::Kind::kNone) (*robot)->inject(c.fault, params);
      if (!c.kick_m_s.isZero()) CHECK((*robot)->plant().reset((*robot)->plant().truth().p_m, c.kick_m_s).ok());
    }
    if (tick == trigger + static_cast<std::uint64_t>(c.request_after_ticks) && c.request != StopReason::kNone) {
      stack.controller().request_stop(c.request);
    }
    (void)stack.tick();
    const host_sim::PlantTruth& t = (*robot)->plant().truth();
    const bool stopping = stack.controller().state() == ControllerState::kStopping ||
                          stack.controller().state() == ControllerState::kStopped;
    if (stopping && !out.stopped) {
      out.stopped = true;
      out.t_stop_s = static_cast<double>(tick) * period;
      out.speed0_m_s = t.v_mps.norm();
      out.edge0_mm = -1e3 * outside_box_m(params.limits, t.p_m);
      last = t.p_m;
    }
    if (out.stopped) {
      out.box_excursion_mm = std::max(out.box_excursion_mm, 1e3 * outside_box_m(params.limits, t.p_m));
      for (double a : t.alpha_rad) {
        out.joint_excursion_deg = std::max({out.joint_excursion_deg, (jmin - a) / kDegToRad, (a - jmax) / kDegToRad});
      }
      out.path_mm += 1e3 * (t.p_m - last).norm();
      last = t.p_m;
      out.stop_s = static_cast<double>(tick) * period - out.t_stop_s;
      out.speed_at_end_m_s = t.v_mps.norm();
    }
    (*robot)->advance(tick * 1000U);
  }
  out.reason = to_string(stack.controller().telemetry().stop_reason);
  out.counters = stack.controller().counters();
  return out;
}

void print(const StopCase& c, const StopOutcome& o) {
  std::printf(
      "\n  %-34s %-18s at %.3f s, %.2f m/s, %5.1f mm from the box: %4.0f mm in %3.0f ms, "
      "box %+6.1f mm, joints %+5.1f deg, %.2f m/s at disable",
      c.name, o.reason.c_str(), o.t_stop_s, o.speed0_m_s, o.edge0_mm, o.path_mm, 1e3 * o.stop_s, o.box_excursion_mm,
      o.joint_excursion_deg, o.speed_at_end_m_s);
}

using host_sim::BusFault;
using host_sim::SimBus;

// Instants of the table-tennis motion (simulation time, the approach included):
// the peak speed, the fastest pass close to the box (3.1 m/s, 57 mm from a
// face), and each arm's peak joint rate (arm 1 at 1.068 s, 2 at 0.370 s, 3 at 0.582 s).
constexpr double kPeakSpeed_s = 3.457;
constexpr double kNearEdge_s = 0.400;
const std::array<double, 3> kPeakRate_s{1.068, 0.370, 0.582};

std::vector<StopCase> stop_cases() {
  std::vector<StopCase> v;
  v.push_back({"operator stop, peak speed", SimBus::kDirect, {}, StopReason::kOperatorStop, kPeakSpeed_s});
  v.push_back({"operator stop, near the edge", SimBus::kDirect, {}, StopReason::kOperatorStop, kNearEdge_s});
  v.push_back({"following error, peak speed", SimBus::kDirect, {}, StopReason::kFollowingError, kPeakSpeed_s});
  v.push_back({"following error, near the edge", SimBus::kDirect, {}, StopReason::kFollowingError, kNearEdge_s});
  v.push_back({"kinematics, peak speed", SimBus::kDirect, {}, StopReason::kKinematics, kPeakSpeed_s});
  v.push_back({"kinematics, near the edge", SimBus::kDirect, {}, StopReason::kKinematics, kNearEdge_s});
  v.push_back({"following error, plant mass x1.8", SimBus::kDirect, {}, StopReason::kNone, 0.0, 1.8});
  for (int axis = 1; axis <= 3; ++axis) {
    const double at = kPeakRate_s[static_cast<std::size_t>(axis - 1)];
    static const char* names[] = {"EMCY arm 1, its peak rate", "EMCY arm 2, its peak rate",
                                  "EMCY arm 3, its peak rate"};
    v.push_back({names[axis - 1], SimBus::kCan, {BusFault::Kind::kEmcy, axis, at}, StopReason::kNone, at});
  }
  for (int axis = 1; axis <= 3; ++axis) {
    static const char* hb[] = {"heartbeat arm 1, near the edge", "heartbeat arm 2, near the edge",
                               "heartbeat arm 3, near the edge"};
    static const char* tp[] = {"TPDO arm 1, near the edge", "TPDO arm 2, near the edge", "TPDO arm 3, near the edge"};
    v.push_back({hb[axis - 1],
                 SimBus::kCan,
                 {BusFault::Kind::kHeartbeatStop, axis, kNearEdge_s},
                 StopReason::kNone,
                 kNearEdge_s});
    v.push_back(
        {tp[axis - 1], SimBus::kCan, {BusFault::Kind::kTpdoStop, axis, kNearEdge_s}, StopReason::kNone, kNearEdge_s});
  }
  v.push_back({"bus-off, near the edge",
               SimBus::kCan,
               {BusFault::Kind::kBusOff, 1, kNearEdge_s},
               StopReason::kNone,
               kNearEdge_s});
  v.push_back({"operator stop over CAN, peak speed", SimBus::kCan, {}, StopReason::kOperatorStop, kPeakSpeed_s});
  return v;
}

}  // namespace

TEST_GROUP(StopsInSim){};

namespace {
// A run-away: the robot holds at (x0, 0, 0.75) and is set moving at 4 m/s
// along +x, towards the face x = 0.30 m; the following error stops it.
Motion hold_at_x(double x0) {
  Motion m;
  const Vec3 w[2] = {Vec3(x0, 0.0, 0.75), Vec3(x0 - 0.05, 0.0, 0.75)};
  CHECK(m.build(w, 2, 0.5, 5.0).ok());
  return m;
}
}  // namespace

// A run-away towards a face, stopped by a following error two ticks later:
// the re-anchored stop raises its deceleration as the face comes nearer and
// ends within the box + margin (planned: + half the margin), at rest, with
// the firmware's own excursion (forward kinematics of the encoders) equal to
// the plant's within 1 mm.
TEST(StopsInSim, ARunAwayAt4mpsTowardsAFaceStopsInsideTheBoxAndMargin) {
  const double margin_mm = 1e3 * ControllerConfig{}.workspace_margin_m;
  double last_decel = 0.0;
  for (double x0 : {0.05, 0.15, 0.20, 0.25}) {
    const Motion m = hold_at_x(x0);
    StopCase c{"run-away at 4 m/s towards x = 0.3 m"};
    c.motion = &m;
    c.at_s = 0.03;
    c.kick_m_s = Vec3(4.0, 0.0, 0.0);
    c.request = StopReason::kFollowingError;
    c.request_after_ticks = 2;
    const StopOutcome o = fly_stop(c);
    print(c, o);
    std::printf(" decel %.0f m/s^2%s, firmware's excursion %+.1f mm", o.counters.stop_decel_m_s2,
                o.counters.stop_may_leave_workspace ? " (needed more than the torque allows)" : "",
                1e3 * o.counters.max_workspace_excursion_m);
    CHECK(o.speed0_m_s > 3.5);
    CHECK(o.box_excursion_mm <= margin_mm);
    CHECK(o.joint_excursion_deg <= 0.0);
    CHECK(o.speed_at_end_m_s < 0.05);
    CHECK(o.counters.stop_decel_m_s2 >= last_decel);  // nearer the face, harder
    last_decel = o.counters.stop_decel_m_s2;
    DOUBLES_EQUAL(std::max(0.0, o.box_excursion_mm), 1e3 * o.counters.max_workspace_excursion_m, 1.0);
    CHECK_FALSE(o.counters.limit_touched);
  }
  CHECK(last_decel > 1.5 * ControllerConfig{}.stop_decel_m_s2);
}

// Too near the face for the torque: the firmware knows before (the stop
// needed more than the drives allow) and after (the limit touched, from the
// encoders alone), and the plant agrees on how far it went.
TEST(StopsInSim, ARunAwayTooNearTheFaceIsReportedByTheFirmware) {
  const Motion m = hold_at_x(0.295);
  StopCase c{"run-away at 4 m/s, 5 mm from x = 0.3 m"};
  c.motion = &m;
  c.at_s = 0.03;
  c.kick_m_s = Vec3(4.0, 0.0, 0.0);
  c.request = StopReason::kFollowingError;
  c.request_after_ticks = 2;
  ControllerConfig cfg;
  cfg.workspace_margin_m = 0.005;
  const StopOutcome o = fly_stop(c, cfg);
  print(c, o);
  std::printf(" firmware's excursion %+.1f mm", 1e3 * o.counters.max_workspace_excursion_m);
  CHECK(o.counters.stop_may_leave_workspace);
  CHECK(o.box_excursion_mm > 5.0);
  CHECK(o.counters.limit_touched);
  DOUBLES_EQUAL(o.box_excursion_mm, 1e3 * o.counters.max_workspace_excursion_m, 1.0);
}

// Every stop case of the probe, flown: inside the box + margin and the joint
// limits, at rest when the drives are disabled, or (a drive fault, the bus
// off, drives beyond their rating: a drive that does not obey) reported by the
// firmware as a stop it could not keep inside.
TEST(StopsInSim, EveryStopKeepsTheRobotInsideOrSaysItCannot) {
  const double margin_mm = 1e3 * ControllerConfig{}.workspace_margin_m;
  for (const StopCase& c : stop_cases()) {
    const StopOutcome o = fly_stop(c);
    print(c, o);
    CHECK_TEXT(o.stopped, c.name);
    // A plant 1.8 x heavier than modelled needs more than the drives' torque: they miss their
    // references beyond their rating (measured from 0.20 s), which the supervision cannot tell
    // from a torque lost without a torque feedback: every drive to its brake, flagged.
    const bool uncontrollable =
        c.fault.kind == BusFault::Kind::kEmcy || c.fault.kind == BusFault::Kind::kBusOff || c.mass_scale > 1.0;
    CHECK_TEXT(o.counters.stop_may_leave_workspace == uncontrollable, c.name);
    if (uncontrollable) continue;
    CHECK_TEXT(o.box_excursion_mm <= margin_mm, c.name);
    CHECK_TEXT(o.joint_excursion_deg <= 0.0, c.name);
    CHECK_TEXT(o.speed_at_end_m_s < 0.06, c.name);
    CHECK_TEXT(!o.counters.limit_touched, c.name);
    DOUBLES_EQUAL(std::max(0.0, o.box_excursion_mm), 1e3 * o.counters.max_workspace_excursion_m, 1.0);
  }
}
