// The robotenis command line, run as a user runs it: output format, and one
// clear stderr line, a non-zero exit and an empty stdout for every bad input.
#include <sys/wait.h>
#include <unistd.h>
#include <array>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "kinematics/kinematics.hpp"
#include "trajectory/trajectory.hpp"

#include <CppUTest/TestHarness.h>

namespace {

struct Run {
  int status = -1;
  std::string out;
  std::string err;
};

std::string slurp(const std::string& path) {
  std::ifstream f(path);
  std::ostringstream s;
  s << f.rdbuf();
  return s.str();
}

// Made before main(), so CppUTest's leak checker does not count it against a test.
const std::string kTempDir = [] {
  char tmpl[] = "/tmp/robotenis-cli-XXXXXX";
  const char* d = mkdtemp(tmpl);
  return std::string(d != nullptr ? d : "/tmp");
}();

const std::string& temp_dir() { return kTempDir; }

std::string write_file(const std::string& name, const std::string& text) {
  const std::string path = temp_dir() + "/" + name;
  std::ofstream(path) << text;
  return path;
}

Run robotenis_cli(const std::string& args) {
  const std::string out = temp_dir() + "/stdout";
  const std::string err = temp_dir() + "/stderr";
  const std::string cmd = std::string(ROBOTENIS_CLI_PATH) + " " + args + " >" + out + " 2>" + err;
  Run r;
  const int raw = std::system(cmd.c_str());
  r.status = WIFEXITED(raw) ? WEXITSTATUS(raw) : -1;
  r.out = slurp(out);
  r.err = slurp(err);
  return r;
}

int count_lines(const std::string& s) {
  int n = 0;
  for (char c : s) n += c == '\n';
  return n;
}

/// Bad input: exit 2, nothing on stdout, one stderr line containing `needle`.
void check_rejected(const std::string& args, const std::string& needle) {
  const Run r = robotenis_cli(args);
  const std::string ctx = "robotenis " + args + "\nstderr: " + r.err;
  LONGS_EQUAL_TEXT(2, r.status, ctx.c_str());
  CHECK_TEXT(r.out.empty(), ctx.c_str());
  CHECK_EQUAL_TEXT(1, count_lines(r.err), ctx.c_str());
  CHECK_TEXT(r.err.find(needle) != std::string::npos, ("expected '" + needle + "' in: " + ctx).c_str());
}

std::vector<double> numbers(const std::string& line) {
  std::vector<double> v;
  std::istringstream in(line);
  double x = 0;
  while (in >> x) v.push_back(x);
  return v;
}

}  // namespace

TEST_GROUP(CliKinematics){};

TEST(CliKinematics, IkPrintsThreeAnglesThatFkMapsBack) {
  const Run ik = robotenis_cli("ik 0.1 -0.05 0.8");
  LONGS_EQUAL(0, ik.status);
  const std::vector<double> a = numbers(ik.out);
  LONGS_EQUAL(3, a.size());
  char args[200];
  (void)std::snprintf(args, sizeof args, "fk %.15g %.15g %.15g", a[0], a[1], a[2]);  // 3 angles fit
  const Run fk = robotenis_cli(args);
  LONGS_EQUAL(0, fk.status);
  const std::vector<double> p = numbers(fk.out);
  LONGS_EQUAL(3, p.size());
  DOUBLES_EQUAL(0.1, p[0], 1e-9);
  DOUBLES_EQUAL(-0.05, p[1], 1e-9);
  DOUBLES_EQUAL(0.8, p[2], 1e-9);
}

TEST(CliKinematics, SymmetricPointGivesEqualAngles) {
  const std::vector<double> a = numbers(robotenis_cli("ik 0 0 0.75").out);
  LONGS_EQUAL(3, a.size());
  DOUBLES_EQUAL(a[0], a[1], 1e-12);
  DOUBLES_EQUAL(a[0], a[2], 1e-12);
  CHECK(a[0] > 0.0 && a[0] < 1.0);  // elbow below the base, arm short of vertical
}

TEST(CliKinematics, BadNumbersAndPoints) {
  check_rejected("ik 0 0", "point: At least 3 required but received 2");
  check_rejected("ik 0 0 abc", "Z: 'abc' is not a finite number");
  check_rejected("ik 0 nan 0.75", "Y: 'nan'");
  check_rejected("ik 0x1 0 0.75", "X: '0x1' is not a finite number");
  check_rejected("ik 0 0 1.5", "z above the workspace maximum");
  check_rejected("ik 0.31 0 0.75", "x above the workspace maximum");
  check_rejected("fk 0.1 0.1 2.0", "arm 3: alpha above the joint maximum");
  check_rejected("fk -0.9 0.1 0.1", "arm 1: alpha below the joint minimum");
  check_rejected("ik --frobnicate 0 0 0.75", "frobnicate");
  check_rejected("warp 1 2 3", "unknown subcommand 'warp'");
}

