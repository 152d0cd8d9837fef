// The host-in-the-loop simulation end to end: the closed-loop figures on the
// table-tennis motion, the paper's comparison, an open-loop cross-check of the
// plant against the core's inverse dynamics, and no allocation in the loop.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <memory>
#include <string>
#include <vector>

#include "config/motion_file.hpp"
#include "config/robot_file.hpp"
#include "controller/controller.hpp"
#include "dynamics/inverse_dynamics.hpp"
#include "host_sim/plant.hpp"
#include "host_sim/simulation.hpp"
#include "platform/linux/monotonic_clock.hpp"
#include "support/alloc_counter.hpp"

#include <CppUTest/TestHarness.h>

using namespace robotenis;
using robotenis::host_sim::SimOptions;
using robotenis::host_sim::SimSummary;

namespace {

constexpr double kVmax = 4.0;   // [m/s]
constexpr double kAmax = 98.1;  // [m/s^2], 10 g of the reference robot (g = 9.81)

/// The waypoints of the table-tennis motion, read before main() so CppUTest's
/// leak checker does not count them against a test.
const std::vector<Vec3> kTableTennisWaypoints = [] {
  const Result<std::vector<Vec3>> w = config::load_waypoints("");
  return w.ok() ? *w : std::vector<Vec3>{};
}();

/// The table-tennis motion at its limits (4 m/s, 10 g), built once.
const Motion& tabletennis() {
  static Motion motion;
  static bool built = false;
  if (!built) {
    const std::vector<Vec3>& w = kTableTennisWaypoints;
    CHECK(w.size() == 21);
    CHECK(motion.build(w.data(), static_cast<int>(w.size()), kVmax, kAmax).ok());
    built = true;
  }
  return motion;
}

const platform::MonotonicClock kWallClock;

SimSummary fly(SimOptions options) {
  options.wall_clock = &kWallClock;  // for the real-time factor printed
  SimSummary s;
  const Result<void> r = host_sim::run_simulation(RobotParams{}, tabletennis(), options, s, nullptr);
  CHECK_TEXT(r.ok(), r.error().what);
  return s;
}

/// The motion's duration in closed form, from the waypoints alone: each
/// segment takes T = max(2.1875 D / v, sqrt(7.5131884 D / a)) (the profile's
/// peak-speed and peak-acceleration factors); and the peak acceleration
/// 7.5131884 D / T^2 of the segment that needs most.
struct ClosedForm {
  double duration_s = 0.0;
  double peak_accel_mps2 = 0.0;
};

ClosedForm closed_form(const std::vector<Vec3>& w, double v, double a) {
  ClosedForm c;
  for (std::size_t k = 1; k < w.size(); ++k) {
    const double d = (w[k] - w[k - 1]).norm();
    const double t = std::max(2.1875 * d / v, std::sqrt(7.5131884 * d / a));
    c.duration_s += t;
    c.peak_accel_mps2 = std::max(c.peak_accel_mps2, 7.5131884 * d / (t * t));
  }
  return c;
}

}  // namespace

TEST_GROUP(Simulation){};

