// The fault matrix: every fault kind on every drive at every phase of the
// table-tennis motion, flown over the CAN stack and judged from the plant's
// truth. Run once per process (about 15 s); the groups check it:
//   FaultMatrix          its shape, the phases, the detection of each kind,
//                        the continues against the physics of a late frame
//                        and a late tick, and the stop from peak speed
//   FaultMatrixProperty  every cell ends in a controlled stop or a reasoned
//                        continue, except the listed cells where a drive no
//                        longer obeys (reported uncontrolled, reason
//                        drive_not_obeying), and no cell touches a workspace
//                        or joint limit (a CTest of its own: fault_matrix_property)
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <map>
#include <set>
#include <string>
#include <vector>

#include "config/motion_file.hpp"
#include "host_sim/fault_matrix.hpp"

#include <CppUTest/TestHarness.h>

using namespace robotenis;
using host_sim::FaultMatrix;
using host_sim::MatrixCell;

namespace {

constexpr double kVmax = 4.0;   // [m/s], the command line's default motion
constexpr double kAmax = 98.1;  // [m/s^2]
const double kPeriod = RobotParams{}.control_period_s;

/// The waypoints, read before main() so CppUTest's leak checker does not count them.
const std::vector<Vec3> kWaypoints = [] {
  const Result<std::vector<Vec3>> w = config::load_waypoints("");
  return w.ok() ? *w : std::vector<Vec3>{};
}();

/// The matrix, run once (before main(), for the same reason).
struct Measured {
  bool ok = false;
  FaultMatrix m;
};
const Measured kMeasured = [] {
  Measured r;
  static Motion motion;
  if (!motion.build(kWaypoints.data(), static_cast<int>(kWaypoints.size()), kVmax, kAmax).ok()) return r;
  Result<FaultMatrix> m = host_sim::run_fault_matrix(RobotParams{}, motion, host_sim::SimOptions{});
  if (!m.ok()) {
    std::printf("the fault matrix failed: %s: %s (%s)\n", to_string(m.error().code), m.error().what,
                m.error().context.data());
    return r;
  }
  r.m = *m;
  r.ok = true;
  return r;
}();

const FaultMatrix& matrix() {
  CHECK_TEXT(kMeasured.ok, "the fault matrix did not run");
  return kMeasured.m;
}

std::string name(const MatrixCell& c) {
  return c.fault + "/" + (c.drive > 0 ? std::to_string(c.drive) : std::string("all")) + "/" + c.phase;
}

const MatrixCell* find(const std::string& fault, int drive, const std::string& phase) {
  for (const MatrixCell& c : matrix().cells) {
    if (c.fault == fault && c.drive == drive && c.phase == phase) return &c;
  }
  return nullptr;
}

const char* const kPhases[] = {"bring-up", "approach", "peak-speed", "peak-torque", "during-stop"};

/// The kinds whose continue is reasoned: transient disturbances of the
/// communication or of the timing that cost the controller a period or a few
/// of fresh feedback and nothing else (2 malformed frames, 5 late ones, one
/// reordered, 12 late SYNCs, one tick 5 periods late). The supervision
/// tolerates them by design (its feedback timeout is 3 consecutive ticks
/// without a fresh position); their effect on the path is bounded below.
const std::set<std::string> kTransientKinds = {"corrupt-tpdo", "delayed-frames", "reordered-frames", "sync-jitter",
                                               "tick-overrun"};

/// Fails with the list of the cells for which `bad` says why.
template <typename F>
void check_cells(const char* property, F bad) {
  std::string failures;
  int n = 0;
  for (const MatrixCell& c : matrix().cells) {
    const std::string why = bad(c);
    if (why.empty()) continue;
    ++n;
    failures += "\n  " + name(c) + ": " + why;
  }
  if (n > 0) std::printf("\n%s: %d cell(s) fail:%s\n", property, n, failures.c_str());
  CHECK_TEXT(n == 0, (std::string(property) + ":" + failures).c_str());
}

}  // namespace

TEST_GROUP(FaultMatrix){};