TEST(CliKinematics, UnreachablePointNamesTheArm) {
  // A robot with short forearms and a generous workspace: (0.3, 0, 0.9) is out of reach of arms 2 and 3.
  const std::string robot =
      write_file("short.toml", "[geometry]\nforearm_length_m = 0.5\n[limits]\nworkspace_z_m = [0.1, 1.5]\n");
  check_rejected("ik 0 0 1.2 --robot " + robot, "unreachable: arm 1: forearm cannot reach the point");
}

TEST_GROUP(CliRobotFile){};

TEST(CliRobotFile, ReferenceRobotFileGivesTheBuiltInAnswer) {
  const Run builtin = robotenis_cli("ik 0.05 0.02 0.7");
  const Run from_file =
      robotenis_cli(std::string("ik 0.05 0.02 0.7 --robot ") + ROBOTENIS_DATA_DIR "/reference-robot.toml");
  LONGS_EQUAL(0, from_file.status);
  STRCMP_EQUAL(builtin.out.c_str(), from_file.out.c_str());
}

TEST(CliRobotFile, ParametersFromTheFileAreUsed) {
  const std::string robot = write_file("long.toml", "[geometry]\narm_length_m = 0.45\n");
  const Run a = robotenis_cli("ik 0 0 0.75");
  const Run b = robotenis_cli("ik 0 0 0.75 --robot " + robot);
  LONGS_EQUAL(0, b.status);
  CHECK(a.out != b.out);
}

TEST(CliRobotFile, BadRobotFiles) {
  check_rejected("ik 0 0 0.75 --robot /nonexistent/robot.toml", "robot file '/nonexistent/robot.toml'");
  check_rejected("ik 0 0 0.75 --robot " + write_file("syntax.toml", "[geometry\nbase_radius_m = 0.2\n"), "line 1");
  check_rejected("ik 0 0 0.75 --robot " + write_file("unknown.toml", "[geometry]\nbase_radius = 0.2\n"),
                 "unknown key geometry.base_radius");
  check_rejected("ik 0 0 0.75 --robot " + write_file("type.toml", "[drive]\ngear_ratio = \"ten\"\n"),
                 "drive.gear_ratio: expected a finite number");
  check_rejected("ik 0 0 0.75 --robot " + write_file("neg.toml", "[inertia]\nplatform_mass_kg = -1.0\n"),
                 "inertia.platform_mass_kg must be > 0");
  check_rejected("ik 0 0 0.75 --robot " + write_file("ids.toml", "[can]\nnode_ids = [1, 2]\n"),
                 "can.node_ids: expected an array of 3 numbers");
  check_rejected("ik 0 0 0.75 --robot " + write_file("section.toml", "[gemoetry]\n"), "unknown section [gemoetry]");
  // The node ids' range has one owner, validate(): a byte that is no node id is not wrapped into one.
  check_rejected("ik 0 0 0.75 --robot " + write_file("id300.toml", "[can]\nnode_ids = [1, 2, 300]\n"),
                 "can.node_ids: each id must be a whole number");
  check_rejected("ik 0 0 0.75 --robot " + write_file("id200.toml", "[can]\nnode_ids = [1, 2, 200]\n"),
                 "can.node_ids must be in 1..127 (value 200");
}

TEST_GROUP(CliDynamics){};