TEST(Simulation, DefaultControllerTracksTheTableTennisMotionToTheEncoderResolution) {
  const SimSummary s = fly(SimOptions{});
  std::printf("\n  sim default: max %.4f mm, rms %.4f mm, peak %.3f m/s %.3f g, %.4f s, %.0fx real time\n",
              s.max_position_error_mm, s.rms_position_error_mm, s.peak_speed_mps, s.peak_accel_g, s.motion_duration_s,
              s.realtime_factor);
  CHECK(s.completed);
  LONGS_EQUAL(20, s.segments.size());
  // Measured 0.003 mm max, 0.001 mm rms: one encoder count is about 0.004 mm at the tool.
  CHECK(s.max_position_error_mm < 0.005);
  CHECK(s.rms_position_error_mm < 0.002);
  for (const auto& seg : s.segments) CHECK(seg.rms_mm > 0.0);  // every segment was flown and measured
  // The motion flown is the one the limits give in closed form (4.509 s).
  const ClosedForm c = closed_form(kTableTennisWaypoints, kVmax, kAmax);
  DOUBLES_EQUAL(4.509, c.duration_s, 0.0005);
  DOUBLES_EQUAL(c.duration_s, s.motion_duration_s, 1e-9);
  // The plant really flew it: 4 m/s peaks, and the peak acceleration of the
  // shortest segment (7.08 g), in the robot's own g (9.81 m/s^2). The plant's
  // acceleration is sampled at the tick's start, just as the velocity servo
  // takes its new reference: measured 6.93 g, 2.1 % under the mean over the tick.
  DOUBLES_EQUAL(kVmax, s.peak_speed_mps, 0.01);
  const double peak_g = c.peak_accel_mps2 / RobotParams{}.inertia.gravity_mps2;
  DOUBLES_EQUAL(7.082, peak_g, 0.001);
  DOUBLES_EQUAL(peak_g, s.peak_accel_g, 0.03 * peak_g);
  for (std::size_t i = 0; i < 3; ++i) {
    CHECK(s.peak_torque_Nm[i] > 20.0 && s.peak_torque_Nm[i] < 150.0);
    LONGS_EQUAL(0, s.saturated_ticks[i]);
  }
}

TEST(Simulation, MassErrorOfTwentyPercentStaysUnderOnePointOneMillimetres) {
  for (double scale : {1.2, 0.8}) {
    SimOptions o;
    o.plant.mass_scale = scale;
    const SimSummary s = fly(o);
    std::printf("\n  sim mass x%.1f: max %.3f mm, rms %.3f mm\n", scale, s.max_position_error_mm,
                s.rms_position_error_mm);
    CHECK(s.completed);
    CHECK(s.max_position_error_mm < 1.1);  // measured 0.976 mm (x1.2) and 0.925 mm (x0.8)
    // The error is real: a wrong model costs more than the nominal one.
    CHECK(s.max_position_error_mm > fly(SimOptions{}).max_position_error_mm);
  }
}

TEST(Simulation, AModelRobotWithTheRightMassesGivesTheNominalTrackingBack) {
  // The plant 20 % heavier; the controller's feed-forward from a model robot with the same
  // masses and inertias (what an identification should find): the nominal figure again.
  RobotParams heavy{};
  heavy.inertia.arm_mass_kg *= 1.2;
  heavy.inertia.arm_motor_inertia_kgm2 *= 1.2;
  heavy.inertia.forearm_mass_kg *= 1.2;
  heavy.inertia.platform_mass_kg *= 1.2;
  CHECK(config::check_model_robot(RobotParams{}, heavy, "--model-robot").ok());
  SimOptions o;
  o.plant.mass_scale = 1.2;
  o.model_robot = heavy;
  const SimSummary fixed = fly(o);
  o.model_robot.reset();
  const SimSummary wrong = fly(o);
  const SimSummary nominal = fly(SimOptions{});
  std::printf("\n  sim mass x1.2: nominal model %.3f mm, model x1.2 %.4f mm (plant nominal %.4f mm)\n",
              wrong.max_position_error_mm, fixed.max_position_error_mm, nominal.max_position_error_mm);
  CHECK(fixed.completed && wrong.completed);
  CHECK(fixed.max_position_error_mm < 2.0 * nominal.max_position_error_mm);  // measured 0.002 mm
  CHECK(wrong.max_position_error_mm > 0.5);                                  // measured 0.975 mm
  // A model 20 % too heavy against the nominal plant is as wrong the other way.
  SimOptions over;
  over.model_robot = heavy;
  CHECK(fly(over).max_position_error_mm > 0.5);
}

