// Identification (tools/identify/identify.*, robotenis identify): the robot's
// masses and inertias from a logged run. The test that matters: the plant 20 %
// heavier flies the excitation motion; its log (written and read back as CSV)
// gives the heavier robot's parameters; the table-tennis motion flown with
// that model in the feed-forward tracks as well as the nominal controller on
// the nominal plant. Then the regressor on a robot at rest (nothing excites
// the inertia), the log's errors, and the robot file written and read back.
#include <cmath>
#include <cstdio>
#include <fstream>
#include <memory>
#include <string>
#include <thread>
#include <vector>

#include "config/motion_file.hpp"
#include "config/robot_file.hpp"
#include "host_sim/simulation.hpp"
#include "tools/fw/run_log.hpp"
#include "tools/identify/identify.hpp"

#include <CppUTest/TestHarness.h>

using namespace robotenis;

namespace {

/// The table-tennis motion's waypoints, read before main() so that CppUTest's leak check does not
/// count the built-in motion's text, kept for the whole run.
const Result<std::vector<Vec3>> kTableTennis = config::load_waypoints("");

std::string temp_path(const char* name) { return std::string("/tmp/robotenis_test_identify_") + name; }

std::string error_of(const Result<tools::IdentifyLog>& r) { return r.ok() ? "" : r.error().context.data(); }

/// The heavier robot: what the plant is with mass_scale 1.2.
RobotParams scaled(double f) {
  RobotParams p{};
  p.inertia.arm_mass_kg *= f;
  p.inertia.arm_motor_inertia_kgm2 *= f;
  p.inertia.forearm_mass_kg *= f;
  p.inertia.platform_mass_kg *= f;
  return p;
}

host_sim::SimSummary fly(const MotionPath& motion, const host_sim::SimOptions& o, std::vector<host_sim::LogRow>* log,
                         const RobotParams& robot = RobotParams{}) {
  host_sim::SimSummary s;
  const Result<void> r = host_sim::run_simulation(robot, motion, o, s, log);
  CHECK_TEXT(r.ok(), r.ok() ? "" : r.error().context.data());
  return s;
}

/// The excitation motion (gentler than the table-tennis motion: the heavier robot must not reach
/// its drives' limits) flown against the plant 20 % heavier, its log in `rows`.
host_sim::SimSummary fly_excitation_heavier(std::vector<host_sim::LogRow>& rows) {
  const std::vector<Vec3> w = tools::excitation_waypoints(RobotParams{});
  auto excite = std::make_unique<Motion>();
  CHECK(excite->build(w.data(), static_cast<int>(w.size()), 3.0, 50.0).ok());
  host_sim::SimOptions o;
  o.plant.mass_scale = 1.2;
  return fly(*excite, o, &rows);
}

/// The run's log written as CSV (as `robotenis sim --log` does) and read back as identify reads it.
Result<tools::IdentifyLog> logged(const std::vector<host_sim::LogRow>& rows, const char* name) {
  const std::string csv = temp_path(name);
  CHECK(host_sim::write_log_csv(csv, rows).ok());
  Result<tools::IdentifyLog> log = tools::read_identify_log(csv);
  CHECK_TEXT(log.ok(), error_of(log).c_str());
  return log;
}

/// The robot file of the realistic plant's drives: their PI's K_I and the gear's stiffness.
RobotParams realistic_drives() {
  RobotParams robot;
  robot.drive.velocity_integral_gain_Nm_per_rad = 600.0;
  robot.drive.gear_stiffness_Nm_per_rad = 1.0e5;
  return robot;
}

/// The excitation motion the realistic-plant tests fly: at 2.5 m/s and 35 m/s^2, gentler than
/// fly_excitation_heavier's (a log where a PI drive reached its torque limit is refused).
std::unique_ptr<Motion> realistic_excitation(const RobotParams& robot) {
  const std::vector<Vec3> w = tools::excitation_waypoints(robot);
  auto excite = std::make_unique<Motion>();
  CHECK(excite->build(w.data(), static_cast<int>(w.size()), 2.5, 35.0).ok());
  return excite;
}

}  // namespace

TEST_GROUP(Identify){};