TEST(CliDynamics, SeedMotionRowsEveryMillisecondEndingExactlyAtTheEnd) {
  const Run r = robotenis_cli("dynamics --from 0,0,0.75 --to -0.2,0.2,0.75 --vmax 2 --amax 39.24");
  LONGS_EQUAL(0, r.status);
  std::istringstream in(r.out);
  std::string line;
  std::getline(in, line);
  STRCMP_EQUAL("t,x,y,z,alpha1,alpha2,alpha3,tau1,tau2,tau3", line.c_str());
  std::vector<std::array<double, 10>> rows;
  while (std::getline(in, line)) {
    std::array<double, 10> row{};
    LONGS_EQUAL(10, std::sscanf(line.c_str(), "%lf,%lf,%lf,%lf,%lf,%lf,%lf,%lf,%lf,%lf", &row[0], &row[1], &row[2],
                                &row[3], &row[4], &row[5], &row[6], &row[7], &row[8], &row[9]));
    rows.push_back(row);
  }
  // The duration from SPEC section 6, computed here from the limits.
  const double d = std::sqrt(0.08);
  const double t_end = std::max(2.1875 * d / 2.0, std::sqrt(robotenis::peak_acceleration_factor() * d / 39.24));
  const auto whole_ms = static_cast<std::size_t>(std::floor(t_end / 0.001));
  LONGS_EQUAL(whole_ms + 2, rows.size());  // t = 0 .. whole_ms ms, then t_end
  for (std::size_t k = 0; k <= whole_ms; ++k) DOUBLES_EQUAL(0.001 * static_cast<double>(k), rows[k][0], 1e-9);
  DOUBLES_EQUAL(t_end, rows.back()[0], 1e-6);
  DOUBLES_EQUAL(-0.2, rows.back()[1], 1e-9);
  DOUBLES_EQUAL(0.2, rows.back()[2], 1e-9);
  DOUBLES_EQUAL(0.0, rows.front()[1], 1e-12);
  // At rest at both ends, the three arms of a symmetric start hold the same torque.
  DOUBLES_EQUAL(rows.front()[7], rows.front()[8], 1e-9);
  DOUBLES_EQUAL(rows.front()[7], rows.front()[9], 1e-9);
}

TEST(CliDynamics, ModelsDiffer) {
  const std::string args = "dynamics --from 0,0,0.75 --to -0.2,0.2,0.75 --vmax 2 --amax 39.24 --model ";
  const Run full = robotenis_cli(args + "full");
  const Run lumped = robotenis_cli(args + "lumped");
  const Run massless = robotenis_cli(args + "massless");
  LONGS_EQUAL(0, full.status);
  LONGS_EQUAL(0, lumped.status);
  LONGS_EQUAL(0, massless.status);
  CHECK(full.out != lumped.out);
  CHECK(full.out != massless.out);
  CHECK(lumped.out != massless.out);
}

TEST(CliDynamics, MotionFileMatchesFromTo) {
  const std::string file = write_file("two.csv", "# two points\nx,y,z\n0,0,0.75\n-0.2,0.2,0.75\n");
  const Run a = robotenis_cli("dynamics --motion " + file + " --vmax 2 --amax 39.24");
  const Run b = robotenis_cli("dynamics --from 0,0,0.75 --to -0.2,0.2,0.75 --vmax 2 --amax 39.24");
  LONGS_EQUAL(0, a.status);
  STRCMP_EQUAL(b.out.c_str(), a.out.c_str());
}

TEST(CliDynamics, BadInputs) {
  const std::string seed = "--from 0,0,0.75 --to -0.2,0.2,0.75";
  check_rejected("dynamics " + seed + " --vmax 2", "--amax is required");
  check_rejected("dynamics " + seed + " --vmax 0 --amax 39.24", "--vmax: must be greater than 0");
  check_rejected("dynamics " + seed + " --vmax 2 --amax -3", "--amax: must be greater than 0");
  check_rejected("dynamics " + seed + " --vmax two --amax 3", "--vmax: 'two' is not a finite number");
  check_rejected("dynamics --from 0,0 --to -0.2,0.2,0.75 --vmax 2 --amax 39.24", "--from: expected X,Y,Z");
  check_rejected("dynamics --from 0,0,0.75 --to -0.2,0.2,0.95 --vmax 2 --amax 39.24",
                 "segment 1: z above the workspace maximum");
  check_rejected("dynamics " + seed + " --vmax 2 --amax 39.24 --model rigid", "--model: 'rigid'");
  check_rejected("dynamics --vmax 2 --amax 39.24", "a motion needs --motion FILE");
  check_rejected("dynamics --motion /nonexistent.csv --vmax 2 --amax 39.24", "cannot be opened");
  check_rejected("dynamics --motion " + write_file("hdr.csv", "a,b,c\n0,0,0.75\n") + " --vmax 2 --amax 39.24",
                 "expected the header 'x,y,z'");
  check_rejected(
      "dynamics --motion " + write_file("num.csv", "x,y,z\n0,0,0.75\n0.1,zero,0.7\n") + " --vmax 2 --amax 39.24",
      "line 3: 'zero' is not a number (y)");
  check_rejected(
      "dynamics --motion " + write_file("comma.csv", "x,y,z\n0,0,0.75\n0.1,0.1,0.75,\n") + " --vmax 2 --amax 39.24",
      "line 3: expected 3 values x,y,z, found a trailing comma");
  check_rejected("dynamics --motion " + write_file("one.csv", "x,y,z\n0,0,0.75\n") + " --vmax 2 --amax 39.24",
                 "at least 2 waypoints");
  check_rejected("dynamics --motion " + write_file("dup.csv", "x,y,z\n0,0,0.75\n0.1,0,0.75\n0.1,0,0.75\n") +
                     " --vmax 2 --amax 39.24",
                 "segment 2: segment has zero length");
  check_rejected("dynamics " + seed + " --motion x.csv --vmax 2 --amax 39.24", "not both");
  check_rejected("dynamics " + seed + " --vmax 1e-300 --amax 39.24", "segment 1: limits too low");
  check_rejected("dynamics " + seed + " --vmax 2 --amax 1e-12", "segment 1: limits too low");
}