TEST(Simulation, AModelRobotMayDifferOnlyInItsMassesAndInertias) {
  const RobotParams robot{};
  RobotParams m = robot;
  m.geometry.arm_length_m = 0.41;
  const Result<void> r = config::check_model_robot(robot, m, "--model-robot");
  CHECK(!r.ok());
  STRCMP_CONTAINS("--model-robot: geometry.arm_length_m is 0.41, the robot's is 0.4", r.error().context.data());
  m = robot;
  m.drive.gear_ratio = 12.0;
  STRCMP_CONTAINS("drive.gear_ratio", config::check_model_robot(robot, m, "x").error().context.data());
  m = robot;
  m.inertia.gravity_mps2 = 9.8;
  STRCMP_CONTAINS("inertia.gravity_mps2", config::check_model_robot(robot, m, "x").error().context.data());
  m = robot;
  m.can.node_ids[2] = 9;
  STRCMP_CONTAINS("can.node_ids[3]", config::check_model_robot(robot, m, "x").error().context.data());
  m = robot;
  m.limits.joint_max_rad = 1.0;
  STRCMP_CONTAINS("limits.joint_deg[max]", config::check_model_robot(robot, m, "x").error().context.data());
  m = robot;
  m.inertia.platform_mass_kg = 1.3;  // masses and inertias may differ
  m.inertia.arm_motor_inertia_kgm2 = 0.07;
  CHECK(config::check_model_robot(robot, m, "x").ok());
}

TEST(Simulation, TheForearmInertiaMatters) {
  // The paper's claim: feed-forward with the full model beats the lumped and the massless model.
  double err[3] = {};
  const DynamicsModel models[3] = {DynamicsModel::kFull, DynamicsModel::kLumped, DynamicsModel::kMassless};
  for (int m = 0; m < 3; ++m) {
    SimOptions o;
    o.controller.model = models[m];
    err[m] = fly(o).max_position_error_mm;
  }
  std::printf("\n  sim ffpd-vel: full %.3f mm, lumped %.3f mm, massless %.3f mm\n", err[0], err[1], err[2]);
  CHECK(err[0] < err[1]);
  CHECK(err[1] < err[2]);
  CHECK(err[2] > 10.0 * err[0]);
  // Plain PD and the literal eq. (11) lag behind the velocity feed-forward form.
  SimOptions pd;
  pd.controller.gains.form = ControlForm::kPd;
  SimOptions literal;
  literal.controller.gains.form = ControlForm::kFfpd;
  const double e_pd = fly(pd).max_position_error_mm;
  const double e_lit = fly(literal).max_position_error_mm;
  std::printf("  sim pd %.3f mm, literal eq. (11) %.3f mm\n", e_pd, e_lit);
  CHECK(e_pd > 5.0 * err[0]);
  CHECK(e_lit > 5.0 * err[0]);
}

TEST(Simulation, TwoRunsAreIdentical) {
  SimOptions o;
  o.plant.encoder_noise_counts = 3.0;
  o.plant.friction_coulomb_Nm = 1.0;
  std::vector<host_sim::LogRow> a, b;
  SimSummary sa, sb;
  CHECK(host_sim::run_simulation(RobotParams{}, tabletennis(), o, sa, &a).status() == Status::kOk);
  CHECK(host_sim::run_simulation(RobotParams{}, tabletennis(), o, sb, &b).status() == Status::kOk);
  LONGS_EQUAL(a.size(), b.size());
  CHECK(a.size() > 4000);
  bool same = true;
  for (std::size_t k = 0; k < a.size() && same; ++k) {
    same = a[k].p_m == b[k].p_m && a[k].alpha_rad == b[k].alpha_rad &&
           a[k].velocity_ref_rad_s == b[k].velocity_ref_rad_s && a[k].drive_torque_Nm == b[k].drive_torque_Nm;
  }
  CHECK(same);
  DOUBLES_EQUAL(sa.max_position_error_mm, sb.max_position_error_mm, 0.0);
}

