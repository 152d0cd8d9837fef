// What no input may get past: each class of input the programs read, with the
// limit that now bounds it (config/, firmware/params/, validate_motion).
#include <sys/stat.h>
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <fstream>
#include <memory>
#include <string>
#include <vector>

#include "config/motion_file.hpp"
#include "config/motion_request.hpp"
#include "config/parse.hpp"
#include "config/robot_file.hpp"
#include "control/control_law.hpp"
#include "drivers/can/can_frame.hpp"
#include "drivers/canopen/codec.hpp"
#include "params/robot_params.hpp"
#include "trajectory/trajectory.hpp"

#include <CppUTest/TestHarness.h>

using namespace robotenis;

namespace {

// Made before main(), so that CppUTest's leak checker does not count it.
const std::string& kBuiltinMotionText = config::builtin_tabletennis_motion_text();

#define STATUS_EQUAL(expected, actual) LONGS_EQUAL(static_cast<int>(expected), static_cast<int>(actual))

bool contains(const std::string& s, const char* part) { return s.find(part) != std::string::npos; }

std::string message_of(const Error& e) { return config::describe(e); }

/// A robot file with `text` in a fresh temporary path; removed by the caller.
std::string write_temp(const std::string& name, const std::string& text) {
  const std::string path = "/tmp/robotenis-test-input-limits-" + std::to_string(getpid()) + "-" + name;
  std::ofstream(path, std::ios::binary) << text;
  return path;
}

Result<RobotParams> robot(const std::string& toml) { return config::parse_robot_text(toml, "r.toml"); }

}  // namespace

TEST_GROUP(MotionValidation){};

// A segment shorter than one tick used to be checked at its resting ends only.
TEST(MotionValidation, ASegmentShorterThanATickIsCheckedInside) {
  const DeltaKinematics kin{RobotParams{}};
  const std::vector<Vec3> w = {{0.0, 0.0, 0.75}, {0.1, 0.0, 0.75}};
  Motion m;
  CHECK(m.build(w.data(), 2, 1e6, 1e9).ok());
  // T = sqrt(7.513 x 0.1 / 1e9) = 27 us, far below the 1 ms period; its peak speed
  // 2.1875 D / T = 8000 m/s, some thousand times what the drives' 15 rad/s allow.
  CHECK(m.duration_s() < 1e-4);
  MotionCheckOptions ends_only;
  ends_only.min_samples_per_segment = 1;
  ends_only.check_torque = false;
  CHECK(validate_motion(m, kin, ends_only).ok());  // the ends, at rest, pass
  // Inside, the joint rate alone rejects it (and the torque check on its own too).
  MotionCheckOptions rate_only;
  rate_only.check_torque = false;
  const Error e = validate_motion(m, kin, rate_only);
  STATUS_EQUAL(Status::kJointLimit, e.code);
  CHECK_TEXT(contains(message_of(e), "joint velocity above the drive velocity limit"), message_of(e).c_str());
  MotionCheckOptions torque_only;
  torque_only.check_joint_velocity = false;
  CHECK_TEXT(contains(message_of(validate_motion(m, kin, torque_only)), "torque"), "torque");
  // The same through the programs' loader: the built-in motion under --vmax 1e6 --amax 1e9.
  config::MotionRequest request;
  request.vmax = "1e6";
  request.amax = "1e9";
  auto store = std::make_unique<config::MotionStore>();
  const Result<void> r = config::build_motion(request, RobotParams{}, *store);
  CHECK(!r.ok());
  CHECK_TEXT(contains(message_of(r.error()), "motion rejected"), message_of(r.error()).c_str());
}

