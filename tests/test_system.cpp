// The one assembly (ControllerStack) and the loaders of config/, called
// directly: what they refuse, and that what they accept is what they were given.
#include <cstring>
#include <memory>
#include <string>
#include <vector>

#include "config/motion_file.hpp"
#include "config/parse.hpp"
#include "config/robot_file.hpp"
#include "host_sim/direct_drives.hpp"
#include "host_sim/plant.hpp"
#include "scheduler/clock.hpp"
#include "system/controller_stack.hpp"

#include <CppUTest/TestHarness.h>

using namespace robotenis;

namespace {
// The built-in motion's text is made on first use: made before main(), so CppUTest's leak checker does not count it.
const std::string& kBuiltinMotionText = config::builtin_tabletennis_motion_text();
}  // namespace

TEST_GROUP(ControllerStack){};

TEST(ControllerStack, RunsAtTheRobotsPeriodAndRefusesOutOfOrderCalls) {
  RobotParams params;
  params.control_period_s = 0.002;
  auto plant = std::make_unique<host_sim::Plant>();
  CHECK(plant->configure(params, host_sim::PlantOptions{}).ok());
  host_sim::DirectDrives drives(*plant);
  SimulatedClock clock;
  auto stack = std::make_unique<ControllerStack>();
  CHECK(stack->start().status() == Status::kNotReady);  // nothing assembled
  CHECK(stack->tick() == Status::kNotReady);
  CHECK(!stack->assembled());
  // At 2 ms the default gains (tuned at 1 ms) are refused as unstable: gains for this period.
  ControllerConfig config;
  config.gains.kp_per_s = 200.0;
  config.gains.kd = 1.0;
  CHECK(stack->assemble(params, config, drives, clock).ok());
  CHECK(stack->assembled());
  LONGS_EQUAL(2000000, stack->period_ns());
  LONGS_EQUAL(2000000, stack->scheduler().config().period_ns);
  CHECK(stack->scheduler().task_count() > 0);
  CHECK(stack->assemble(params, config, drives, clock).status() == Status::kNotReady);  // once only
  CHECK(stack->start().status() == Status::kNotReady);                                  // no motion loaded
}

TEST(ControllerStack, ABadConfigurationLeavesNothingAssembled) {
  RobotParams params;
  auto plant = std::make_unique<host_sim::Plant>();
  host_sim::DirectDrives drives(*plant);
  SimulatedClock clock;
  ControllerConfig config;
  config.gains.kp_per_s = 5000.0;  // above the bound the controller enforces
  auto stack = std::make_unique<ControllerStack>();
  CHECK(stack->assemble(params, config, drives, clock).status() == Status::kInvalidArgument);
  CHECK(!stack->assembled());
}

TEST_GROUP(ConfigParse){};

TEST(ConfigParse, NumbersAreDecimalAndFinite) {
  DOUBLES_EQUAL(-1.5e-3, *config::parse_number("-1.5e-3", "x"), 0.0);
  for (const char* bad : {"", " 1", "1 ", "0x1", "inf", "nan", "1e999", "1,5", "--1"}) {
    const Result<double> r = config::parse_number(bad, "--opt");
    CHECK_TEXT(!r.ok(), bad);
    const std::string want = std::string("--opt: '") + bad + "' is not a finite number";
    STRCMP_EQUAL(want.c_str(), r.error().context.data());
  }
  CHECK(!config::parse_positive("0", "v").ok());
  CHECK(config::parse_nonnegative("0", "v").ok());
  CHECK(!config::parse_in_range("10.5", "r", 0.0, 10.0).ok());
}

TEST(ConfigParse, PointsHaveThreeCoordinates) {
  const Result<Vec3> p = config::parse_point("0.1,-0.2,0.75", "--at");
  CHECK(p.ok());
  CHECK(*p == Vec3(0.1, -0.2, 0.75));
  STRCMP_EQUAL("--at: expected X,Y,Z (three numbers in metres), got '1,2'",
               config::parse_point("1,2", "--at").error().context.data());
  STRCMP_EQUAL("--at z: 'w' is not a finite number", config::parse_point("1,2,w", "--at").error().context.data());
}