TEST(CliDynamics, ModelsTableListsTheThreeModels) {
  const Run r = robotenis_cli("models");
  LONGS_EQUAL(0, r.status);
  CHECK(r.out.find("full") != std::string::npos);
  CHECK(r.out.find("lumped") != std::string::npos);
  CHECK(r.out.find("massless") != std::string::npos);
  CHECK(r.out.find("0.3094 s") != std::string::npos);
}

TEST_GROUP(CliSim){};

TEST(CliSim, DefaultRunCompletesAndWritesTheJsonKeys) {
  const std::string json = temp_dir() + "/summary.json";
  const Run r = robotenis_cli("sim --json " + json);
  LONGS_EQUAL(0, r.status);
  CHECK(r.out.find("motion completed") != std::string::npos);
  // The count itself depends on the machine's load (execution is timed on the real clock): only its presence is
  // checked.
  CHECK(r.out.find("deadline overruns: ") != std::string::npos);
  const nlohmann::json j = nlohmann::json::parse(slurp(json));
  for (const char* key : {"max_position_error_mm", "rms_position_error_mm", "peak_speed_mps", "peak_accel_g",
                          "peak_torque_Nm", "saturated_ticks", "overruns", "realtime_factor"}) {
    CHECK_TEXT(j.contains(key), key);
  }
  CHECK(j.at("completed").get<bool>());
  CHECK(j.at("max_position_error_mm").get<double>() < 0.005);
  LONGS_EQUAL(3, j.at("peak_torque_Nm").size());
  LONGS_EQUAL(20, j.at("segments").size());
}

TEST(CliSim, TwoRunsWriteByteIdenticalLogs) {
  const std::string a = temp_dir() + "/a.csv";
  const std::string b = temp_dir() + "/b.csv";
  const std::string opts = " --encoder-noise 2 --friction-viscous 0.2 --plant-mass-scale 1.1";
  LONGS_EQUAL(0, robotenis_cli("sim --log " + a + opts).status);
  LONGS_EQUAL(0, robotenis_cli("sim --log " + b + opts).status);
  const std::string la = slurp(a);
  CHECK(count_lines(la) > 4500);
  CHECK(la == slurp(b));
}

TEST(CliSim, TheRealisticPlantSaysWhatItAdds) {
  const Run r = robotenis_cli("sim --plant realistic --gear-backlash 1");
  LONGS_EQUAL(0, r.status);
  CHECK_TEXT(r.out.find("plant: payload 0.1 kg, PI drives (K_I 600 N m/rad), current lag 250 us, gear 100000 N m/rad, "
                        "play 1 arcmin, Coulomb 1 N m") != std::string::npos,
             r.out.c_str());
  CHECK(robotenis_cli("sim").out.find("plant:") == std::string::npos);
}

// The robot file that states the preset's drives and gears, and K_d 1 in its [control]: the
// default controller, told nothing on the command line, flies the paper's motion on that plant.
TEST(CliSim, ARobotFileThatStatesTheDrivesTunesTheController) {
  const std::string robot = std::string(ROBOTENIS_DATA_DIR) + "/robot-realistic.toml";
  const std::string paper = std::string(ROBOTENIS_DATA_DIR) + "/motion-paper.csv";
  const std::string json = temp_dir() + "/realistic.json";
  const Run r =
      robotenis_cli("sim --plant realistic --robot " + robot + " --motion " + paper + " --pass-through --json " + json);
  LONGS_EQUAL_TEXT(0, r.status, r.err.c_str());
  CHECK_TEXT(r.out.find("control ffpd-vel (Kp 400 /s, Kd 1), model full, motion completed") != std::string::npos,
             r.out.c_str());
  const nlohmann::json j = nlohmann::json::parse(slurp(json));
  DOUBLES_EQUAL(1.0, j.at("kd").get<double>(), 0.0);
  const double max_mm = j.at("max_position_error_mm").get<double>();
  CHECK_TEXT(max_mm < 1.0, r.out.c_str());  // measured 0.862 mm (the reference robot file: 6.33 mm)
  CHECK_TEXT(max_mm > 0.5, r.out.c_str());
  // --kd overrides the file, and the file's gear still bounds it.
  const Run over = robotenis_cli("sim --plant realistic --robot " + robot + " --kd 2");
  LONGS_EQUAL_TEXT(2, over.status, over.err.c_str());
  CHECK_TEXT(over.err.find("Kd above its bound for a stable loop (value 2, limit 1.08") != std::string::npos,
             over.err.c_str());
  // A file whose K_d the gear cannot hold is refused the same way, before anything moves.
  const std::string ringing = write_file("ringing.toml",
                                         "[drive]\ngear_stiffness_Nm_per_rad = 1e5\nrotor_inertia_kgm2 = 0.02\n"
                                         "[control]\nkd = 1.5\n");
  const Run refused = robotenis_cli("sim --plant realistic --robot " + ringing);
  LONGS_EQUAL_TEXT(2, refused.status, refused.err.c_str());
  CHECK_TEXT(refused.err.find("Kd above its bound for a stable loop (value 1.5,") != std::string::npos,
             refused.err.c_str());
}