TEST(Identify, TheHeavierPlantsMassesFromItsExcitationRunAndItsModelTracksAsTheNominalOne) {
  const RobotParams nominal{};
  std::vector<host_sim::LogRow> rows;
  const host_sim::SimSummary run = fly_excitation_heavier(rows);
  CHECK(run.completed);
  const Result<tools::IdentifyLog> log = logged(rows, "run.csv");
  const Result<tools::Identification> id = tools::identify(nominal, *log, tools::IdentifyOptions{});
  CHECK_TEXT(id.ok(), id.ok() ? "" : id.error().context.data());
  const RobotParams truth = scaled(1.2);
  const double expected[4] = {truth.inertia.arm_motor_inertia_kgm2, truth.inertia.arm_mass_kg,
                              truth.inertia.forearm_mass_kg, truth.inertia.platform_mass_kg};
  LONGS_EQUAL(4, id->params.size());
  for (std::size_t k = 0; k < 4; ++k) {
    const tools::IdentifiedParam& p = id->params[k];
    std::printf("\n  %s: %.6g (truth %.6g, %+.3f %%), std error %.2g", p.name.c_str(), p.value, expected[k],
                100.0 * (p.value / expected[k] - 1.0), p.std_error);
    // Measured: within 0.1 % of the truth (the plant is noise-free but for the encoders' counts).
    DOUBLES_EQUAL(expected[k], p.value, 0.002 * expected[k]);
    CHECK(p.std_error > 0.0 && p.std_error < 0.01 * expected[k]);
  }
  std::printf("\n  condition number %.1f, %zu rows, rms residual %.3f N m\n", id->condition_number, id->samples,
              id->rms_residual_Nm[0]);
  CHECK(id->condition_number > 1.0 && id->condition_number < 100.0);
  CHECK(id->samples > 5000);
  // The identified model in the feed-forward of the table-tennis motion against the heavier plant.
  const Result<void> ok = config::check_model_robot(nominal, id->robot, "identified");
  CHECK(ok.ok());
  const Result<std::vector<Vec3>>& wp = kTableTennis;
  CHECK(wp.ok());
  auto table_tennis = std::make_unique<Motion>();
  CHECK(table_tennis->build(wp->data(), static_cast<int>(wp->size()), 4.0, 98.1).ok());
  host_sim::SimOptions heavy;
  heavy.plant.mass_scale = 1.2;
  heavy.model_robot = id->robot;
  const double identified_mm = fly(*table_tennis, heavy, nullptr).max_position_error_mm;
  heavy.model_robot.reset();
  const double unidentified_mm = fly(*table_tennis, heavy, nullptr).max_position_error_mm;
  const double nominal_mm = fly(*table_tennis, host_sim::SimOptions{}, nullptr).max_position_error_mm;
  std::printf("  table tennis, plant x1.2: %.4f mm with the identified model, %.3f mm without; nominal %.4f mm\n",
              identified_mm, unidentified_mm, nominal_mm);
  CHECK(identified_mm < 2.0 * nominal_mm);
  CHECK(unidentified_mm > 0.5);
}

// The realistic plant (PI drives, current lag, an elastic gear with play, friction, a payload,
// encoder noise, a jittered sample) 20 % heavier, the drives' K_I and the gear's stiffness in the
// robot file (what the controller and identify take into account), and a gentler excitation: a PI
// drive at its limit holds its integral, which the log cannot show (identify refuses such a log).
/// A simulated tick's telemetry as the controller published it (the fields robotenis-fw logs).
ControllerTelemetry telemetry_of(const host_sim::LogRow& r, double period_s) {
  ControllerTelemetry t;
  t.tick = static_cast<std::uint64_t>(std::llround(r.t_s / period_s));
  t.motion_time_s = r.motion_time_s;
  t.state = static_cast<ControllerState>(r.state);
  t.segment = r.segment;
  const auto vec = [](const std::array<double, 3>& a) { return Vec3(a[0], a[1], a[2]); };
  t.desired.p_m = vec(r.p_d_m);
  t.alpha_d_rad = vec(r.alpha_d_rad);
  t.alpha_rad = vec(r.alpha_rad);
  t.alpha_dot_rad_s = vec(r.alpha_dot_rad_s);
  t.alpha_dot_d_rad_s = vec(r.alpha_dot_d_rad_s);
  t.tau_d_Nm = vec(r.tau_d_Nm);
  t.velocity_ref_rad_s = vec(r.velocity_ref_rad_s);
  return t;
}