TEST(MotionValidation, AnAccelerationTheDrivesCannotGiveIsRefused) {
  const DeltaKinematics kin{RobotParams{}};
  // 0.3 m at 1000 m/s^2 (100 g), speed unbounded: T = sqrt(7.513 x 0.3 / 1000) =
  // 47 ms, peak 13.9 m/s; the rate check or the torque check must stop it.
  const std::vector<Vec3> w = {{-0.15, 0.0, 0.75}, {0.15, 0.0, 0.75}};
  Motion m;
  CHECK(m.build(w.data(), 2, 1e3, 1e3).ok());
  const Error e = validate_motion(m, kin);
  STATUS_EQUAL(Status::kJointLimit, e.code);
  // At 10 g (the robot's rating) the same segment passes.
  CHECK(m.build(w.data(), 2, 4.0, 98.1).ok());
  CHECK(validate_motion(m, kin).ok());
  // The torque check alone: 40 g with the rate check off needs more than the drives may give.
  CHECK(m.build(w.data(), 2, 1e3, 400.0).ok());
  MotionCheckOptions no_rate;
  no_rate.check_joint_velocity = false;
  const Error t = validate_motion(m, kin, no_rate);
  STATUS_EQUAL(Status::kDriveLimit, t.code);
  CHECK_TEXT(contains(message_of(t), "torque"), message_of(t).c_str());
  DOUBLES_EQUAL(0.9 * 150.0, t.limit, 1e-9);  // the default margin of the drives' torque
  CHECK(std::fabs(t.value) > t.limit);
}

TEST(MotionValidation, AMotionLastsAtMostTenMinutes) {
  // 0.2 m segments at 1 mm/s: 2.1875 x 0.2 / 0.001 = 437.5 s each.
  std::vector<Vec3> w;
  for (int i = 0; i < 200; ++i) w.emplace_back(i % 2 == 0 ? -0.1 : 0.1, 0.0, 0.75);
  Motion m;
  CHECK(m.build(w.data(), 2, 0.001, 1.0).ok());  // one segment: 437.5 s
  DOUBLES_EQUAL(437.5, m.duration_s(), 1e-9);
  const Error e = m.build(w.data(), static_cast<int>(w.size()), 0.001, 1.0);
  STATUS_EQUAL(Status::kCapacityExceeded, e.code);
  LONGS_EQUAL(2, e.index);  // 875 s after the second segment
  DOUBLES_EQUAL(kMaxMotionDuration_s, e.limit, 0.0);
  LONGS_EQUAL(0, m.segment_count());
}

TEST_GROUP(InputFiles){};

TEST(InputFiles, SpecialFilesAreRefusedBeforeTheyAreRead) {
  const Result<std::vector<Vec3>> zero = config::load_motion_file("/dev/zero");
  CHECK(!zero.ok());
  CHECK_TEXT(contains(message_of(zero.error()), "not a regular file"), message_of(zero.error()).c_str());
  CHECK(!config::load_motion_file("/dev/urandom").ok());
  const Result<std::vector<Vec3>> dir = config::load_motion_file("/tmp");
  CHECK_TEXT(contains(message_of(dir.error()), "is a directory"), message_of(dir.error()).c_str());
  const Result<RobotParams> rdir = config::load_robot_file("/tmp");
  CHECK_TEXT(contains(message_of(rdir.error()), "robot file '/tmp': is a directory"), message_of(rdir.error()).c_str());
  CHECK(!config::load_robot_file("/dev/zero").ok());
  // A FIFO with no writer: opening it would block for ever.
  const std::string fifo = "/tmp/robotenis-test-fifo-" + std::to_string(getpid());
  CHECK_EQUAL(0, mkfifo(fifo.c_str(), 0600));
  const Result<std::vector<Vec3>> f = config::load_motion_file(fifo);
  const Result<RobotParams> rf = config::load_robot_file(fifo);
  (void)std::remove(fifo.c_str());
  CHECK_TEXT(contains(message_of(f.error()), "not a regular file"), message_of(f.error()).c_str());
  CHECK_TEXT(contains(message_of(rf.error()), "not a regular file"), message_of(rf.error()).c_str());
}