TEST(FaultMatrix, EveryKindOnEveryDriveAtEveryPhaseIsACell) {
  std::size_t n = 0;
  const host_sim::FaultKindInfo* kinds = host_sim::fault_kinds(n);
  std::size_t expected = 1;  // the operator stop
  for (std::size_t k = 0; k < n; ++k) {
    if (kinds[k].kind == host_sim::BusFault::Kind::kTargetStreamStop) {
      std::size_t np = 0;
      const host_sim::StreamPhase* sp = host_sim::stream_phases(np);
      for (std::size_t i = 0; i < np; ++i) {
        CHECK_TEXT(find(kinds[k].name, 0, sp[i].name) != nullptr, sp[i].name);
        ++expected;
      }
      continue;
    }
    if (kinds[k].not_applicable != nullptr) {
      const MatrixCell* c = find(kinds[k].name, 0, "-");
      CHECK_TEXT(c != nullptr, kinds[k].name);
      STRCMP_EQUAL("not_applicable", c->outcome.c_str());
      CHECK(!c->not_applicable.empty());
      ++expected;
      continue;
    }
    const int first = kinds[k].bus_wide ? 0 : 1;
    const int last = kinds[k].bus_wide ? 0 : 3;
    for (int d = first; d <= last; ++d) {
      for (const char* p : kPhases) {
        const std::string what = std::string(kinds[k].name) + "/" + std::to_string(d) + "/" + p;
        CHECK_TEXT(find(kinds[k].name, d, p) != nullptr, what.c_str());
        ++expected;
      }
    }
  }
  LONGS_EQUAL(expected, matrix().cells.size());
  // 11 kinds per drive, 3 bus-wide, the target stream's 3 phases: 11 x 3 x 5 + 3 x 5 + 3 + the operator stop.
  LONGS_EQUAL(184, matrix().cells.size());
}

TEST(FaultMatrix, ATargetStreamThatStopsLeavesTheRobotAtRestAtItsReadyPoint) {
  // The plan in force is flown to its end (through the last target accepted and back), then the robot holds:
  // no stop, no limit touched, the platform within 1 mm of the ready point (a run ending elsewhere is judged
  // uncontrolled by the matrix).
  std::size_t np = 0;
  const host_sim::StreamPhase* sp = host_sim::stream_phases(np);
  LONGS_EQUAL(3, np);
  for (std::size_t i = 0; i < np; ++i) {
    const MatrixCell* c = find("target-stream-stop", 0, sp[i].name);
    CHECK_TEXT(c != nullptr, sp[i].name);
    STRCMP_EQUAL_TEXT("continued", c->outcome.c_str(), sp[i].name);
    CHECK_TEXT(!c->stop.detected, sp[i].name);
    CHECK_TEXT(!c->stop.limit_touched, sp[i].name);
    const double d = std::hypot(c->stop.final_p_m[0], c->stop.final_p_m[1], c->stop.final_p_m[2] - 0.75);
    CHECK_TEXT(d < 1e-3, sp[i].name);
    CHECK_TEXT(c->stop_reason.empty(), sp[i].name);
  }
  // Before the first target the robot only held; mid-plan it flew to a target at 0.5 m/s and back.
  CHECK(find("target-stream-stop", 0, "before-first")->peak_torque_Nm <
        find("target-stream-stop", 0, "mid-plan")->peak_torque_Nm);
}

TEST(FaultMatrix, ThePhasesAreInstantsOfTheNominalRun) {
  const host_sim::RunInstants& in = matrix().instants;
  CHECK(in.enabling_tick < in.approach_tick);
  CHECK(in.approach_tick < in.motion_tick);
  CHECK(in.motion_tick < in.peak_speed_tick && in.peak_speed_tick < in.motion_end_tick);
  CHECK(in.motion_tick < in.peak_torque_tick && in.peak_torque_tick < in.motion_end_tick);
  // The motion's profile reaches its speed limit on its long segments.
  DOUBLES_EQUAL(kVmax, matrix().nominal_peak_speed_mps, 0.01);
  const MatrixCell* bring_up = find("emcy", 1, "bring-up");
  const MatrixCell* approach = find("emcy", 1, "approach");
  const MatrixCell* during = find("emcy", 1, "during-stop");
  CHECK(bring_up != nullptr && approach != nullptr && during != nullptr);
  CHECK(bring_up->injection_tick >= in.enabling_tick && bring_up->injection_tick < in.approach_tick);
  CHECK(approach->injection_tick >= in.approach_tick && approach->injection_tick < in.motion_tick);
  LONGS_EQUAL(in.peak_speed_tick + host_sim::kDuringStopDelayTicks, during->injection_tick);
  // During a stop: the operator's stop came first.
  STRCMP_EQUAL("operator stop", during->stop_reason.c_str());
  LONGS_EQUAL(in.peak_speed_tick, during->stop.detected_tick);
}