// robotenis-fw --log (tools/fw/run_log.*) writes what the controller knows, from its telemetry, by
// a thread of its own: the same run's telemetry through it identifies the same robot as the
// simulation's own log, to the last digit; a flood it cannot keep up with is counted and leaves a
// gap that identify names.
TEST(Identify, TheFirmwaresLogIdentifiesTheRobotAsTheSimulationsLogDoes) {
  const RobotParams nominal{};
  std::vector<host_sim::LogRow> rows;
  CHECK(fly_excitation_heavier(rows).completed);
  const Result<tools::IdentifyLog> sim_log = logged(rows, "sim.csv");
  const std::string fw_csv = temp_path("fw.csv");
  Result<std::unique_ptr<tools::RunLog>> run_log = tools::RunLog::open(fw_csv, nominal);
  CHECK_TEXT(run_log.ok(), run_log.ok() ? "" : run_log.error().context.data());
  for (std::size_t i = 0; i < rows.size(); ++i) {
    (*run_log)->push(telemetry_of(rows[i], nominal.control_period_s));
    if (i % 1000 == 999) std::this_thread::sleep_for(std::chrono::milliseconds(20));  // a second's ticks, paced
  }
  CHECK((*run_log)->close().ok());
  LONGS_EQUAL(0, (*run_log)->dropped());
  LONGS_EQUAL(rows.size(), (*run_log)->written());
  const Result<tools::IdentifyLog> fw_log = tools::read_identify_log(fw_csv);
  CHECK_TEXT(fw_log.ok(), error_of(fw_log).c_str());
  const Result<tools::Identification> from_sim = tools::identify(nominal, *sim_log, tools::IdentifyOptions{});
  const Result<tools::Identification> from_fw = tools::identify(nominal, *fw_log, tools::IdentifyOptions{});
  CHECK(from_sim.ok() && from_fw.ok());
  LONGS_EQUAL(from_sim->params.size(), from_fw->params.size());
  for (std::size_t k = 0; k < from_sim->params.size(); ++k) {
    std::printf("\n  %s: %.9g from the firmware's log, %.9g from the simulation's", from_fw->params[k].name.c_str(),
                from_fw->params[k].value, from_sim->params[k].value);
    DOUBLES_EQUAL(from_sim->params[k].value, from_fw->params[k].value, 1e-12 * std::fabs(from_sim->params[k].value));
  }
  LONGS_EQUAL(from_sim->samples, from_fw->samples);

  // A flood: a run's records at once, faster than the writer drains its 4096-record queue, then the
  // next ticks at their pace: what the queue could not take is counted, and the gap it leaves
  // before those next ticks is named by identify.
  const std::string flood_csv = temp_path("flood.csv");
  Result<std::unique_ptr<tools::RunLog>> flood = tools::RunLog::open(flood_csv, nominal);
  CHECK(flood.ok());
  for (const host_sim::LogRow& r : rows) (*flood)->push(telemetry_of(r, nominal.control_period_s));
  std::this_thread::sleep_for(std::chrono::milliseconds(100));
  for (std::size_t i = 0; i < 100; ++i) {
    ControllerTelemetry next = telemetry_of(rows.back(), nominal.control_period_s);
    next.tick += 1 + i;
    (*flood)->push(next);
  }
  CHECK((*flood)->close().ok());
  LONGS_EQUAL(rows.size() + 100, (*flood)->pushed());
  LONGS_EQUAL((*flood)->pushed(), (*flood)->written() + (*flood)->dropped());
  std::printf("\n  flood: %llu pushed, %llu written, %llu lost\n", static_cast<unsigned long long>((*flood)->pushed()),
              static_cast<unsigned long long>((*flood)->written()),
              static_cast<unsigned long long>((*flood)->dropped()));
  const Result<tools::IdentifyLog> gaps = tools::read_identify_log(flood_csv);
  if ((*flood)->dropped() > 0) {
    CHECK_TEXT(!gaps.ok() && error_of(gaps).find("not evenly spaced") != std::string::npos, error_of(gaps).c_str());
  } else {
    CHECK_TEXT(gaps.ok(), error_of(gaps).c_str());  // the writer kept up (a rare schedule): nothing lost
  }

  // A file that cannot be created: named, before anything runs.
  const Result<std::unique_ptr<tools::RunLog>> nowhere = tools::RunLog::open("/nonexistent/dir/run.csv", nominal);
  CHECK(nowhere.status() == Status::kIoError);
  CHECK_TEXT(std::string(nowhere.error().context.data()).find("--log: cannot create") != std::string::npos,
             nowhere.error().context.data());
}