TEST(InputFiles, SizeAndWaypointCountAreCapped) {
  const std::string big = write_temp("big.csv", "x,y,z\n" + std::string(config::kMaxMotionFileBytes, '#'));
  const Result<std::vector<Vec3>> r = config::load_motion_file(big);
  (void)std::remove(big.c_str());
  CHECK_TEXT(contains(message_of(r.error()), "larger than the limit of 1048576 bytes"), message_of(r.error()).c_str());
  const std::string bigtoml = write_temp("big.toml", std::string(config::kMaxRobotFileBytes + 1, '#'));
  const Result<RobotParams> rr = config::load_robot_file(bigtoml);
  (void)std::remove(bigtoml.c_str());
  CHECK_TEXT(contains(message_of(rr.error()), "larger than the limit of 65536 bytes"), message_of(rr.error()).c_str());
  std::string text = "x,y,z\n";
  for (int i = 0; i <= Motion::kMaxWaypoints; ++i) text += i % 2 == 0 ? "-0.1,0,0.75\n" : "0.1,0,0.75\n";
  const Result<std::vector<Vec3>> many = config::parse_motion_text(text, "m.csv");
  STATUS_EQUAL(Status::kCapacityExceeded, many.status());
  CHECK_TEXT(contains(message_of(many.error()), "line 258: more than 256 waypoints"), message_of(many.error()).c_str());
  // The reference files still load.
  CHECK(config::load_motion_file(ROBOTENIS_DATA_DIR "/motion-tabletennis.csv").ok());
  CHECK(config::load_robot_file(ROBOTENIS_DATA_DIR "/reference-robot.toml").ok());
}

TEST_GROUP(RobotParameters){};

TEST(RobotParameters, TheControlPeriodIsBoundedAndCarriedBy0x60C2) {
  for (const char* bad : {"1e-7", "0.00005", "0.5", "0.02", "0.0012345"}) {
    const Result<RobotParams> r = robot(std::string("[control]\nperiod_s = ") + bad + "\n");
    CHECK_TEXT(!r.ok() && contains(message_of(r.error()), "control.period_s"), bad);
  }
  for (const char* good : {"0.0001", "0.0005", "0.001", "0.002", "0.01"}) {
    // The bus must still carry the cycle: a short period needs no more than 1 Mbit/s
    // when it is long enough; 0.1 and 0.5 ms are not (see the bus capacity test).
    const Result<RobotParams> r = robot(std::string("[control]\nperiod_s = ") + good + "\n");
    const bool bus_ok = std::stod(good) >= 0.00094;
    CHECK_TEXT(r.ok() == bus_ok, good);
    if (!bus_ok) CHECK_TEXT(contains(message_of(r.error()), "can.bitrate_bps"), good);
  }
}

TEST(RobotParameters, EncoderCountsMustFitThe32BitObjects) {
  // 1e9 counts/rev x 10 / 2 pi x 15 rad/s = 2.4e10 counts/s > 2^31 - 1.
  const Result<RobotParams> v = robot("[drive]\nencoder_counts_per_motor_rev = 1e9\n");
  CHECK_TEXT(contains(message_of(v.error()), "drive.encoder_counts_per_motor_rev") &&
                 contains(message_of(v.error()), "0x60FF"),
             message_of(v.error()).c_str());
  // The largest that fits: (2^31 - 1) x 2 pi / (10 x 15) = 89 953 611 counts/rev.
  const double max_counts = 2147483647.0 * 2.0 * kPi / 150.0;
  CHECK(robot("[drive]\nencoder_counts_per_motor_rev = " + std::to_string(std::floor(max_counts)) + "\n").ok());
  CHECK(!robot("[drive]\nencoder_counts_per_motor_rev = " + std::to_string(std::ceil(max_counts) + 1.0) + "\n").ok());
  // Slow enough for 0x60FF, but 88 degrees is 1.536 rad x 1.5e9 counts/rad > 2^31 - 1.
  const Result<RobotParams> p = robot("[drive]\nvelocity_limit_rad_s = 0.1\nencoder_counts_per_motor_rev = " +
                                      std::to_string(1.5e9 * 2.0 * kPi / 10.0) + "\n");
  CHECK_TEXT(contains(message_of(p.error()), "0x6064"), message_of(p.error()).c_str());
}

