// The simulation over the drive bus: controller -> CiA 402 master -> in-memory
// CAN bus -> simulated CiA 402 drives -> plant. Tracking against the direct
// drives, the bus load, and every bus fault ending in a controlled stop.
#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include "host_sim/simulation.hpp"
#include "motion_file.hpp"

#include <CppUTest/TestHarness.h>

using namespace robotenis;
using robotenis::host_sim::BusFault;
using robotenis::host_sim::SimBus;
using robotenis::host_sim::SimOptions;
using robotenis::host_sim::SimSummary;

namespace {

// Built before main(), so CppUTest's leak checker does not count the motion text against a test.
struct TableTennis {
  Motion motion;
  bool ok = false;
  TableTennis() {
    std::vector<Vec3> w;
    std::string error;
    ok = tools::parse_motion_text(tools::builtin_tabletennis_motion_text(), "builtin", w, error) &&
         motion.build(w.data(), static_cast<int>(w.size()), 4.0, 98.1).status() == Status::kOk;
  }
};
const TableTennis kTableTennis;

const Motion& tabletennis() {
  CHECK(kTableTennis.ok);
  return kTableTennis.motion;
}

SimSummary fly(const SimOptions& o) {
  SimSummary s;
  const Error e = host_sim::run_simulation(RobotParams{}, tabletennis(), o, s, nullptr);
  CHECK_TEXT(e.code == Status::kOk, e.what);
  return s;
}

SimOptions over_can() {
  SimOptions o;
  o.bus = SimBus::kCan;
  return o;
}

/// One encoder count of the reference robot, at the tool: about 4 um.
constexpr double kEncoderFloorMm = 0.005;

}  // namespace

TEST_GROUP(SimOverCan){};

TEST(SimOverCan, TracksLikeTheDirectDrives) {
  for (double scale : {1.0, 1.2, 0.8}) {
    SimOptions direct;
    direct.plant.mass_scale = scale;
    SimOptions can = over_can();
    can.plant.mass_scale = scale;
    const SimSummary d = fly(direct);
    const SimSummary c = fly(can);
    std::printf("\n  mass x%.1f: direct max %.4f rms %.4f mm, can max %.4f rms %.4f mm", scale, d.max_position_error_mm,
                d.rms_position_error_mm, c.max_position_error_mm, c.rms_position_error_mm);
    CHECK(c.completed);
    CHECK_EQUAL("can", c.bus);
    // Within 5 %; the nominal figures sit at the encoder's resolution, so 5 % of them plus one count.
    CHECK(std::fabs(c.max_position_error_mm - d.max_position_error_mm) <= 0.05 * d.max_position_error_mm + kEncoderFloorMm);
    CHECK(std::fabs(c.rms_position_error_mm - d.rms_position_error_mm) <= 0.05 * d.rms_position_error_mm + kEncoderFloorMm);
    CHECK(std::fabs(c.peak_speed_mps - d.peak_speed_mps) <= 0.05 * d.peak_speed_mps);
    for (std::size_t i = 0; i < 3; ++i) CHECK(std::fabs(c.peak_torque_Nm[i] - d.peak_torque_Nm[i]) <= 0.05 * d.peak_torque_Nm[i]);
    // Enabling over the bus (24 ticks of bring-up) does not jolt: while the drives come up and the
    // robot is brought to the start, no drive needs much more than the static torque (about 9 N m).
    std::printf(", enabling peak %.1f N m (direct %.1f)", c.peak_enabling_torque_Nm, d.peak_enabling_torque_Nm);
    CHECK(c.peak_enabling_torque_Nm < 20.0 * scale);
    LONGS_EQUAL(0, c.bus_malformed);
    LONGS_EQUAL(0, c.bus_missed_tpdo);
  }
}

TEST(SimOverCan, BusLoadOfTheSevenFrameCycle) {
  const SimSummary c = fly(over_can());
  std::printf("\n  bus load %.1f %% per cycle, busiest cycle %.1f %%, %llu frames sent\n", c.bus_load_percent,
              c.bus_load_max_percent, static_cast<unsigned long long>(c.bus_frames_sent));
  // SPEC section 8: seven frames per 1 ms cycle load a 1 Mbit/s bus to roughly 60-75 %.
  CHECK(c.bus_load_percent > 60.0 && c.bus_load_percent < 75.0);
  CHECK(c.bus_load_max_percent >= c.bus_load_percent);
  // 4 frames a tick from the master (3 RPDOs + SYNC) at the least.
  CHECK(c.bus_frames_sent >= 4 * (c.ticks - 100));
}

TEST(SimOverCan, Deterministic) {
  SimOptions o = over_can();
  o.plant.encoder_noise_counts = 2.0;
  std::vector<host_sim::LogRow> a, b;
  SimSummary sa, sb;
  CHECK(host_sim::run_simulation(RobotParams{}, tabletennis(), o, sa, &a).status() == Status::kOk);
  CHECK(host_sim::run_simulation(RobotParams{}, tabletennis(), o, sb, &b).status() == Status::kOk);
  LONGS_EQUAL(a.size(), b.size());
  bool same = true;
  for (std::size_t k = 0; k < a.size() && same; ++k) same = a[k].p_m == b[k].p_m && a[k].velocity_ref_rad_s == b[k].velocity_ref_rad_s;
  CHECK(same);
}

namespace {

void check_fault_stops(BusFault::Kind kind, const char* reason, int arm) {
  SimOptions o = over_can();
  o.fault.kind = kind;
  o.fault.axis = 2;
  o.fault.at_s = 1.5;
  const SimSummary s = fly(o);
  std::printf("\n  fault -> %s", s.stop_reason.c_str());
  CHECK(!s.completed);
  std::string want = reason;
  if (arm != 0) want += " (arm " + std::to_string(arm) + ")";
  STRCMP_EQUAL(want.c_str(), s.stop_reason.c_str());
  CHECK(s.drives_disabled_at_end);
  // The stop came soon after the fault: the run ended well before the motion's end.
  CHECK(s.simulated_s < 1.5 + 0.5);
  CHECK(s.simulated_s > 1.5);
}

}  // namespace

TEST(SimOverCan, HeartbeatStopBringsAControlledStop) { check_fault_stops(BusFault::Kind::kHeartbeatStop, "heartbeat lost", 2); }
TEST(SimOverCan, MissingTpdoBringsAControlledStop) { check_fault_stops(BusFault::Kind::kTpdoStop, "feedback lost", 2); }
TEST(SimOverCan, EmcyBringsAControlledStop) { check_fault_stops(BusFault::Kind::kEmcy, "drive fault", 2); }
TEST(SimOverCan, BusOffBringsAControlledStop) { check_fault_stops(BusFault::Kind::kBusOff, "bus off", 0); }

TEST(SimOverCan, MalformedFramesAreCountedAndIgnored) {
  SimOptions o = over_can();
  o.fault.kind = BusFault::Kind::kCorruptTpdo;
  o.fault.axis = 3;
  o.fault.at_s = 2.0;
  const SimSummary s = fly(o);
  CHECK(s.completed);
  LONGS_EQUAL(2, s.bus_malformed);
  LONGS_EQUAL(2, s.bus_missed_tpdo);
  // Two stale ticks cost little: the angle is carried on at the motion's rate meanwhile.
  CHECK(s.max_position_error_mm < 0.025);  // measured 0.013-0.019 mm at 1.5-3 s (0.003 mm without the fault)
}