TEST(Identify, TheRealisticPlantsMassesWithThePiDrivesAndTheGearTakenIntoAccount) {
  const RobotParams robot = realistic_drives();
  const std::unique_ptr<Motion> excite = realistic_excitation(robot);
  host_sim::SimOptions o;
  o.plant = host_sim::realistic_plant_options(robot);
  o.plant.mass_scale = 1.2;
  o.controller.gains.kd = 1.0;  // Kd = 2 is unstable against this gear (docs/realistic-plant.md)
  std::vector<host_sim::LogRow> rows;
  CHECK(fly(*excite, o, &rows, robot).completed);
  const Result<tools::IdentifyLog> log = logged(rows, "realistic.csv");
  tools::IdentifyOptions opt;
  opt.friction = true;
  opt.half_window = 30;  // the jitter's noise on the angles' steps wants a wider window than 8 ms
  const Result<tools::Identification> id = tools::identify(robot, *log, opt);
  CHECK_TEXT(id.ok(), id.ok() ? "" : id.error().context.data());
  // The truth: the heavier robot with the payload on its platform.
  const RobotParams truth = scaled(1.2);
  const double want[4] = {truth.inertia.arm_motor_inertia_kgm2, truth.inertia.arm_mass_kg,
                          truth.inertia.forearm_mass_kg, truth.inertia.platform_mass_kg + o.plant.payload_kg};
  for (int k = 0; k < 4; ++k) {
    const tools::IdentifiedParam& got = id->params[static_cast<std::size_t>(k)];
    std::printf("\n  %s: %.5g (true %.5g, %+.2f %%)", got.name.c_str(), got.value, want[k],
                100.0 * (got.value / want[k] - 1.0));
    CHECK_TEXT(std::fabs(got.value / want[k] - 1.0) < 0.02, got.name.c_str());  // measured within 1 %
  }
  // Without K_I in the robot file the drives' integral is unexplained torque and the fit fails.
  const Result<tools::Identification> blind = tools::identify(RobotParams{}, *log, opt);
  CHECK(!blind.ok() || std::fabs(blind->params[1].value / want[1] - 1.0) > 0.2);
  // Or the drives' K_I found in the log too (identify --drive-integral), the robot file without it.
  RobotParams no_ki = robot;
  no_ki.drive.velocity_integral_gain_Nm_per_rad = 0.0;
  tools::IdentifyOptions fit = opt;
  fit.drive_integral = true;
  const Result<tools::Identification> found = tools::identify(no_ki, *log, fit);
  CHECK_TEXT(found.ok(), found.ok() ? "" : found.error().context.data());
  const tools::IdentifiedParam& ki = found->params.back();
  STRCMP_EQUAL("drive.velocity_integral_gain_Nm_per_rad", ki.name.c_str());
  std::printf("\n  with --drive-integral: K_I %.1f N m/rad (true 600, std error %.2g)", ki.value, ki.std_error);
  DOUBLES_EQUAL(ki.value, found->robot.drive.velocity_integral_gain_Nm_per_rad, 0.0);
  DOUBLES_EQUAL(600.0, ki.value, 0.03 * 600.0);
  for (int k = 0; k < 4; ++k) {
    const tools::IdentifiedParam& got = found->params[static_cast<std::size_t>(k)];
    std::printf("\n  %s: %.5g (%+.2f %%)", got.name.c_str(), got.value, 100.0 * (got.value / want[k] - 1.0));
    CHECK_TEXT(std::fabs(got.value / want[k] - 1.0) < 0.02, got.name.c_str());
  }
  // Not from the drives' torque samples: the integral is a function of the references.
  fit.torque = tools::TorqueSource::kDrive;
  CHECK(tools::identify(no_ki, *log, fit).status() == Status::kInvalidArgument);
  // The table-tennis motion with the identified model, against the same plant: as the nominal-mass
  // robot tracks with the nominal model (within 2x), and better than with the nominal model.
  auto table_tennis = std::make_unique<Motion>();
  CHECK(table_tennis->build(kTableTennis->data(), static_cast<int>(kTableTennis->size()), 4.0, 98.1).ok());
  o.model_robot = id->robot;
  const double identified_mm = fly(*table_tennis, o, nullptr, robot).max_position_error_mm;
  o.model_robot.reset();
  const double unidentified_mm = fly(*table_tennis, o, nullptr, robot).max_position_error_mm;
  o.plant.mass_scale = 1.0;
  const double nominal_mm = fly(*table_tennis, o, nullptr, robot).max_position_error_mm;
  std::printf("\n  table tennis, realistic plant x1.2: %.3f mm identified, %.3f mm nominal model; x1 %.3f mm\n",
              identified_mm, unidentified_mm, nominal_mm);
  CHECK(identified_mm < 2.0 * nominal_mm);
  CHECK(unidentified_mm > 1.5 * identified_mm);
}