TEST(RobotParameters, TheBitrateMustCarryTheCyclicFrames) {
  // Worst-case stuffing of an n-bit region: floor((n - 1) / 4) stuff bits; 13 fixed
  // tail bits. Regions (ISO 11898-1 base frame: SOF, 11 id, RTR, IDE, r0, 4 DLC,
  // 8 per data byte, 15 CRC): 34 + 8 x bytes. PDOs 6 bytes: 82 -> 82 + 20 + 13 = 115;
  // SYNC 0 bytes: 34 -> 34 + 8 + 13 = 55; heartbeat 1 byte: 42 -> 42 + 10 + 13 = 65.
  const std::uint64_t expect = 6 * 115 + 55 + 3 * 65;  // 940 bits
  LONGS_EQUAL(expect, config::busiest_cycle_bits(RobotParams{}));
  // No real frame of the cycle exceeds its worst case.
  can::Frame f = canopen::encode_rpdo1(1, canopen::Rpdo1{0x000F, -31000});
  CHECK(can::frame_bits_on_wire(f) <= can::frame_bits_on_wire_worst_case(f));
  // 940 bits in 1 ms: 94 % of 1 Mbit/s; 188 % of 500 kbit/s.
  CHECK(robot("[can]\nbitrate_bps = 1000000\n").ok());
  const Result<RobotParams> slow = robot("[can]\nbitrate_bps = 500000\n");
  CHECK_TEXT(contains(message_of(slow.error()), "can.bitrate_bps: 500000 too low") &&
                 contains(message_of(slow.error()), "(188 %)") && contains(message_of(slow.error()), "940000"),
             message_of(slow.error()).c_str());
  // At 2 ms the same 500 kbit/s carries it (94 %).
  CHECK(robot("[can]\nbitrate_bps = 500000\n[control]\nperiod_s = 0.002\n").ok());
}

TEST(RobotParameters, NodeIdsAreCanOpenNodeIds) {
  for (const char* bad :
       {"[0, 1, 2]", "[1, 2, 128]", "[1, 1, 2]", "[1.5, 2, 3]", "[-1, 2, 3]", "[1, 2]", "[1, 2, 300]"}) {
    const Result<RobotParams> r = robot(std::string("[can]\nnode_ids = ") + bad + "\n");
    CHECK_TEXT(!r.ok() && contains(message_of(r.error()), "can.node_ids"), bad);
  }
  CHECK(robot("[can]\nnode_ids = [127, 5, 64]\n").ok());
}

TEST_GROUP(TomlGuard){};

