// Run-time targets in the controller, against the simulated robot: the stream
// of tools/data/targets-example.csv replayed (what became of each target, and
// how close the plant came to each met one), the switch to a new plan seen in
// the desired motion tick by tick, superseding, a stop in the target mode, and
// the targets file's parser on malformed files.
#include <cmath>
#include <cstdio>
#include <fstream>
#include <memory>
#include <string>
#include <vector>

#include "config/targets_file.hpp"
#include "controller/controller.hpp"
#include "host_sim/drive_side.hpp"
#include "host_sim/simulation.hpp"
#include "support/tick_clock.hpp"
#include "system/controller_stack.hpp"

#include <CppUTest/TestHarness.h>

using namespace robotenis;

namespace {

const Vec3 kReady(0.0, 0.0, 0.75);

using test::TickClock;

/// The controller in the target mode on the simulated robot, ticked by hand.
struct Rig {
  RobotParams params{};
  std::unique_ptr<host_sim::SimulatedRobot> robot;
  TickClock clock;
  std::unique_ptr<ControllerStack> stack = std::make_unique<ControllerStack>();
  std::uint64_t tick = 0;

  Rig() {
    auto r = host_sim::SimulatedRobot::make(params, host_sim::PlantOptions{}, kReady, host_sim::SimBus::kDirect);
    CHECK(r.ok());
    robot = std::move(*r);
    CHECK(stack->assemble(params, ControllerConfig{}, robot->port(), clock).ok());
    CHECK(stack->start_targets(kReady).ok());
  }
  Controller& c() { return stack->controller(); }
  void step() {
    clock.set(tick * stack->period_ns());
    robot->begin_tick(tick * 1000U);
    (void)stack->tick();
    robot->advance(tick * 1000U);
    ++tick;
  }
  /// Ticks until the target mode flies (the motion clock runs), at most 2 s.
  void until_ready() {
    for (int i = 0; i < 2000 && !(c().mode() == SequencerMode::kMotion && c().signals().plan.path != nullptr); ++i) {
      step();
    }
    CHECK(c().mode() == SequencerMode::kMotion);
  }
  void send(std::uint32_t id, double t_arrive, const Vec3& p, const Vec3& v) {
    TargetRequest r;
    r.id = id;
    r.p_m = p;
    r.t_arrive_s = t_arrive;
    r.v_m_s = v;
    CHECK(c().target_inbox().push(r));
  }
  std::vector<TargetEvent> events() {
    std::vector<TargetEvent> out;
    TargetEvent e;
    while (c().target_events().pop(e)) out.push_back(e);
    return out;
  }
};

}  // namespace

TEST_GROUP(TargetSim){};

TEST(TargetSim, TheExampleStreamMeetsItsBallsAndRefusesWhatItCannotFly) {
  auto lines = config::load_targets_file(std::string(ROBOTENIS_SOURCE_DIR) + "/tools/data/targets-example.csv");
  CHECK_TEXT(lines.ok(), lines.ok() ? "" : lines.error().context.data());
  std::vector<host_sim::SimTarget> targets;
  for (const config::TargetLine& l : *lines) targets.push_back({l.t_send_s, l.request});
  CHECK_EQUAL(9U, targets.size());
  host_sim::SimSummary s;
  CHECK(host_sim::run_target_simulation(RobotParams{}, kReady, targets, host_sim::SimOptions{}, s, nullptr).ok());
  CHECK(s.completed);
  STRCMP_EQUAL("continued", s.stop.outcome.c_str());
  // What the file's comments say of each line.
  const char* status[] = {"superseded", "met", "met", "superseded", "met", "rejected", "rejected", "rejected", "met"};
  const TargetRejection reason[] = {TargetRejection::kOutsideWorkspace, TargetRejection::kTooSoon,
                                    TargetRejection::kSpeedLimit};
  CHECK_EQUAL(9U, s.targets.size());
  for (std::size_t i = 0; i < 9; ++i) STRCMP_EQUAL(status[i], s.targets[i].status.c_str());
  for (std::size_t i = 0; i < 3; ++i) STRCMP_EQUAL(to_string(reason[i]), s.targets[5 + i].reason.c_str());
  CHECK_EQUAL(4U, s.targets_met);
  CHECK_EQUAL(2U, s.targets_superseded);
  CHECK_EQUAL(3U, s.targets_rejected);
  // On the nominal plant the robot arrives where and as fast as asked, to the
  // encoder's resolution (measured: 0.002 mm and 0.0003 m/s at worst).
  for (const host_sim::TargetOutcome& t : s.targets) {
    if (t.status != "met") continue;
    CHECK(t.arrival_position_error_mm < 0.005);
    CHECK(t.arrival_velocity_error_mps < 0.001);
  }
  CHECK_EQUAL(0U, s.saturated_ticks[0] + s.saturated_ticks[1] + s.saturated_ticks[2]);
  // The run ends 1 s after the last arrival (4.55 s).
  DOUBLES_EQUAL(5.55, s.motion_duration_s, 0.0015);
}