TEST(FaultMatrix, EachFaultIsReportedForWhatItIsOnItsDrive) {
  // Outside a stop already under way, the stop names the fault and the drive.
  const std::map<std::string, std::string> reason = {{"heartbeat", "heartbeat lost"},
                                                     {"tpdo", "feedback lost"},
                                                     {"emcy", "drive fault"},
                                                     {"drive-fault", "drive fault"}};
  for (const auto& [fault, what] : reason) {
    for (int d = 1; d <= 3; ++d) {
      for (const char* p : {"bring-up", "approach", "peak-speed", "peak-torque"}) {
        const MatrixCell* c = find(fault, d, p);
        CHECK(c != nullptr);
        const std::string want = what + " (arm " + std::to_string(d) + ")";
        CHECK_TEXT(c->stop.detected, name(*c).c_str());
        STRCMP_EQUAL_TEXT(want.c_str(), c->stop_reason.c_str(), name(*c).c_str());
        CHECK_TEXT(c->stop.detected_tick >= c->injection_tick, name(*c).c_str());
        // An EMCY is seen on the tick it arrives; a silent fault in the next statusword (TPDO1, every
        // SYNC); a lost TPDO1 after the feedback timeout (3 ticks without a fresh position) and one more.
        const std::uint64_t latency = c->stop.detected_tick - c->injection_tick;
        if (fault == "emcy") CHECK_TEXT(latency == 0, name(*c).c_str());
        if (fault == "drive-fault") CHECK_TEXT(latency <= 1, name(*c).c_str());
        if (fault == "tpdo") CHECK_TEXT(latency <= 4, name(*c).c_str());
      }
    }
  }
  for (const char* p : {"bring-up", "approach", "peak-speed", "peak-torque"}) {
    const MatrixCell* c = find("bus-off", 0, p);
    CHECK(c != nullptr);
    STRCMP_EQUAL_TEXT("bus off", c->stop_reason.c_str(), p);
    LONGS_EQUAL(c->injection_tick, c->stop.detected_tick);
  }
}

TEST(FaultMatrix, ImplausibleEncodersAndDrivesThatDoNotFollowAreCaughtForWhatTheyAre) {
  for (int d = 1; d <= 3; ++d) {
    const std::string arm = " (arm " + std::to_string(d) + ")";
    for (const char* p : {"bring-up", "approach", "peak-speed", "peak-torque"}) {
      // A 0.05 rad jump is more than 1.5 x 15 rad/s x 1 ms: refused in the next sample, one tick later.
      const MatrixCell* j = find("encoder-jump", d, p);
      CHECK(j != nullptr);
      STRCMP_EQUAL_TEXT(("implausible encoder" + arm).c_str(), j->stop_reason.c_str(), name(*j).c_str());
      LONGS_EQUAL_TEXT(1, j->stop.detected_tick - j->injection_tick, name(*j).c_str());
      STRCMP_EQUAL_TEXT("controlled_stop", j->outcome.c_str(), name(*j).c_str());
      const MatrixCell* f = find("encoder-frozen", d, p);
      CHECK(f != nullptr);
      STRCMP_EQUAL_TEXT(("implausible encoder" + arm).c_str(), f->stop_reason.c_str(), name(*f).c_str());
      STRCMP_EQUAL_TEXT("controlled_stop", f->outcome.c_str(), name(*f).c_str());
    }
    for (const char* p : {"peak-speed", "peak-torque"}) {
      // The arm moves there: the frozen encoder is caught after kDefaultFrozenTicks unchanged samples.
      const MatrixCell* f = find("encoder-frozen", d, p);
      LONGS_EQUAL_TEXT(kDefaultFrozenTicks, f->stop.detected_tick - f->injection_tick, name(*f).c_str());
      for (const char* kind : {"torque-lost", "torque-saturated"}) {
        const MatrixCell* t = find(kind, d, p);
        CHECK(t != nullptr);
        STRCMP_EQUAL_TEXT(("drive not following its reference" + arm).c_str(), t->stop_reason.c_str(),
                          name(*t).c_str());
        CHECK_TEXT(t->stop.detected_tick >= t->injection_tick + kDefaultNotFollowingTicks, name(*t).c_str());
      }
    }
  }
}

