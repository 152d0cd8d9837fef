// The simulation over the drive bus: controller -> CiA 402 master -> in-memory
// CAN bus -> simulated CiA 402 drives -> plant. Tracking against the direct
// drives, the bus load, and every bus fault ending in a controlled stop.
#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include "config/motion_file.hpp"
#include "host_sim/simulation.hpp"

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
    const Result<std::vector<Vec3>> w = config::load_waypoints("");
    ok = w.ok() && motion.build(w->data(), static_cast<int>(w->size()), 4.0, 98.1).ok();
  }
};
const TableTennis kTableTennis;

const Motion& tabletennis() {
  CHECK(kTableTennis.ok);
  return kTableTennis.motion;
}

SimSummary fly(const SimOptions& o) {
  SimSummary s;
  const Result<void> r = host_sim::run_simulation(RobotParams{}, tabletennis(), o, s, nullptr);
  CHECK_TEXT(r.ok(), r.error().what);
  return s;
}

SimOptions over_can() {
  SimOptions o;
  o.bus = SimBus::kCan;
  return o;
}

/// A quarter of one encoder count of the reference robot at the tool (one count: about 4 um).
constexpr double kQuarterCountMm = 0.001;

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
    STRCMP_EQUAL("can", c.bus.c_str());
    // The same run but for the bring-up over the bus: measured within 0.0001 mm and 0.2 % of
    // each other. Within 1 %, plus a quarter of an encoder count for the nominal figures,
    // which sit at the encoder's resolution.
    CHECK(std::fabs(c.max_position_error_mm - d.max_position_error_mm) <=
          0.01 * d.max_position_error_mm + kQuarterCountMm);
    CHECK(std::fabs(c.rms_position_error_mm - d.rms_position_error_mm) <=
          0.01 * d.rms_position_error_mm + kQuarterCountMm);
    CHECK(std::fabs(c.peak_speed_mps - d.peak_speed_mps) <= 0.01 * d.peak_speed_mps);
    for (std::size_t i = 0; i < 3; ++i)
      CHECK(std::fabs(c.peak_torque_Nm[i] - d.peak_torque_Nm[i]) <= 0.01 * d.peak_torque_Nm[i]);
    // Enabling over the bus (24 ticks of bring-up) does not jolt: while the drives come up and the
    // robot is brought to the start, no drive needs much more than the static torque (about 9 N m).
    std::printf(", enabling peak %.1f N m (direct %.1f)", c.peak_enabling_torque_Nm, d.peak_enabling_torque_Nm);
    CHECK(c.peak_enabling_torque_Nm < 20.0 * scale);
    LONGS_EQUAL(0, c.can.malformed);
    LONGS_EQUAL(0, c.can.missed_tpdo);
  }
}

namespace {

/// Bits on the wire of a classical CAN frame with an 11-bit id and `dlc` data
/// bytes (3-bit interframe space included): 47 + 8 dlc without stuff bits, and
/// at most one stuff bit per 4 bits of the 34 + 8 dlc bits from SOF to CRC.
constexpr double frame_bits(int dlc, bool worst_stuffing) {
  // NOLINTNEXTLINE(bugprone-integer-division): a whole number of stuff bits
  return 47.0 + 8.0 * dlc + (worst_stuffing ? static_cast<double>((34 + 8 * dlc - 1) / 4) : 0.0);
}

}  // namespace

TEST(SimOverCan, BusLoadOfTheSevenFrameCycle) {
  const SimSummary c = fly(over_can());
  std::printf("\n  bus load %.3f %% per cycle, busiest cycle %.3f %%, %llu frames sent\n", c.can.load_percent,
              c.can.load_max_percent, static_cast<unsigned long long>(c.can.frames_sent));
  // One operational 1 ms cycle at 1 Mbit/s: 3 RPDO1 and 3 TPDO1 of 6 bytes and an empty SYNC. Its
  // share of the bus lies between the frames without a stuff bit and with every stuff bit possible.
  const double bits_per_percent = 1e6 * 1e-3 / 100.0;
  const double least = (6.0 * frame_bits(6, false) + frame_bits(0, false)) / bits_per_percent;  // 61.7 %
  const double most = (6.0 * frame_bits(6, true) + frame_bits(0, true)) / bits_per_percent;     // 74.5 %
  CHECK(c.can.load_percent > least && c.can.load_percent < most);
  // Where in that band the stuffing of this motion's frames puts it: deterministic, measured 68.0 %.
  DOUBLES_EQUAL(68.0, c.can.load_percent, 0.05);
  // The busiest cycles carry the three drives' heartbeats (1 byte) too: measured 84.5 %; which
  // cycle it is, and so its stuff bits, depends on the commands' values (84.6 % with other gains).
  const double heartbeats_least = 3.0 * frame_bits(1, false) / bits_per_percent;
  const double heartbeats_most = 3.0 * frame_bits(1, true) / bits_per_percent;
  CHECK(c.can.load_max_percent > least + heartbeats_least && c.can.load_max_percent < most + heartbeats_most);
  DOUBLES_EQUAL(84.5, c.can.load_max_percent, 0.3);
  // 4 frames a tick from the master (3 RPDOs + SYNC) at the least.
  CHECK(c.can.frames_sent >= 4 * (c.ticks - 100));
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
  for (std::size_t k = 0; k < a.size() && same; ++k)
    same = a[k].p_m == b[k].p_m && a[k].velocity_ref_rad_s == b[k].velocity_ref_rad_s;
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
  // The stop came soon after the fault: the run ended well before the motion's end (an arm
  // without feedback is held by its drive for the brake timeout before the disable).
  CHECK(s.simulated_s < 1.5 + 0.5 + (kind == BusFault::Kind::kTpdoStop ? ControllerConfig{}.brake_timeout_s : 0.0));
  CHECK(s.simulated_s > 1.5);
}

}  // namespace

TEST(SimOverCan, HeartbeatStopBringsAControlledStop) {
  check_fault_stops(BusFault::Kind::kHeartbeatStop, "heartbeat lost", 2);
}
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
  LONGS_EQUAL(2, s.can.malformed);
  LONGS_EQUAL(2, s.can.missed_tpdo);
  // Two stale ticks cost little: the angle is carried on at the motion's rate meanwhile.
  CHECK(s.max_position_error_mm < 0.025);  // measured 0.013-0.019 mm at 1.5-3 s (0.003 mm without the fault)
}