TEST(ConfigParse, AFileErrorKeepsItsReasonWhateverThePathsLength) {
  const std::string path = "/" + std::string(300, 'd') + "/robot.toml";
  const Error e = config::file_error(Status::kIoError, "robot file", path, ": cannot be opened");
  const std::string text = e.context.data();
  CHECK(text.size() < kErrorContextSize);
  CHECK(text.rfind("robot file '...", 0) == 0);
  CHECK(text.find("/robot.toml': cannot be opened") != std::string::npos);
  // A short path is left whole.
  STRCMP_EQUAL("robot file 'r.toml': cannot be opened",
               config::file_error(Status::kIoError, "robot file", "r.toml", ": cannot be opened").context.data());
}

TEST_GROUP(ConfigFiles){};

TEST(ConfigFiles, TheReferenceRobotFileIsTheBuiltInRobot) {
  const Result<RobotParams> r = config::load_robot(ROBOTENIS_DATA_DIR "/reference-robot.toml");
  CHECK_TEXT(r.ok(), r.error().context.data());
  const RobotParams ref;
  DOUBLES_EQUAL(ref.geometry.arm_length_m, r->geometry.arm_length_m, 1e-15);
  DOUBLES_EQUAL(ref.inertia.gravity_mps2, r->inertia.gravity_mps2, 1e-15);
  DOUBLES_EQUAL(ref.limits.joint_max_rad, r->limits.joint_max_rad, 1e-12);
  DOUBLES_EQUAL(ref.drive.velocity_gain_Nms_per_rad, r->drive.velocity_gain_Nms_per_rad, 1e-12);
  LONGS_EQUAL(ref.can.bitrate_bps, r->can.bitrate_bps);
  CHECK(config::load_robot("").ok());  // no file: the reference robot
  CHECK(config::load_robot("/nonexistent/robot.toml").status() == Status::kMalformed);
}

TEST(ConfigFiles, TheBuiltInMotionIsTheShippedFile) {
  const Result<std::vector<Vec3>> builtin = config::load_waypoints("");
  const Result<std::vector<Vec3>> file = config::load_motion_file(ROBOTENIS_DATA_DIR "/motion-tabletennis.csv");
  CHECK(builtin.ok() && file.ok());
  LONGS_EQUAL(21, builtin->size());
  CHECK(*builtin == *file);
}

TEST(ConfigFiles, MotionTextErrorsNameTheLine) {
  const Result<std::vector<Vec3>> r = config::parse_motion_text("# c\nx,y,z\n0,0,0.75\n0.1,0.1\n", "m.csv");
  CHECK(r.status() == Status::kMalformed);
  STRCMP_EQUAL("motion file 'm.csv' line 4: expected 3 values x,y,z, found 2", r.error().context.data());
  const Result<std::vector<Vec3>> ok = config::parse_motion_text("x, y, z\n0,0,0.75\n 0.1 ,0,0.7\n", "m.csv");
  CHECK(ok.ok());
  CHECK((*ok)[1] == Vec3(0.1, 0.0, 0.7));
}

TEST(ConfigFiles, ARejectedMotionNamesTheSegment) {
  static Motion motion;
  const DeltaKinematics kin{RobotParams{}};
  const std::vector<Vec3> w = {{0.0, 0.0, 0.75}, {0.1, 0.0, 0.7}, {0.0, 0.0, 0.95}};
  const Result<void> r = config::build_valid_motion(w, 4.0, 98.1, kin, motion);
  CHECK(r.status() == Status::kOutsideWorkspace);
  const std::string text = config::describe(r.error());
  CHECK_TEXT(text.rfind("motion rejected: outside workspace: segment 2: z above the workspace maximum", 0) == 0,
             text.c_str());
}