// The gears' stiffness is no column of the regressor (the wind-up moves the angles), so identify
// --gear-stiffness searches it: the fit at each stiffness, the least residual. On the realistic
// plant without the gear's play it finds the spring; with the preset's 2 arcmin of play, which
// makes the gear softer at small torques, an effective stiffness below it.
TEST(Identify, TheGearsStiffnessIsTheOneThatLeavesTheLeastResidual) {
  const RobotParams robot = realistic_drives();  // the controller's file for the flights, as a lab's is
  const std::unique_ptr<Motion> excite = realistic_excitation(robot);
  tools::IdentifyOptions opt;
  opt.friction = true;
  opt.drive_integral = true;
  opt.gear_stiffness = true;
  opt.half_window = 30;
  RobotParams blank;  // what identify is told: nothing of the drives or the gear
  const auto stiffness_from = [&](double backlash_rad, const char* name) {
    host_sim::SimOptions o;
    o.plant = host_sim::realistic_plant_options(robot);
    o.plant.gear.backlash_rad = backlash_rad;
    o.controller.gains.kd = 1.0;
    std::vector<host_sim::LogRow> rows;
    CHECK(fly(*excite, o, &rows, robot).completed);
    const Result<tools::IdentifyLog> log = logged(rows, name);
    const Result<tools::Identification> id = tools::identify(blank, *log, opt);
    CHECK_TEXT(id.ok(), id.ok() ? "" : id.error().context.data());
    const tools::IdentifiedParam& k = id->params.back();
    STRCMP_EQUAL("drive.gear_stiffness_Nm_per_rad", k.name.c_str());
    DOUBLES_EQUAL(k.value, id->robot.drive.gear_stiffness_Nm_per_rad, 0.0);
    const tools::IdentifiedParam& ki = id->params[id->params.size() - 2];
    STRCMP_EQUAL("drive.velocity_integral_gain_Nm_per_rad", ki.name.c_str());
    std::printf("\n  play %.2g arcmin: k %.0f N m/rad (std error %.3g), K_I %.1f", backlash_rad * 60.0 * 180.0 / M_PI,
                k.value, k.std_error, ki.value);
    DOUBLES_EQUAL(600.0, ki.value, 0.01 * 600.0);
    CHECK(k.std_error > 0.0 && k.std_error < 0.05 * k.value);
    return k.value;
  };
  // The spring is 1e5 N m/rad; found 1.26e5: the residual's minimum is shallow (the current loop's
  // lag and the jitter are in the residual too), and the standard error, from a residual that is
  // not white, says 1.2 %. So the search gives the gear's order and a bias of about a quarter.
  const double spring = stiffness_from(0.0, "gear-no-play.csv");
  CHECK(spring > 1.1e5 && spring < 1.4e5);
  // With the play: softer, measured 4.2e4..4.9e4 depending on the flight.
  const double effective = stiffness_from(host_sim::realistic_plant_options(robot).gear.backlash_rad, "gear-play.csv");
  CHECK(effective > 0.38e5 && effective < 0.55e5);
}