TEST(CliSim, APlayWhoseRobotNeverGetsReadyFails) {
  // The realistic plant with the default K_d = 2: the loop rings and the robot never rests at the ready point.
  const Run r = robotenis_cli("play --serves 2 --plant realistic");
  LONGS_EQUAL(4, r.status);
  CHECK_TEXT(r.out.find("robotenis play: 0 of 2 serves played: uncontrolled") != std::string::npos, r.out.c_str());
}

TEST(CliSim, CompareWritesOneSummaryPerController) {
  const std::string json = temp_dir() + "/compare.json";
  const Run r = robotenis_cli("sim --compare --json " + json);
  LONGS_EQUAL(0, r.status);
  const nlohmann::json j = nlohmann::json::parse(slurp(json));
  CHECK(j.is_array());
  LONGS_EQUAL(8, j.size());
  std::vector<std::string> runs;
  for (const nlohmann::json& r : j)
    runs.push_back(r.at("control").get<std::string>() + "/" + r.at("model").get<std::string>());
  const std::vector<std::string> want = {"pd/none",   "pd-vel/none",       "ffpd/massless",   "ffpd/lumped",
                                         "ffpd/full", "ffpd-vel/massless", "ffpd-vel/lumped", "ffpd-vel/full"};
  CHECK(runs == want);
}