TEST(TargetSim, AStreamThatStopsLeavesTheRobotToFlyThePlanInForceAndRestAtTheReadyPoint) {
  // The example stream stops at 2.3 s: ball 3's first estimate (sent at 2.20) is in, its refinement (2.43) and
  // everything after never come. The robot meets ball 3 as first planned and comes back to rest.
  auto lines = config::load_targets_file(std::string(ROBOTENIS_SOURCE_DIR) + "/tools/data/targets-example.csv");
  CHECK(lines.ok());
  std::vector<host_sim::SimTarget> targets;
  for (const config::TargetLine& l : *lines) targets.push_back({l.t_send_s, l.request});
  host_sim::SimOptions o;
  o.fault.kind = host_sim::BusFault::Kind::kTargetStreamStop;
  o.fault.at_s = 2.3;
  host_sim::SimSummary s;
  CHECK(host_sim::run_target_simulation(RobotParams{}, kReady, targets, o, s, nullptr).ok());
  CHECK(s.completed);
  STRCMP_EQUAL("continued", s.stop.outcome.c_str());
  const char* status[] = {"superseded", "met", "met", "met", "unsent", "unsent", "unsent", "unsent", "unsent"};
  CHECK_EQUAL(9U, s.targets.size());
  for (std::size_t i = 0; i < 9; ++i) STRCMP_EQUAL(status[i], s.targets[i].status.c_str());
  CHECK_EQUAL(3U, s.targets_met);
  CHECK_EQUAL(0U, s.targets_rejected);
  CHECK(s.targets[3].arrival_position_error_mm < 0.005);
  const Vec3 end(s.stop.final_p_m[0], s.stop.final_p_m[1], s.stop.final_p_m[2]);
  CHECK((end - kReady).norm() < 1e-4);
  CHECK(!s.stop.limit_touched);
}

TEST(TargetSim, WithHeavierArmsTheArrivalsStayWithinAQuarterMillimetre) {
  auto lines = config::load_targets_file(std::string(ROBOTENIS_SOURCE_DIR) + "/tools/data/targets-example.csv");
  CHECK(lines.ok());
  std::vector<host_sim::SimTarget> targets;
  for (const config::TargetLine& l : *lines) targets.push_back({l.t_send_s, l.request});
  host_sim::SimOptions o;
  o.plant.mass_scale = 1.2;
  host_sim::SimSummary s;
  CHECK(host_sim::run_target_simulation(RobotParams{}, kReady, targets, o, s, nullptr).ok());
  CHECK_EQUAL(4U, s.targets_met);
  double worst = 0.0;
  for (const host_sim::TargetOutcome& t : s.targets) worst = std::fmax(worst, t.arrival_position_error_mm);
  std::printf("\nmass x1.2: worst arrival error %.3f mm\n", worst);
  // Measured: 0.234 mm. The model is wrong by 20 %: the error is visible, and the feedback bounds it.
  CHECK(worst > 0.15);
  CHECK(worst < 0.35);
}