TEST(Simulation, RejectedMotionNeverStarts) {
  // The second waypoint is outside the workspace box.
  static Motion bad;
  const Vec3 w[3] = {{0.0, 0.0, 0.75}, {0.1, 0.0, 0.7}, {0.0, 0.0, 0.95}};
  CHECK(bad.build(w, 3, 4.0, 98.1).status() == Status::kOk);
  SimSummary s;
  const Result<void> r = host_sim::run_simulation(RobotParams{}, bad, SimOptions{}, s, nullptr);
  CHECK(r.status() == Status::kOutsideWorkspace);
  LONGS_EQUAL(2, r.error().index);
  LONGS_EQUAL(0, s.ticks);  // not a single tick ran, so the drives were never enabled
}

TEST_GROUP(SimulationFaults){};

namespace {

/// A run over CAN with `kind` injected on `axis` at `at_s`, with its log.
SimSummary fly_fault(host_sim::BusFault::Kind kind, int axis, double at_s, std::vector<host_sim::LogRow>& log,
                     bool plausibility_checks = true) {
  SimOptions o;
  o.controller.supervision.check_plausibility = plausibility_checks;
  o.bus = host_sim::SimBus::kCan;
  o.fault.kind = kind;
  o.fault.axis = axis;
  o.fault.at_s = at_s;
  SimSummary s;
  const Result<void> r = host_sim::run_simulation(RobotParams{}, tabletennis(), o, s, &log);
  CHECK_TEXT(r.ok(), r.error().what);
  return s;
}

double outside_box_mm(const std::array<double, 3>& p) {
  const Limits l = RobotParams{}.limits;
  double sq = 0.0;
  for (std::size_t k = 0; k < 3; ++k) {
    const double d = std::max({0.0, l.workspace_min_m[k] - p[k], p[k] - l.workspace_max_m[k]});
    sq += d * d;
  }
  return 1000.0 * std::sqrt(sq);
}

}  // namespace

TEST(SimulationFaults, TheStopReportAgreesWithTheLoggedTruth) {
  // An EMCY on arm 3 at the motion's peak speed (tick 597): whatever the stop does, the report must say
  // what the log of the plant's truth shows, recomputed here from the rows.
  std::vector<host_sim::LogRow> log;
  const SimSummary s = fly_fault(host_sim::BusFault::Kind::kEmcy, 3, 0.597, log);
  const host_sim::StopReport& r = s.stop;
  std::printf("\n  emcy arm 3 at peak speed: %s %s; %.1f mm outside, %.1f mm in %.3f s\n", r.outcome.c_str(),
              r.why.c_str(), r.workspace_excursion_mm, r.stop_distance_mm, r.stop_time_s);
  CHECK(r.fault_injected);
  LONGS_EQUAL(597, r.injection_tick);
  CHECK(r.detected);
  LONGS_EQUAL(s.ticks, log.size());
  std::size_t first_stop = log.size();
  double outside = 0.0;
  for (std::size_t k = 0; k < log.size(); ++k) {
    const auto state = static_cast<ControllerState>(log[k].state);
    if (first_stop == log.size() && (state == ControllerState::kStopping || state == ControllerState::kStopped)) {
      first_stop = k;
    }
    outside = std::max(outside, outside_box_mm(log[k].p_m));
  }
  LONGS_EQUAL(first_stop, r.detected_tick);
  DOUBLES_EQUAL(outside, r.workspace_excursion_mm, 1e-9);
  CHECK(r.limit_touched == (r.workspace_excursion_mm > 0.0 || r.joint_excursion_rad > 0.0));
  const auto& v = log[first_stop].v_m_s;
  DOUBLES_EQUAL(std::sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]), r.speed_at_detection_mps, 1e-12);
  // The path length from the first tick of the stop to the standstill (the end of the stop time).
  const std::size_t end = first_stop + static_cast<std::size_t>(std::llround(r.stop_time_s / s.period_s));
  CHECK(end < log.size());
  double path_mm = 0.0;
  for (std::size_t k = first_stop + 1; k <= end; ++k) {
    double sq = 0.0;
    for (std::size_t i = 0; i < 3; ++i) sq += (log[k].p_m[i] - log[k - 1].p_m[i]) * (log[k].p_m[i] - log[k - 1].p_m[i]);
    path_mm += 1000.0 * std::sqrt(sq);
  }
  DOUBLES_EQUAL(path_mm, r.stop_distance_mm, 1e-6);
  if (r.limit_touched) STRCMP_EQUAL("uncontrolled", r.outcome.c_str());
}