// The inputs fuzzing found that reach an assertion or TOML_UNREACHABLE inside
// toml++ 3.3.0 (tests/fuzz/robot_toml/crash-*), each a class: refused, with the
// line and the reason, before toml++ sees them.
TEST(TomlGuard, TheClassesThatReachTomlAssertionsAreRefused) {
  struct Case {
    const char* text;
    const char* reason;
  };
  const Case cases[] = {
      {"[geometry]\nbase_radius_m = 0.2 # \xc3\xa9\n", "line 2: a character that is not printable ASCII"},
      {"[=drive]\n", "line 1: a table header must start with a key"},
      {"[drive]\n[.x]\n", "line 2: a table header must start with a key"},
      {"[\n", "line 1: a table header must start with a key"},
      {"[[ =a]]\n", "line 1: a table header must start with a key"},
      {"- =[}", "line 1: '{' or '}' outside a comment or a string"},
      {"a = [1,\n }\n", "line 2: '{' or '}'"},
      {"a = {b = [}}", "line 1: '{' or '}'"},
      {"x = 1\x01\n", "not printable ASCII"},
      {"[drive]\ngear_ratio = 1979-05-27 7 \n", "line 2: a word that reads as a date"},
      {"[drivm]\ne = 26%---9-'' 2#26", "line 2: a quote inside a bare key or value"},
      {"[drive]\ngear_ratio = 8\"[------- 4 8\"[-", "line 2: a quote inside a bare key or value"},
      {"[drive]\ngear_ratio = 1'", "line 2: a quote inside a bare key or value"},
      {"#\neadbame =6668-b6--= 0\n", "line 2: a word that reads as a date"},
      {"[drive]\ngear_ratio =19_79-05-27 7,\n", "line 2: a word that reads as a date"},
      // A multi-line string may end in up to two quotes of its own: the guard
      // reads this as toml++ does, and would refuse the date even if it did not.
      {"a = [\"\"\"x\"\"\"\", 1979-05-27 7 ]\n", "line 1: a word that reads as a date"},
      {"a = [\'\'\'x\'\'\'\', 1979-05-27 7 ]\n", "line 1: a word that reads as a date"},
      // In a comment too, where toml++ would not look: the guard does not rely on
      // knowing where its strings and comments end.
      {"# flown 2026-12-17 3 times\n", "line 1: a word that reads as a date"},
  };
  for (const Case& c : cases) {
    const Result<RobotParams> r = robot(c.text);
    CHECK_TEXT(!r.ok(), c.text);
    STATUS_EQUAL(Status::kMalformed, r.status());
    CHECK_TEXT(contains(message_of(r.error()), c.reason), message_of(r.error()).c_str());
    CHECK_TEXT(contains(message_of(r.error()), "robot file 'r.toml'"), message_of(r.error()).c_str());
  }
  // What robot files use stays: comments with braces and brackets, quoted keys,
  // strings (refused later by the schema, with its own message).
  CHECK(robot("# {a} [=b]\n[geometry] # c }\nbase_radius_m = 0.2\n[\"drive\"]\n").ok());
  CHECK(robot("[can]\nnode_ids = [ 1, 2,  3 ]  # 4 5\nbitrate_bps =  1000000\n").ok());
  CHECK(robot("[drive]\n\"gear_ratio\" = 10\n[geometry]\nbase_radius_m=0.2\n").ok());
  CHECK(robot("# flown 2026-12-17, 3 times; 2026-12-18 34 times\n[can]\nnode_ids = [1, 2, 3]\n").ok());
  const Result<RobotParams> s = robot("[drive]\ngear_ratio = \"{ten}\"\n");
  CHECK_TEXT(contains(message_of(s.error()), "drive.gear_ratio: expected a finite number"),
             message_of(s.error()).c_str());
}

TEST(RobotParameters, TheControlGainsAreOptionalAndNeverNegative) {
  const Result<RobotParams> none = robot("[control]\nperiod_s = 0.001\n");
  CHECK(none.ok());
  DOUBLES_EQUAL(kDefaultKp_per_s, none->control_kp_per_s, 0.0);  // ControlGains' defaults
  DOUBLES_EQUAL(kDefaultKd, none->control_kd, 0.0);
  const Result<RobotParams> tuned = robot("[control]\nkp_per_s = 300\nkd = 1\n");
  CHECK(tuned.ok());
  DOUBLES_EQUAL(300.0, tuned->control_kp_per_s, 0.0);
  DOUBLES_EQUAL(1.0, tuned->control_kd, 0.0);
  for (const char* bad : {"kd = -1", "kp_per_s = -400", "kd = nan", "kd = 'one'", "kp_per_s = inf"}) {
    const Result<RobotParams> r = robot(std::string("[control]\n") + bad + "\n");
    const std::string key = std::string("control.") + std::string(bad).substr(0, std::string(bad).find(' '));
    CHECK_TEXT(!r.ok() && contains(message_of(r.error()), key.c_str()), r.ok() ? bad : message_of(r.error()).c_str());
  }
}