TEST(TargetSim, AnAcceptedTargetShapesTheNextTicksCommandWithoutAJumpInTheDesiredMotion) {
  Rig rig;
  rig.until_ready();
  for (int i = 0; i < 100; ++i) rig.step();
  const std::uint64_t k = rig.tick;  // the target is decided on tick k
  const double now = rig.c().target_planner().motion_time_s(k);
  rig.send(1, now + 0.3, Vec3(0.12, -0.08, 0.71), Vec3(1.5, 0.0, -0.3));
  rig.step();
  const std::vector<TargetEvent> ev = rig.events();
  CHECK_EQUAL(1U, ev.size());
  CHECK(ev[0].verdict == TargetVerdict::kAccepted);
  CHECK_EQUAL(k, ev[0].tick);
  // Tick k still held the ready point: its feed-forward was at rest.
  CHECK(rig.c().telemetry().alpha_dot_d_rad_s.norm() == 0.0);
  CHECK(rig.c().telemetry().desired.p_m == kReady);
  rig.step();  // tick k + 1: the new plan's feed-forward (1.5 ms ahead) moves
  CHECK(rig.c().telemetry().alpha_dot_d_rad_s.norm() > 0.0);
  DOUBLES_EQUAL(0.0, (rig.c().telemetry().desired.p_m - kReady).norm(), 1e-12);
  // In flight, a second target: the desired state at the switch continues the old one.
  for (int i = 0; i < 150; ++i) rig.step();
  const double h = rig.params.control_period_s;
  std::vector<CartesianSample> d;
  const std::uint64_t switch_tick = rig.tick + 3;  // decided on the third tick below, flown from the fourth
  for (int i = 0; i < 6; ++i) {
    if (i == 2)
      rig.send(2, rig.c().target_planner().motion_time_s(rig.tick) + 0.25, Vec3(-0.1, 0.1, 0.8), Vec3(1.0, 0.5, 0.0));
    rig.step();
    d.push_back(rig.c().telemetry().desired);
  }
  CHECK_EQUAL(switch_tick, rig.c().target_planner().in_force_start_tick());
  // One tick predicts the next by Taylor's formula to within snap h^3 (measured below on the other ticks).
  double residual_v[5] = {};
  double residual_a[5] = {};
  for (int i = 0; i < 5; ++i) {
    const CartesianSample& a = d[static_cast<std::size_t>(i)];
    const CartesianSample& b = d[static_cast<std::size_t>(i) + 1];
    residual_v[i] = (b.v_m_s - (a.v_m_s + a.a_m_s2 * h + a.j_m_s3 * (h * h / 2))).norm();
    residual_a[i] = (b.a_m_s2 - (a.a_m_s2 + a.j_m_s3 * h)).norm();
  }
  // The switch lies between samples 2 and 3 (ticks switch_tick - 1 and switch_tick).
  CHECK(d[2].v_m_s.norm() > 0.5);
  // Measured: 3.6e-7 m/s and 1.1e-3 m/s^2 at the switch, up to 1.3e-5 m/s and 3.9e-2 m/s^2 elsewhere.
  CHECK(residual_v[2] < 1e-4);  // a jump of 0.1 mm/s would show
  CHECK(residual_a[2] < 0.1);   // and one of 0.1 m/s^2 (0.01 g)
  std::printf("\nswitch residuals: v %.2e m/s (others up to %.2e), a %.2e m/s^2 (others up to %.2e)\n", residual_v[2],
              std::fmax(residual_v[0], residual_v[4]), residual_a[2], std::fmax(residual_a[0], residual_a[4]));
}

TEST(TargetSim, ANewerTargetSupersedesThePendingOneAndOnlyItIsMet) {
  Rig rig;
  rig.until_ready();
  for (int i = 0; i < 50; ++i) rig.step();
  const double now = rig.c().target_planner().motion_time_s(rig.tick);
  rig.send(1, now + 0.4, Vec3(0.1, -0.1, 0.72), Vec3(1.5, 0.0, -0.3));
  rig.step();
  for (int i = 0; i < 100; ++i) rig.step();
  rig.send(2, now + 0.39, Vec3(0.12, -0.08, 0.71), Vec3(1.5, 0.0, -0.3));
  // Two in the same tick: only the newest is planned.
  rig.send(3, now + 0.5, Vec3(0.0, 0.1, 0.7), Vec3::Zero());
  rig.send(4, now + 0.45, Vec3(0.05, 0.1, 0.7), Vec3(0.5, 0.0, 0.0));
  for (int i = 0; i < 600; ++i) rig.step();
  const std::vector<TargetEvent> ev = rig.events();
  // accepted 1; superseded 2 (unplanned, a newer one waiting), superseded 3, superseded 1, accepted 4; met 4.
  CHECK_EQUAL(6U, ev.size());
  CHECK(ev[0].id == 1 && ev[0].verdict == TargetVerdict::kAccepted);
  CHECK(ev[1].id == 2 && ev[1].verdict == TargetVerdict::kSuperseded);
  CHECK(ev[2].id == 3 && ev[2].verdict == TargetVerdict::kSuperseded);
  CHECK(ev[3].id == 1 && ev[3].verdict == TargetVerdict::kSuperseded);
  CHECK(ev[4].id == 4 && ev[4].verdict == TargetVerdict::kAccepted);
  CHECK(ev[5].id == 4 && ev[5].verdict == TargetVerdict::kMet);
  DOUBLES_EQUAL(now + 0.45, ev[5].motion_time_s, 1e-9);
}