TEST(SimulationFaults, TheDriveAndEncoderFaultsDoWhatTheySay) {
  const std::size_t at = 1000;  // the injection tick (1.0 s)
  std::vector<host_sim::LogRow> log;
  // No torque at all on arm 2 from the tick after the injection, while the drive still reports itself enabled.
  (void)fly_fault(host_sim::BusFault::Kind::kTorqueLost, 2, 1.0, log);
  CHECK(log.size() > at + 2);
  CHECK(log[at].drive_torque_Nm[1] != 0.0);
  for (std::size_t k = at + 1; k < log.size(); ++k) DOUBLES_EQUAL(0.0, log[k].drive_torque_Nm[1], 0.0);
  // Arm 1's torque limited to 10 % of the drive's 150 N m, and reached.
  (void)fly_fault(host_sim::BusFault::Kind::kTorqueSaturated, 1, 1.0, log);
  double peak = 0.0;
  for (std::size_t k = at + 1; k < log.size(); ++k) peak = std::max(peak, std::fabs(log[k].drive_torque_Nm[0]));
  DOUBLES_EQUAL(host_sim::kSaturatedTorqueScale * RobotParams{}.drive.torque_limit_Nm, peak, 1e-9);
  // Arm 3's encoder frozen: the controller reads the same angle every tick while the platform moves.
  // (The supervision's plausibility checks off: they would refuse the samples, as test_fault_matrix shows.)
  (void)fly_fault(host_sim::BusFault::Kind::kEncoderFrozen, 3, 1.0, log, false);
  CHECK(log.size() > at + 5);
  for (std::size_t k = at + 3; k < log.size(); ++k) DOUBLES_EQUAL(log[at + 2].alpha_rad[2], log[k].alpha_rad[2], 0.0);
  CHECK(log.back().p_m != log[at + 2].p_m);
  // Arm 1's encoder jumps by 0.05 rad: one step of the measured angle departs from its trend by that much
  // (the trend is the step before, at most a few mrad at these rates).
  (void)fly_fault(host_sim::BusFault::Kind::kEncoderJump, 1, 1.0, log, false);
  double largest = 0.0;
  for (std::size_t k = at; k < at + 4; ++k) {
    const double step = log[k + 1].alpha_rad[0] - log[k].alpha_rad[0];
    const double trend = log[k].alpha_rad[0] - log[k - 1].alpha_rad[0];
    largest = std::max(largest, std::fabs(step - trend));
  }
  DOUBLES_EQUAL(host_sim::kEncoderJumpRad, largest, 0.005);
}

TEST_GROUP(PlantAgainstCore){};