TEST(CliSim, RejectedMotionAndBadOptions) {
  const std::string far = write_file("far.csv", "x,y,z\n0,0,0.75\n0.2,0.1,0.7\n0.0,0.0,0.95\n");
  check_rejected("sim --motion " + far, "motion rejected: outside workspace: segment 2: z above the workspace maximum");
  check_rejected("sim --control pid", "--control: 'pid'");
  check_rejected("sim --model heavy", "--model: 'heavy'");
  check_rejected("sim --plant-mass-scale 0", "--plant-mass-scale: must be in [0.01, 10], got 0");
  check_rejected("sim --encoder-noise -1", "--encoder-noise: must be in [0, 1e+06], got -1");
  check_rejected("sim --lead 0.5", "--lead: must be in [0, 0.01], got 0.5");
  check_rejected("sim --bus can --fault emcy --fault-at 0", "--fault-at: 0 s is before the drives are up");
  check_rejected("sim --friction-coulomb x", "--friction-coulomb: 'x' is not a finite number");
  check_rejected("sim --plant perfect", "--plant: 'perfect' is not one of ideal, realistic");
  check_rejected("sim --gear-backlash 2", "--gear-backlash needs an elastic gear (--gear-stiffness)");
  // --gear-stiffness 0 is a rigid gear even where the robot file gives a stiffness.
  const std::string elastic = write_file("elastic.toml", "[drive]\ngear_stiffness_Nm_per_rad = 1e5\n");
  check_rejected("sim --robot " + elastic + " --gear-stiffness 0 --gear-backlash 2",
                 "--gear-backlash needs an elastic gear (--gear-stiffness)");
  check_rejected("sim --gear-stiffness 5", "--gear-stiffness: 5 is below 100 N m/rad (0 for a rigid gear)");
  {
    // A robot file that gives the gear with its rotor: the default K_d rings against it and is
    // refused before anything moves, with the bound; K_d 1 is accepted.
    const std::string axis = write_file(
        "axis.toml",
        "[drive]\ngear_stiffness_Nm_per_rad = 1e5\nrotor_inertia_kgm2 = 0.02\ngear_damping_Nms_per_rad = 3.65\n");
    const Run refused = robotenis_cli("sim --robot " + axis + " --plant realistic");
    LONGS_EQUAL_TEXT(2, refused.status, refused.err.c_str());
    CHECK_TEXT(refused.err.find("through the gear (k 100000 N m/rad, rotor 0.02 kg m^2)") != std::string::npos,
               refused.err.c_str());
    CHECK_TEXT(refused.err.find("Kd above its bound for a stable loop (value 2, limit 1.08") != std::string::npos,
               refused.err.c_str());
    CHECK_TEXT(refused.out.find("position error") == std::string::npos, refused.out.c_str());
    const std::string hop = write_file("hop.csv", "x,y,z\n0,0,0.75\n-0.1,0.1,0.75\n");
    const Run accepted =
        robotenis_cli("sim --robot " + axis + " --plant realistic --kd 1 --motion " + hop + " --vmax 2 --amax 39.24");
    LONGS_EQUAL_TEXT(0, accepted.status, accepted.err.c_str());
  }
  check_rejected("sim --feedback-jitter 500", "--feedback-jitter: must be in [0, 100], got 500");
  check_rejected("sim --payload -1", "--payload: must be in [0, 10], got -1");
  {
    // The controller's own check of the motion it loads takes --torque-margin too: a 6 % heavier
    // model needs 135.5 N m of the paper's motion, over 0.9 x 150 and under 0.95 x 150.
    const std::string heavy = write_file("heavy.toml",
                                         "[inertia]\narm_mass_kg = 0.742\narm_motor_inertia_kgm2 = 0.0636\n"
                                         "forearm_mass_kg = 1.3939\nplatform_mass_kg = 1.06\n");
    const std::string paper = std::string(ROBOTENIS_DATA_DIR) + "/motion-paper.csv";
    const std::string run = "sim --motion " + paper + " --pass-through --model-robot " + heavy;
    const Run refused = robotenis_cli(run);
    LONGS_EQUAL_TEXT(2, refused.status, refused.err.c_str());
    CHECK_TEXT(refused.err.find("above the drive's torque limit x margin [N m]") != std::string::npos &&
                   refused.err.find("limit 135)") != std::string::npos,
               refused.err.c_str());
    const Run accepted = robotenis_cli(run + " --torque-margin 0.95");
    LONGS_EQUAL_TEXT(0, accepted.status, accepted.err.c_str());
  }
  check_rejected("sim --kp -5", "--kp: must be >= 0");
  check_rejected("sim --kp 5000", "Kp above its bound");
  check_rejected("sim --kd 50", "Kd above its bound");
  // Limits the drives cannot follow: rejected with the segment, the arm and the reason, before anything moves.
  check_rejected("sim --vmax 200 --amax 3000",
                 "motion rejected: joint limit: segment 1: arm 1: joint velocity above the drive velocity limit");
  check_rejected("sim --bus ethercat", "--bus: 'ethercat'");
  check_rejected("sim --motion /nonexistent.csv", "cannot be opened");
  check_rejected("sim --bus can --fault emcy --fault-at 1e30", "--fault-at: 1e30 s is after the end of the motion");
  check_rejected("sim --fault emcy", "--fault needs --bus can");
  // Output paths are checked before the run: no summary is printed first.
  check_rejected("sim --log /nonexistent/dir/log.csv", "--log: cannot write '/nonexistent/dir/log.csv'");
  check_rejected("sim --json /nonexistent/dir/s.json", "--json: cannot write");
  check_rejected("sim --compare --log " + temp_dir() + "/c.csv", "--log goes with a single run, not with --compare");
}

TEST(CliSim, TheNewFaultKindsAndTheMatrixOptionsAreChecked) {
  check_rejected("sim --bus can --fault warp", "--fault: 'warp' is not one of heartbeat, tpdo, emcy, bus-off");
  check_rejected("sim --bus can --fault target-stream-stop",
                 "--fault: 'target-stream-stop' concerns the target mode: give the stream with --targets");
  check_rejected("sim --targets " + std::string(ROBOTENIS_DATA_DIR) + "/targets-example.csv --fault emcy",
                 "--fault: with --targets only 'target-stream-stop' (the bus faults fly a motion), got 'emcy'");
  check_rejected("sim --fault-matrix --fault emcy", "--fault-matrix injects every fault: no --fault");
  check_rejected("sim --fault-matrix --compare", "--fault-matrix and --compare are separate runs");
  check_rejected("sim --fault-matrix --log " + temp_dir() + "/m.csv", "--fault-matrix writes --json only");
}

namespace {

bool exists(const std::string& path) { return std::ifstream(path).good(); }

}  // namespace