TEST(Identify, ALogWhereAPiDriveSaturatedIsRefused) {
  RobotParams robot;
  robot.drive.velocity_integral_gain_Nm_per_rad = 600.0;
  const std::vector<Vec3> w = tools::excitation_waypoints(robot);
  auto excite = std::make_unique<Motion>();
  CHECK(excite->build(w.data(), static_cast<int>(w.size()), 4.0, 80.0).ok());
  host_sim::SimOptions o;
  o.plant.mass_scale = 1.35;  // saturates a few ticks: the model's torque check does not know the masses
  std::vector<host_sim::LogRow> rows;
  const host_sim::SimSummary run = fly(*excite, o, &rows, robot);
  CHECK(run.saturated_ticks[0] + run.saturated_ticks[1] + run.saturated_ticks[2] > 0);
  const Result<tools::IdentifyLog> log = logged(rows, "saturated.csv");
  const Result<tools::Identification> id = tools::identify(robot, *log, tools::IdentifyOptions{});
  CHECK(!id.ok());
  if (!id.ok()) STRCMP_CONTAINS("a PI drive at its torque limit", id.error().context.data());
}

TEST(Identify, TheJointsFrictionToo) {
  const std::vector<Vec3> w = tools::excitation_waypoints(RobotParams{});
  auto excite = std::make_unique<Motion>();
  CHECK(excite->build(w.data(), static_cast<int>(w.size()), 3.0, 50.0).ok());
  host_sim::SimOptions o;
  o.plant.mass_scale = 1.2;
  o.plant.friction_viscous_Nms_per_rad = 0.5;
  o.plant.friction_coulomb_Nm = 2.0;
  std::vector<host_sim::LogRow> rows;
  CHECK(fly(*excite, o, &rows).completed);
  const Result<tools::IdentifyLog> log = logged(rows, "friction.csv");
  tools::IdentifyOptions opt;
  opt.friction = true;
  const Result<tools::Identification> id = tools::identify(RobotParams{}, *log, opt);
  CHECK(id.ok());
  LONGS_EQUAL(6, id->params.size());
  STRCMP_EQUAL("friction_viscous_Nms_per_rad", id->params[4].name.c_str());
  std::printf("\n  friction: B %.4f (0.5), C %.4f (2.0); m_c %.5f (1.2)\n", id->params[4].value, id->params[5].value,
              id->params[3].value);
  DOUBLES_EQUAL(0.5, id->params[4].value, 0.02);  // measured 0.503
  DOUBLES_EQUAL(2.0, id->params[5].value, 0.05);  // measured 1.991
  DOUBLES_EQUAL(1.2, id->params[3].value, 0.003);
  // Without the friction terms the same log gives worse masses: what the friction does is put on them.
  const Result<tools::Identification> without = tools::identify(RobotParams{}, *log, tools::IdentifyOptions{});
  CHECK(without.ok());
  CHECK(std::fabs(without->params[3].value - 1.2) > 10.0 * std::fabs(id->params[3].value - 1.2));
}

TEST(Identify, ARobotAtRestDoesNotExciteTheInertia) {
  // A log of the robot holding still: every acceleration 0, so the arm's inertia has no column.
  tools::IdentifyLog log;
  log.period_s = 1e-3;
  for (int i = 0; i < 200; ++i) {
    log.state.push_back(static_cast<int>(ControllerState::kRunning));
    log.alpha_rad.push_back({0.3, 0.3, 0.3});
    log.vel_ref.push_back({0.0, 0.0, 0.0});
  }
  const Result<tools::Identification> id = tools::identify(RobotParams{}, log, tools::IdentifyOptions{});
  CHECK(!id.ok());
  // At rest the inertia has no column and the three masses' gravity columns are parallel at this
  // symmetric pose: the message names one parameter of what is left unexcited.
  STRCMP_CONTAINS("the motion does not excite inertia.", id.error().context.data());
  STRCMP_CONTAINS("fly one from identify --excite", id.error().context.data());
}

