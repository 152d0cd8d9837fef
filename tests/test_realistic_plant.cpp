// The controller against drives and gears as they behave (the `realistic`
// plant, host_sim::realistic_plant_options, docs/realistic-plant.md), on the
// paper's 3 s / 10 g motion flown through its via-points: what the default
// controller gives, and what knowing the drive's PI loop and the gear's
// stiffness (the robot file's [drive] keys, DriveIntegral and GearCompliance)
// gives back. Each figure is the closed loop's, measured on the plant's truth.
#include <array>
#include <cstdio>

#include "config/motion_file.hpp"
#include "host_sim/simulation.hpp"
#include "planning/pass_through_motion.hpp"

#include <CppUTest/TestHarness.h>

using namespace robotenis;
using host_sim::SimOptions;
using host_sim::SimSummary;

namespace {

constexpr int kCapacity = pass_through_pieces_for(Motion::kMaxWaypoints);
std::array<PlannedPiece, kCapacity> g_storage;

const PassThroughMotion& paper() {
  static PassThroughMotion motion{g_storage.data(), kCapacity};
  static bool planned = false;
  if (!planned) {
    const Result<std::vector<Vec3>> w = config::load_waypoints(ROBOTENIS_SOURCE_DIR "/tools/data/motion-paper.csv");
    CHECK_TEXT(w.ok(), w.ok() ? "" : w.error().what);
    const Result<void> r = motion.plan(w->data(), static_cast<int>(w->size()), PassThroughLimits{});
    CHECK_TEXT(r.ok(), r.ok() ? "" : r.error().what);
    planned = true;
  }
  return motion;
}

SimSummary fly(const RobotParams& robot, const SimOptions& o, const char* what) {
  SimSummary s;
  SimOptions opt = o;
  opt.record_log = false;
  const Result<void> r = host_sim::run_simulation(robot, paper(), opt, s, nullptr);
  CHECK_TEXT(r.ok(), r.ok() ? "" : r.error().what);
  std::printf("\n  %s: max %.3f mm, rms %.3f mm%s", what, s.max_position_error_mm, s.rms_position_error_mm,
              s.completed ? "" : " (not completed)");
  return s;
}

// The robot file of a lab that knows its drives: their PI's K_I, the gear's stiffness, and the
// rotor and damping with it (the preset's), so that the stability check models the gear.
RobotParams known_drives(const RobotParams& plant) {
  RobotParams r;
  r.drive.velocity_integral_gain_Nm_per_rad = plant.drive.velocity_gain_Nms_per_rad * 20.0;
  r.drive.gear_stiffness_Nm_per_rad = 1.0e5;
  r.drive.rotor_inertia_kgm2 = 0.02;
  r.drive.gear_damping_Nms_per_rad = 3.65;
  return r;
}

}  // namespace

TEST_GROUP(RealisticPlant){};

TEST(RealisticPlant, TheDefaultControllerStaysUnderThePrototypesTenMillimetres) {
  SimOptions o;
  o.plant = host_sim::realistic_plant_options(RobotParams{});
  const SimSummary s = fly(RobotParams{}, o, "realistic plant, default controller");
  CHECK(s.completed);
  // Measured 6.33 mm: the drive's integral and the gear's wind-up, neither in eq. (10), and Kd = 2
  // against the gear's resonance. The prototype's figure is < 10 mm; the goal, < 2 mm, is missed
  // with this robot file, which says nothing of the drives (test_cli flies the one that does: 0.862 mm).
  CHECK(s.max_position_error_mm > 5.5);
  CHECK(s.max_position_error_mm < 7.0);
}

TEST(RealisticPlant, KnowingTheDrivesAndTheGearMeetsTwoMillimetres) {
  const RobotParams robot = known_drives(RobotParams{});
  SimOptions o;
  o.plant = host_sim::realistic_plant_options(robot);
  o.controller.gains.kd = 1.0;
  const SimSummary known = fly(robot, o, "realistic plant, K_I and k known, Kd 1");
  CHECK(known.completed);
  CHECK(known.max_position_error_mm < 1.0);  // measured 0.862 mm
  // The same gains with the reference robot file (eq. 10, a rigid gear): the integral and the wind-up come back.
  const SimSummary unknown = fly(RobotParams{}, o, "realistic plant, Kd 1");
  CHECK(unknown.completed);
  CHECK(unknown.max_position_error_mm > 4.5);  // measured 5.47 mm
}

// Each model on its own, on an otherwise ideal plant: what it corrects, and that it is off when not set.
TEST(RealisticPlant, TheDrivesIntegralIsTakenOutOfTheFeedForward) {
  RobotParams pi;
  pi.drive.velocity_integral_gain_Nm_per_rad = 600.0;
  // The plant takes the robot file's K_I; the controller too.
  const SimSummary known = fly(pi, SimOptions{}, "PI drives, K_I known");
  CHECK(known.completed);
  CHECK(known.max_position_error_mm < 0.03);  // measured 0.016 mm (nominal: 0.007 mm)
  SimOptions o;
  o.plant.drive.integral_gain_Nm_per_rad = 600.0;
  const SimSummary unknown = fly(RobotParams{}, o, "PI drives, K_I not known");
  CHECK(unknown.max_position_error_mm > 2.5);  // measured 3.01 mm
}

TEST(RealisticPlant, TheGearsWindUpIsAddedToTheMotorsReference) {
  RobotParams elastic;
  elastic.drive.gear_stiffness_Nm_per_rad = 1.0e5;
  SimOptions o;
  o.controller.gains.kd = 1.0;
  const SimSummary known = fly(elastic, o, "elastic gear, k known, Kd 1");
  CHECK(known.completed);
  o.plant.gear.stiffness_Nm_per_rad = 1.0e5;
  const SimSummary unknown = fly(RobotParams{}, o, "elastic gear, k not known, Kd 1");
  CHECK(unknown.completed);
  CHECK(known.max_position_error_mm < 0.25);   // measured 0.161 mm
  CHECK(unknown.max_position_error_mm > 0.9);  // measured 1.156 mm
}