TEST(CliSim, AStopByAFaultExitsThreeAndTheSummarySaysHowItEnded) {
  const std::string json = temp_dir() + "/stop.json";
  const Run r = robotenis_cli("sim --bus can --fault heartbeat --fault-axis 2 --fault-at 1.0 --json " + json);
  LONGS_EQUAL_TEXT(3, r.status, r.err.c_str());
  CHECK(r.out.find("STOPPED: heartbeat lost (arm 2)") != std::string::npos);
  CHECK(r.out.find("outcome: controlled_stop") != std::string::npos);
  CHECK(r.out.find("fault injected at tick 1000") != std::string::npos);
  CHECK(r.out.find("largest excursion: 0.0 mm outside the workspace") != std::string::npos);
  const nlohmann::json j = nlohmann::json::parse(slurp(json));
  STRCMP_EQUAL("controlled_stop", j.at("outcome").get<std::string>().c_str());
  const nlohmann::json& s = j.at("stop");
  LONGS_EQUAL(1000, s.at("injection_tick").get<long>());
  // Heartbeats come every 10 ms; the master gives up after a few missed ones: detected after the fault.
  CHECK(s.at("detected_tick").get<long>() > 1000);
  CHECK(s.at("standstill").get<bool>());
  CHECK(!s.at("limit_touched").get<bool>());
  CHECK(s.at("stop_time_s").get<double>() > 0.0);
  STRCMP_EQUAL("switch on disabled, switch on disabled, switch on disabled",
               s.at("drive_states").get<std::string>().c_str());
}

TEST(CliSim, UnstableGainsAreRefusedBeforeAnythingMoves) {
  // Kp 1000 /s without damping is past the loop's stability boundary (675 /s on the reference robot).
  check_rejected("sim --kp 1000 --kd 0", "Kp above its bound");
}

TEST(CliSim, AFaultStopsTheRunWithAnExitStatusThatIsItsOutcome) {
  // A drive fault at full speed: whether the stop stays controlled is the stop's business;
  // the exit status and the summary must say which it was.
  const std::string json = temp_dir() + "/fault.json";
  const Run r = robotenis_cli("sim --bus can --fault emcy --fault-axis 2 --fault-at 1.0 --json " + json);
  const nlohmann::json j = nlohmann::json::parse(slurp(json));
  const std::string outcome = j.at("outcome").get<std::string>();
  CHECK_TEXT(outcome == "controlled_stop" || outcome == "uncontrolled", outcome.c_str());
  LONGS_EQUAL_TEXT(outcome == "controlled_stop" ? 3 : 4, r.status, outcome.c_str());
  CHECK(r.out.find("outcome: " + outcome) != std::string::npos);
  CHECK(r.out.find("largest excursion: ") != std::string::npos);
  const nlohmann::json& s = j.at("stop");
  for (const char* key :
       {"detected_tick", "stop_time_s", "stop_distance_mm", "peak_stop_torque_Nm", "workspace_excursion_mm",
        "joint_excursion_deg", "limit_touched", "drive_states", "speed_at_disable_mps"}) {
    CHECK_TEXT(s.contains(key), key);
  }
  CHECK(!s.at("detected_tick").is_null());
  // Uncontrolled says why; a limit touched is uncontrolled.
  if (outcome == "uncontrolled") CHECK(!s.at("why").get<std::string>().empty());
  if (s.at("limit_touched").get<bool>()) STRCMP_EQUAL("uncontrolled", outcome.c_str());
}

TEST(CliSim, ARefusedRunLeavesNoPreviousOutputBehind) {
  const std::string json = write_file("old.json", "{\"completed\": true}\n");
  const std::string log = write_file("old.csv", "t\n0\n");
  const std::string plots = temp_dir() + "/oldplots";
  (void)std::system(("mkdir -p " + plots).c_str());
  const std::string png = write_file("oldplots/speed.png", "png");
  check_rejected("sim --kp -5 --json " + json + " --log " + log + " --plots " + plots, "--kp: must be >= 0");
  CHECK(!exists(json));
  CHECK(!exists(log));
  CHECK(!exists(png));
  // The same for a motion refused by its validation.
  const std::string json2 = write_file("old2.json", "{}\n");
  check_rejected("sim --vmax 200 --amax 3000 --json " + json2, "motion rejected");
  CHECK(!exists(json2));
}

TEST(CliSim, AnOutputThatCannotBeWrittenAfterTheRunIsARunTimeFailure) {
  // /dev/full accepts the open (checked before the run) and refuses the data.
  const Run sim = robotenis_cli("sim --json /dev/full");
  LONGS_EQUAL_TEXT(1, sim.status, sim.err.c_str());
  CHECK(sim.err.find("cannot write '/dev/full'") != std::string::npos);
  const int raw = std::system((std::string(ROBOTENIS_CLI_PATH) + " ik 0 0 0.75 >/dev/full 2>/dev/null").c_str());
  LONGS_EQUAL(1, WIFEXITED(raw) ? WEXITSTATUS(raw) : -1);
}