TEST(RobotParameters, TheDrivesLoopAndTheGearAreOptionalAndNeverNegative) {
  const Result<RobotParams> none = robot("[drive]\nvelocity_gain_Nms_per_rad = 30\n");
  CHECK(none.ok());
  DOUBLES_EQUAL(0.0, none->drive.velocity_integral_gain_Nm_per_rad, 0.0);
  DOUBLES_EQUAL(0.0, none->drive.gear_stiffness_Nm_per_rad, 0.0);
  const Result<RobotParams> both =
      robot("[drive]\nvelocity_integral_gain_Nm_per_rad = 600\ngear_stiffness_Nm_per_rad = 1e5\n");
  CHECK(both.ok());
  DOUBLES_EQUAL(600.0, both->drive.velocity_integral_gain_Nm_per_rad, 0.0);
  DOUBLES_EQUAL(1e5, both->drive.gear_stiffness_Nm_per_rad, 0.0);
  for (const char* bad : {"velocity_integral_gain_Nm_per_rad = -1", "gear_stiffness_Nm_per_rad = -5",
                          "gear_stiffness_Nm_per_rad = nan", "velocity_integral_gain_Nm_per_rad = 'x'"}) {
    const Result<RobotParams> r = robot(std::string("[drive]\n") + bad + "\n");
    const std::string key = std::string("drive.") + std::string(bad).substr(0, std::string(bad).find(' '));
    CHECK_TEXT(!r.ok() && contains(message_of(r.error()), key.c_str()), bad);
  }
  // The rotor's share and the gear's damping: with a stiffness only, never negative, the rotor below I_t.
  const Result<RobotParams> axis =
      robot("[drive]\ngear_stiffness_Nm_per_rad = 1e5\nrotor_inertia_kgm2 = 0.02\ngear_damping_Nms_per_rad = 3.65\n");
  CHECK(axis.ok());
  DOUBLES_EQUAL(0.02, axis->drive.rotor_inertia_kgm2, 0.0);
  DOUBLES_EQUAL(3.65, axis->drive.gear_damping_Nms_per_rad, 0.0);
  struct Bad {
    const char* text;
    const char* message;
  };
  for (const Bad& b :
       {Bad{"rotor_inertia_kgm2 = 0.02", "need drive.gear_stiffness_Nm_per_rad"},
        Bad{"gear_damping_Nms_per_rad = 1", "need drive.gear_stiffness_Nm_per_rad"},
        Bad{"gear_stiffness_Nm_per_rad = 1e5\nrotor_inertia_kgm2 = -1", "drive.rotor_inertia_kgm2 must be >= 0"},
        Bad{"gear_stiffness_Nm_per_rad = 1e5\nrotor_inertia_kgm2 = 0.06", "below inertia.arm_motor_inertia_kgm2"},
        Bad{"gear_stiffness_Nm_per_rad = 1e5\ngear_damping_Nms_per_rad = nan", "drive.gear_damping_Nms_per_rad"}}) {
    const Result<RobotParams> r = robot(std::string("[drive]\n") + b.text + "\n");
    CHECK_TEXT(!r.ok() && contains(message_of(r.error()), b.message), r.ok() ? b.text : message_of(r.error()).c_str());
  }
  // A model robot must have the robot's drives. Its K_I and its gears' stiffness may differ
  // (identify --drive-integral --gear-stiffness finds them), as its masses may; another K_V, or
  // another rotor on the gear, is another robot.
  RobotParams model;
  model.drive.velocity_integral_gain_Nm_per_rad = 604.6;
  model.drive.gear_stiffness_Nm_per_rad = 4.9e4;
  CHECK(config::check_model_robot(RobotParams{}, model, "--model-robot").ok());
  model.drive.rotor_inertia_kgm2 = 0.02;
  const Result<void> m = config::check_model_robot(RobotParams{}, model, "--model-robot");
  CHECK_TEXT(!m.ok() && contains(message_of(m.error()), "drive.rotor_inertia_kgm2"),
             m.ok() ? "" : message_of(m.error()).c_str());
  model.drive.rotor_inertia_kgm2 = 0.0;
  model.drive.velocity_gain_Nms_per_rad = 31.0;
  const Result<void> v = config::check_model_robot(RobotParams{}, model, "--model-robot");
  CHECK_TEXT(!v.ok() && contains(message_of(v.error()), "drive.velocity_gain_Nms_per_rad is 31, the robot's is 30"),
             v.ok() ? "" : message_of(v.error()).c_str());
}