TEST(PlantAgainstCore, InverseDynamicsTorquesReproduceTheMotionOpenLoop) {
  // Two independent formulations: the core's Lagrange-multiplier inverse
  // dynamics gives tau(t) for the seed's test motion; the plant (mass points,
  // augmented forward dynamics) is driven open loop by it, drives disabled.
  // The torque is applied at the midpoint of each 0.1 ms step, so what is
  // left is the plant's integration error and the torque's variation within a
  // step: both second order, well under a micrometre over the motion.
  RobotParams params;
  params.control_period_s = 1e-4;
  host_sim::PlantOptions po;
  po.substeps = 1;
  host_sim::Plant plant;
  CHECK(plant.configure(params, po).status() == Status::kOk);
  static Motion motion;
  const Vec3 w[2] = {{0.0, 0.0, 0.75}, {-0.2, 0.2, 0.75}};
  CHECK(motion.build(w, 2, 2.0, 39.24).status() == Status::kOk);
  CHECK(plant.reset(w[0]).status() == Status::kOk);
  const DeltaKinematics kin(params);
  const InverseDynamics dyn(params, DynamicsModel::kFull);
  double max_err = 0.0;
  const int steps = static_cast<int>(std::ceil(motion.duration_s() / params.control_period_s));
  for (int k = 0; k < steps; ++k) {
    const double t_mid = (k + 0.5) * params.control_period_s;
    const CartesianSample s = motion.eval(t_mid);
    const Result<DynamicsResult> d = dyn.compute(kin, s.p_m, s.v_m_s, s.a_m_s2);
    CHECK(d.ok());
    CHECK(plant.set_external_torque_Nm({d->tau_Nm[0], d->tau_Nm[1], d->tau_Nm[2]}) == Status::kOk);
    plant.tick();
    const Vec3 want = motion.eval((k + 1) * params.control_period_s).p_m;
    max_err = std::max(max_err, (plant.truth().p_m - want).norm());
  }
  std::printf("\n  plant vs core, open loop over %.4f s: max position difference %.3g m\n", motion.duration_s(),
              max_err);
  CHECK(max_err < 1e-6);  // measured about 1e-8 m
  // And the check can fail: the lumped model's torques miss by far more.
  CHECK(plant.reset(w[0]).status() == Status::kOk);
  const InverseDynamics lumped(params, DynamicsModel::kLumped);
  double lumped_err = 0.0;
  for (int k = 0; k < steps; ++k) {
    const CartesianSample s = motion.eval((k + 0.5) * params.control_period_s);
    const Result<DynamicsResult> d = lumped.compute(kin, s.p_m, s.v_m_s, s.a_m_s2);
    CHECK(plant.set_external_torque_Nm({d->tau_Nm[0], d->tau_Nm[1], d->tau_Nm[2]}) == Status::kOk);
    plant.tick();
    lumped_err = std::max(lumped_err, (plant.truth().p_m - motion.eval((k + 1) * params.control_period_s).p_m).norm());
  }
  std::printf("  with the lumped model's torques instead: %.3g m\n", lumped_err);
  CHECK(lumped_err > 100.0 * max_err);
}

TEST_GROUP(SimulationAllocations){};

namespace {

/// Runs the real run_simulation() with the allocation counter armed around its loop alone.
std::uint64_t allocations_in_the_loop(SimOptions o, std::vector<host_sim::LogRow>* log, SimSummary& s) {
  o.on_loop_start = [] { test::AllocCounter::arm(); };
  o.on_loop_end = [] { test::AllocCounter::disarm(); };
  CHECK(host_sim::run_simulation(RobotParams{}, tabletennis(), o, s, log).ok());
  return test::AllocCounter::count();
}

}  // namespace

TEST(SimulationAllocations, NothingAllocatesInTheLoopWithDirectDrives) {
  SimSummary s;
  std::vector<host_sim::LogRow> log;
  LONGS_EQUAL(0, allocations_in_the_loop(SimOptions{}, &log, s));
  CHECK(s.completed);
  CHECK(s.ticks > 4500);
  LONGS_EQUAL(s.ticks, log.size());
}

TEST(SimulationAllocations, NothingAllocatesInTheLoopOverTheCanBus) {
  SimOptions o;
  o.bus = host_sim::SimBus::kCan;
  SimSummary s;
  LONGS_EQUAL(0, allocations_in_the_loop(o, nullptr, s));
  CHECK(s.completed);
  CHECK(s.can.sdo_transfers > 0);  // the bring-up by SDO ran inside the counted loop
}

TEST(SimulationAllocations, NothingAllocatesInTheLoopThroughAFaultAndTheStop) {
  SimOptions o;
  o.bus = host_sim::SimBus::kCan;
  o.fault.kind = host_sim::BusFault::Kind::kHeartbeatStop;
  o.fault.axis = 2;
  o.fault.at_s = 1.5;
  SimSummary s;
  LONGS_EQUAL(0, allocations_in_the_loop(o, nullptr, s));
  CHECK(!s.completed);
  CHECK(s.drives_disabled_at_end);
}