TEST_GROUP(CliFirmwareAndPlant){};

namespace {

/// Runs robotenis-fw or robotenis-plant: bad input is refused before any CAN interface is opened.
void check_daemon_rejected(const char* program, const std::string& args, const std::string& needle) {
  const std::string out = temp_dir() + "/d_stdout";
  const std::string err = temp_dir() + "/d_stderr";
  const int raw = std::system((std::string(program) + " " + args + " >" + out + " 2>" + err).c_str());
  const int status = WIFEXITED(raw) ? WEXITSTATUS(raw) : -1;
  const std::string e = slurp(err);
  const std::string ctx = std::string(program) + " " + args + "\nstderr: " + e;
  LONGS_EQUAL_TEXT(2, status, ctx.c_str());
  CHECK_TEXT(slurp(out).empty(), ctx.c_str());
  CHECK_EQUAL_TEXT(1, count_lines(e), ctx.c_str());
  CHECK_TEXT(e.find(needle) != std::string::npos, ("expected '" + needle + "' in: " + ctx).c_str());
}

}  // namespace

TEST(CliFirmwareAndPlant, BadInputIsRefusedBeforeTheBusIsOpened) {
  const char* fw = ROBOTENIS_FW_PATH;
  const char* plant = ROBOTENIS_PLANT_PATH;
  check_daemon_rejected(fw, "", "--can is required");
  check_daemon_rejected(fw, "--can ''", "--can: '' is not an interface name");
  check_daemon_rejected(fw, "--can abcdefghijklmnopq", "'abcdefghijklmnopq' is not an interface name");
  check_daemon_rejected(fw, "--can vcan0 --vmax fast", "--vmax: 'fast' is not a finite number");
  check_daemon_rejected(fw, "--can vcan0 --control pid", "--control: 'pid'");
  check_daemon_rejected(fw, "--can vcan0 --max-missed-tpdo 0", "--max-missed-tpdo: must be in 1..1000");
  check_daemon_rejected(fw, "--can vcan0 --heartbeat-timeout-ms 10",
                        "--heartbeat-timeout-ms: 10 must exceed the 10 ms heartbeat period");
  check_daemon_rejected(fw, "--can vcan0 --heartbeat-timeout-ms 5000",
                        "--heartbeat-timeout-ms: must be in [10, 1000], got 5000");
  check_daemon_rejected(fw, "--can vcan0 --heartbeat-timeout-ms soon", "--heartbeat-timeout-ms: 'soon' is not");
  check_daemon_rejected(fw, "--can vcan0 --cpu 100000", "--cpu: 100000 is not a CPU of this machine");
  check_daemon_rejected(fw, "--can vcan0 --fail-above-mm -1", "--fail-above-mm: must be a finite number >= 0");
  check_daemon_rejected(fw, "--can vcan0 --json /nonexistent/dir/f.json", "--json: cannot write");
  check_daemon_rejected(fw, "--can vcan0 --motion " + write_file("far2.csv", "x,y,z\n0,0,0.75\n0,0,0.95\n"),
                        "motion rejected: outside workspace: segment 1");
  check_daemon_rejected(plant, "--can vcan0 --duration -1", "--duration: must be >= 0");
  check_daemon_rejected(plant, "--can vcan0 --sync-timeout-ms 1e308", "--sync-timeout-ms: must be in [1, 10000]");
  check_daemon_rejected(plant, "--can vcan0 --plant-mass-scale 0", "--plant-mass-scale: must be in [0.01, 10]");
  check_daemon_rejected(plant, "--can vcan0 --start 0,0,2", "--start: unreachable");
  check_daemon_rejected(plant, "--can vcan0 --json /nonexistent/dir/p.json", "--json: cannot write");
}

TEST(CliFirmwareAndPlant, AMissingInterfaceIsNamed) {
  // This machine's kernel has no CAN: the interface cannot exist. Exit 1, one line naming it.
  const std::string err = temp_dir() + "/m_stderr";
  const int raw = std::system((std::string(ROBOTENIS_FW_PATH) + " --can rtcan7 >/dev/null 2>" + err).c_str());
  LONGS_EQUAL(1, WIFEXITED(raw) ? WEXITSTATUS(raw) : -1);
  const std::string e = slurp(err);
  CHECK_TEXT(e.find("CAN interface 'rtcan7'") != std::string::npos, e.c_str());
}