TEST(TargetSim, AnOperatorStopEndsTheTargetModeAndLaterTargetsAreRefused) {
  Rig rig;
  rig.until_ready();
  const double now = rig.c().target_planner().motion_time_s(rig.tick);
  rig.send(1, now + 0.3, Vec3(0.15, -0.12, 0.70), Vec3(2.0, 0.0, -0.5));
  for (int i = 0; i < 200; ++i) rig.step();  // in flight, fast
  rig.c().request_stop(StopReason::kOperatorStop);
  for (int i = 0; i < 2000 && !rig.c().finished(); ++i) rig.step();
  CHECK(rig.c().state() == ControllerState::kStopped);
  CHECK(!rig.c().counters().limit_touched);
  rig.send(2, rig.c().motion_time_s() + 0.3, kReady, Vec3::Zero());
  rig.step();
  const std::vector<TargetEvent> ev = rig.events();
  CHECK(ev.size() >= 2);
  CHECK(ev[0].verdict == TargetVerdict::kAccepted);
  CHECK(ev.back().id == 2 && ev.back().verdict == TargetVerdict::kRejected);
  CHECK(ev.back().reason == TargetRejection::kNotReady);
  for (const TargetEvent& e : ev) CHECK(e.verdict != TargetVerdict::kMet);  // stopped before its arrival
}

TEST(TargetSim, ADriveThatFallsSilentInFlightStopsTheTargetModeUnderControl) {
  auto lines = config::load_targets_file(std::string(ROBOTENIS_SOURCE_DIR) + "/tools/data/targets-example.csv");
  CHECK(lines.ok());
  std::vector<host_sim::SimTarget> targets;
  for (const config::TargetLine& l : *lines) targets.push_back({l.t_send_s, l.request});
  host_sim::SimOptions o;
  o.bus = host_sim::SimBus::kCan;
  o.fault.kind = host_sim::BusFault::Kind::kHeartbeatStop;
  o.fault.axis = 2;
  o.fault.at_s = 1.5;  // on the way to ball 2 (motion clock 1.55 s, a little after the run's 1.5 s)
  host_sim::SimSummary s;
  CHECK(host_sim::run_target_simulation(RobotParams{}, kReady, targets, o, s, nullptr).ok());
  CHECK(!s.completed);
  CHECK(s.stop.detected);
  STRCMP_EQUAL("controlled_stop", s.stop.outcome.c_str());
  CHECK(!s.stop.limit_touched);
  CHECK(s.stop.speed_at_detection_mps > 0.5);        // it was flying to ball 2 then
  STRCMP_EQUAL("met", s.targets[1].status.c_str());  // ball 1, before the fault
  // Every target after the stop is refused: the controller takes none while stopped.
  for (std::size_t i = 3; i < s.targets.size(); ++i) {
    STRCMP_EQUAL("rejected", s.targets[i].status.c_str());
  }
  STRCMP_EQUAL(to_string(TargetRejection::kNotReady), s.targets.back().reason.c_str());
}

TEST(TargetSim, AReadyPointOutsideTheWorkspaceIsRefusedBeforeAnythingMoves) {
  RobotParams params;
  auto robot = host_sim::SimulatedRobot::make(params, host_sim::PlantOptions{}, kReady, host_sim::SimBus::kDirect);
  CHECK(robot.ok());
  TickClock clock;
  auto stack = std::make_unique<ControllerStack>();
  CHECK(stack->assemble(params, ControllerConfig{}, (*robot)->port(), clock).ok());
  const Result<void> r = stack->start_targets(Vec3(0.0, 0.0, 1.2));
  CHECK(!r.ok());
  CHECK(r.error().code == Status::kOutsideWorkspace);
  CHECK(stack->controller().state() == ControllerState::kIdle);
}

// ------------------------------------------------------------ targets file

TEST_GROUP(TargetsFile){};