TEST(FaultMatrix, ATransientContinueStaysOnThePathByWhatOneLatePeriodExplains) {
  // A late, lost or reordered feedback frame (or a late SYNC) leaves the controller one period behind on one
  // arm for a tick or a few: the platform cannot be off its path by more than it travels in one period at the
  // motion's peak speed (4 mm at 4 m/s). Measured: at most 1.9 mm (5 late frames of drive 3 at peak speed).
  const double bound_mm = 1000.0 * kVmax * kPeriod;
  for (const MatrixCell& c : matrix().cells) {
    if (c.outcome != "continued" || c.fault == "tick-overrun" || kTransientKinds.count(c.fault) == 0) continue;
    CHECK_TEXT(c.max_position_error_mm <= bound_mm, name(c).c_str());
  }
}

TEST(FaultMatrix, ALateTickDelaysTheMotionByItsLength) {
  // The controller's time is its tick count: a tick kOverrunPeriods periods late makes it fly the rest of the
  // motion that much later. At the instant of peak speed the platform is then behind its desired position by
  // the distance flown in that time, 5 ms x 4 m/s = 20 mm (measured 20.0 mm), and nothing stops.
  const MatrixCell* c = find("tick-overrun", 0, "peak-speed");
  CHECK(c != nullptr);
  STRCMP_EQUAL("continued", c->outcome.c_str());
  const double lag_mm = 1000.0 * kVmax * static_cast<double>(host_sim::kOverrunPeriods) * kPeriod;
  DOUBLES_EQUAL(lag_mm, c->max_position_error_mm, 0.05 * lag_mm);
  // Nowhere else is the motion faster than its peak: no late tick costs more.
  for (const char* p : kPhases) {
    const MatrixCell* o = find("tick-overrun", 0, p);
    CHECK(o != nullptr);
    CHECK_TEXT(o->max_position_error_mm <= 1.05 * lag_mm, p);
  }
}

TEST(FaultMatrix, AnOperatorStopAtPeakSpeedComesToAStandstill) {
  const MatrixCell* c = find("operator-stop", 0, "peak-speed");
  CHECK(c != nullptr);
  const host_sim::StopReport& r = c->stop;
  std::printf("\n  operator stop at %.3f m/s: %.1f mm in %.3f s\n", r.speed_at_detection_mps, r.stop_distance_mm,
              r.stop_time_s);
  STRCMP_EQUAL("controlled_stop", c->outcome.c_str());
  DOUBLES_EQUAL(kVmax, r.speed_at_detection_mps, 0.01);
  CHECK(r.standstill);
  // Slowing down all the way, the platform covers less than it would at its initial speed, and at least what
  // the robot's acceleration limit (10 g) allows: v^2 / (2 a).
  CHECK(r.stop_distance_mm < 1000.0 * r.speed_at_detection_mps * r.stop_time_s);
  CHECK(r.stop_distance_mm > 1000.0 * kVmax * kVmax / (2.0 * kAmax) * 0.99);
  CHECK(r.speed_at_disable_mps < host_sim::kDisableSpeedMps);
}