TEST(Identify, TheLogsErrorsNameTheColumnAndTheLine) {
  const Result<tools::IdentifyLog> no_alpha =
      tools::parse_identify_log("t,state,alpha1,alpha2\n0,2,0,0\n0.001,2,0,0\n", "x.csv");
  STRCMP_CONTAINS("no column 'alpha3'", error_of(no_alpha).c_str());
  const Result<tools::IdentifyLog> bad_cell = tools::parse_identify_log(
      "t,state,alpha1,alpha2,alpha3,vel_ref1,vel_ref2,vel_ref3\n0,2,0,0,0,0,0,0\n0.001,2,0,abc,0,0,0,0\n", "x.csv");
  STRCMP_CONTAINS("line 3, column alpha2: 'abc' is not a finite number", error_of(bad_cell).c_str());
  const Result<tools::IdentifyLog> uneven =
      tools::parse_identify_log("t,state,alpha1,alpha2,alpha3\n0,2,0,0,0\n0.001,2,0,0,0\n0.0025,2,0,0,0\n", "x.csv");
  STRCMP_CONTAINS("line 4: t = 0.0025, the rows are not evenly spaced", error_of(uneven).c_str());
  const Result<tools::IdentifyLog> short_row =
      tools::parse_identify_log("t,state,alpha1,alpha2,alpha3\n0,2,0,0\n", "x.csv");
  STRCMP_CONTAINS("line 2: 4 cells, the header has 5", error_of(short_row).c_str());
  CHECK(tools::read_identify_log("/nonexistent/run.csv").status() == Status::kIoError);
  // Found by the fuzzer: a state far outside a byte (it was cast to int).
  const Result<tools::IdentifyLog> huge_state =
      tools::parse_identify_log("t,state,alpha1,alpha2,alpha3\n0,1.1e37,0,0,0\n", "x.csv");
  STRCMP_CONTAINS("line 2, column state: 1.1e+37 is not a controller state", error_of(huge_state).c_str());
  // A log without the torque source asked for.
  const Result<tools::IdentifyLog> no_ref =
      tools::parse_identify_log("t,state,alpha1,alpha2,alpha3\n0,2,0,0,0\n0.001,2,0,0,0\n", "x.csv");
  CHECK(no_ref.ok());
  const Result<tools::Identification> id = tools::identify(RobotParams{}, *no_ref, tools::IdentifyOptions{});
  STRCMP_CONTAINS("vel_ref1..3", id.error().context.data());
  tools::IdentifyOptions bad;
  bad.half_window = 1;
  STRCMP_CONTAINS("half window", tools::identify(RobotParams{}, *no_ref, bad).error().context.data());
}

TEST(Identify, TheRobotFileWrittenReadsBackToTheSameRobot) {
  RobotParams p = scaled(1.2345678901234567);
  p.geometry.arm_azimuth_rad[1] += 1e-3;
  p.can.node_ids = {4, 5, 6};
  p.control_kp_per_s = 350.0;
  p.control_kd = 0.95;
  const std::string text = config::robot_file_text(p, "a header\nof two lines");
  CHECK(text.rfind("# a header\n# of two lines\n", 0) == 0);
  const Result<RobotParams> back = config::parse_robot_text(text, "written");
  CHECK_TEXT(back.ok(), back.ok() ? "" : back.error().context.data());
  DOUBLES_EQUAL(p.inertia.arm_mass_kg, back->inertia.arm_mass_kg, 0.0);
  DOUBLES_EQUAL(p.inertia.arm_motor_inertia_kgm2, back->inertia.arm_motor_inertia_kgm2, 0.0);
  DOUBLES_EQUAL(p.inertia.forearm_mass_kg, back->inertia.forearm_mass_kg, 0.0);
  DOUBLES_EQUAL(p.inertia.platform_mass_kg, back->inertia.platform_mass_kg, 0.0);
  DOUBLES_EQUAL(p.geometry.arm_azimuth_rad[1], back->geometry.arm_azimuth_rad[1], 1e-15);
  DOUBLES_EQUAL(p.limits.joint_max_rad, back->limits.joint_max_rad, 1e-15);
  LONGS_EQUAL(6, back->can.node_ids[2]);
  DOUBLES_EQUAL(350.0, back->control_kp_per_s, 0.0);  // the tuned gains travel with the identified masses
  DOUBLES_EQUAL(0.95, back->control_kd, 0.0);
  CHECK(back->drive.encoder_counts_per_motor_rev == p.drive.encoder_counts_per_motor_rev);
}