namespace {
std::string error_of(const std::string& text) {
  const auto r = config::parse_targets_text(text, "stream.csv");
  return r.ok() ? std::string("(accepted)") : std::string(r.error().context.data());
}
const char* kHead = "t_send,x,y,z,t_arrive,vx,vy,vz\n";
}  // namespace

TEST(TargetsFile, AWellFormedStreamIsRead) {
  const auto r = config::parse_targets_text(std::string("# a comment\n\n") +
                                                " t_send , x,y,z,t_arrive,vx,vy,vz\n0.1,0.1,-0.1,0.72,0.45,1.5,0,-0.3\n"
                                                "# between\n0.2, 0,0,0.75, 0.5, 0,0,0\n",
                                            "stream.csv");
  CHECK(r.ok());
  CHECK_EQUAL(2U, r->size());
  DOUBLES_EQUAL(0.1, (*r)[0].t_send_s, 0.0);
  DOUBLES_EQUAL(0.72, (*r)[0].request.p_m.z(), 0.0);
  DOUBLES_EQUAL(0.45, (*r)[0].request.t_arrive_s, 0.0);
  DOUBLES_EQUAL(-0.3, (*r)[0].request.v_m_s.z(), 0.0);
  CHECK_EQUAL(1U, (*r)[0].request.id);
  CHECK_EQUAL(2U, (*r)[1].request.id);
  CHECK_EQUAL(4, (*r)[0].line);
  CHECK_EQUAL(6, (*r)[1].line);
}

TEST(TargetsFile, AMalformedStreamNamesTheFileTheLineAndWhatIsWrong) {
  STRCMP_CONTAINS("targets file 'stream.csv' line 1: expected the header", error_of("x,y,z\n0,0,0.75\n").c_str());
  STRCMP_CONTAINS("line 2: expected 8 values", error_of(std::string(kHead) + "0.1,0,0,0.75,0.5,0,0\n").c_str());
  STRCMP_CONTAINS("line 2: expected 8 values", error_of(std::string(kHead) + "0.1,0,0,0.75,0.5,0,0,0,1\n").c_str());
  STRCMP_CONTAINS("trailing comma", error_of(std::string(kHead) + "0.1,0,0,0.75,0.5,0,0,0,\n").c_str());
  STRCMP_CONTAINS("line 3: 'abc' is not a number (z)",
                  error_of(std::string(kHead) + "0.1,0,0,0.75,0.5,0,0,0\n0.2,0,0,abc,0.5,0,0,0\n").c_str());
  STRCMP_CONTAINS("'nan' is not a number (vx)", error_of(std::string(kHead) + "0.1,0,0,0.75,0.5,nan,0,0\n").c_str());
  STRCMP_CONTAINS("t_send must be in [0, 600] s", error_of(std::string(kHead) + "-0.1,0,0,0.75,0.5,0,0,0\n").c_str());
  STRCMP_CONTAINS("t_arrive must be in [0, 600] s", error_of(std::string(kHead) + "0.1,0,0,0.75,1e9,0,0,0\n").c_str());
  STRCMP_CONTAINS("line 3: t_send goes back in time",
                  error_of(std::string(kHead) + "0.2,0,0,0.75,0.5,0,0,0\n0.1,0,0,0.75,0.5,0,0,0\n").c_str());
  STRCMP_CONTAINS("no header", error_of("# only a comment\n").c_str());
  STRCMP_CONTAINS("no targets after the header", error_of(kHead).c_str());
}

TEST(TargetsFile, InputLimitsHold) {
  std::string many(kHead);
  for (std::size_t i = 0; i <= config::kMaxTargets; ++i) many += "0.1,0,0,0.75,0.5,0,0,0\n";
  STRCMP_CONTAINS("more than 10000 targets", error_of(many).c_str());
  const auto dir = config::load_targets_file("/tmp");
  CHECK(!dir.ok());
  STRCMP_CONTAINS("is a directory", dir.error().context.data());
  const auto dev = config::load_targets_file("/dev/zero");
  CHECK(!dev.ok());
  STRCMP_CONTAINS("not a regular file", dev.error().context.data());
  const std::string big = "/tmp/robotenis-targets-big.csv";
  {
    std::ofstream f(big);
    f << kHead << std::string(config::kMaxTargetsFileBytes, '#') << "\n";
  }
  const auto large = config::load_targets_file(big);
  (void)std::remove(big.c_str());
  CHECK(!large.ok());
  STRCMP_CONTAINS("larger than", large.error().context.data());
}