namespace {

struct CellId {
  const char* fault;
  int drive;  // 0: the whole bus
  const char* phase;
};

/// The cells where a drive no longer obeys at speed and physics, not the stop,
/// decides (docs/fault-matrix.md argues each class with its measured figures):
/// the bus off at speed (no command reaches any drive: the drives let go and
/// the brakes take the platform), a drive whose torque is lost or limited to
/// 10 % (it cannot be disabled alone; every drive is disabled and the brakes
/// take the platform, inside the workspace, at up to 4 m/s; the other drives
/// decelerating with the arm free took it up to 800 mm out). Each must be
/// reported uncontrolled with the reason "drive_not_obeying" and no limit
/// touched, so that an improvement (the cell becomes controlled) or a
/// regression (another reason, a limit) changes this test.
const CellId kPhysicsForbids[] = {
    {"bus-off", 0, "peak-speed"},           {"bus-off", 0, "peak-torque"},
    {"bus-off", 0, "during-stop"},          {"torque-lost", 1, "bring-up"},
    {"torque-lost", 1, "approach"},         {"torque-lost", 1, "peak-speed"},
    {"torque-lost", 1, "peak-torque"},      {"torque-lost", 1, "during-stop"},
    {"torque-lost", 2, "bring-up"},         {"torque-lost", 2, "approach"},
    {"torque-lost", 2, "peak-speed"},       {"torque-lost", 2, "peak-torque"},
    {"torque-lost", 2, "during-stop"},      {"torque-lost", 3, "bring-up"},
    {"torque-lost", 3, "approach"},         {"torque-lost", 3, "peak-speed"},
    {"torque-lost", 3, "peak-torque"},      {"torque-lost", 3, "during-stop"},
    {"torque-saturated", 1, "bring-up"},    {"torque-saturated", 1, "approach"},
    {"torque-saturated", 1, "peak-speed"},  {"torque-saturated", 1, "peak-torque"},
    {"torque-saturated", 2, "bring-up"},    {"torque-saturated", 2, "approach"},
    {"torque-saturated", 2, "peak-speed"},  {"torque-saturated", 2, "peak-torque"},
    {"torque-saturated", 2, "during-stop"}, {"torque-saturated", 3, "bring-up"},
    {"torque-saturated", 3, "approach"},    {"torque-saturated", 3, "peak-speed"},
    {"torque-saturated", 3, "peak-torque"},
};

bool physics_forbids(const MatrixCell& c) {
  for (const CellId& id : kPhysicsForbids) {
    if (c.fault == id.fault && c.drive == id.drive && c.phase == id.phase) return true;
  }
  return false;
}

}  // namespace

TEST_GROUP(FaultMatrixProperty){};

TEST(FaultMatrixProperty, EveryCellEndsInAControlledStopOrAReasonedContinue) {
  check_cells("controlled stop or reasoned continue", [](const MatrixCell& c) -> std::string {
    if (physics_forbids(c)) return "";  // checked below
    if (c.outcome == "controlled_stop") return "";
    if (c.outcome == "not_applicable") return "not applicable";
    if (c.outcome == "continued") {
      return kTransientKinds.count(c.fault) != 0 || c.fault == "target-stream-stop"
                 ? ""
                 : "continued (" + std::to_string(c.max_position_error_mm).substr(0, 5) +
                       " mm off the path) after a fault that must stop it";
    }
    return c.outcome + " (" + c.reason + "): " + c.stop.why;
  });
}

TEST(FaultMatrixProperty, TheCellsPhysicsForbidsAreReportedUncontrolledWithTheirReason) {
  for (const CellId& id : kPhysicsForbids) {
    const MatrixCell* c = find(id.fault, id.drive, id.phase);
    const std::string what = std::string(id.fault) + "/" + std::to_string(id.drive) + "/" + id.phase;
    CHECK_TEXT(c != nullptr, what.c_str());
    STRCMP_EQUAL_TEXT("uncontrolled", c->outcome.c_str(), what.c_str());
    STRCMP_EQUAL_TEXT(host_sim::kReasonDriveNotObeying, c->reason.c_str(), what.c_str());
    // The drives let go at speed (the brakes took the platform), and the summary says so.
    CHECK_TEXT(c->stop.speed_at_disable_mps > host_sim::kDisableSpeedMps, what.c_str());
    CHECK_TEXT(c->stop.why.find("disabled with the platform at") != std::string::npos, what.c_str());
  }
  // Every other uncontrolled cell would be the controller's failing: none is.
  check_cells("uncontrolled only where physics forbids", [](const MatrixCell& c) -> std::string {
    if (c.outcome != "uncontrolled" || physics_forbids(c)) return "";
    return "uncontrolled (" + c.reason + "): " + c.stop.why;
  });
}

TEST(FaultMatrixProperty, NoCellTouchesAWorkspaceOrJointLimit) {
  check_cells("no limit touched", [](const MatrixCell& c) -> std::string {
    if (!c.stop.limit_touched) return "";
    char why[120];
    (void)std::snprintf(why, sizeof why, "%.1f mm outside the workspace, %.2f deg past a joint limit",
                        c.stop.workspace_excursion_mm, c.stop.joint_excursion_rad * 180.0 / 3.14159265358979323846);
    return why;
  });
}
