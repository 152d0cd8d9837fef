// Recovery after a fault stop, without a restart: the whole drive stack in lock
// step (controller -> CiA 402 master -> in-memory CAN bus -> three simulated
// CiA 402 drives -> plant, the same peer robotenis-plant runs on SocketCAN).
// A fault stops the robot; a reset clears the drives' faults (controlword bit 7)
// and flies the motion again; what cannot be cleared is refused with a reason.
// The end of each flight is checked on the plant's own state (where the
// platform really is), not on the controller's view of it.
#include <array>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <memory>
#include <vector>

#include "config/motion_file.hpp"
#include "controller/controller.hpp"
#include "drivers/can/memory_bus.hpp"
#include "drivers/canopen/cia402_master.hpp"
#include "drivers/canopen/codec.hpp"
#include "host_sim/drive_side.hpp"
#include "scheduler/clock.hpp"
#include "support/alloc_counter.hpp"
#include "system/controller_stack.hpp"

#include <CppUTest/TestHarness.h>

using namespace robotenis;

namespace {

struct TableTennis {
  Motion motion;
  bool ok = false;
  TableTennis() {
    const Result<std::vector<Vec3>> w = config::load_waypoints("");
    ok = w.ok() && motion.build(w->data(), static_cast<int>(w->size()), 4.0, 98.1).ok();
  }
};
const TableTennis kTableTennis;

constexpr std::uint16_t kOverCurrent = 0x2310;
// The plant's platform at the end of a flown motion: within this of the motion's
// last point (the controller holds it; tracking at rest is a few encoder counts).
constexpr double kEndToleranceM = 0.001;

host_sim::PlantPeerOptions peer_options() {
  host_sim::PlantPeerOptions o;
  o.brakes = true;  // the arms are held while no drive is enabled
  return o;
}

/// The firmware's stack and robotenis-plant's peer on one in-memory bus.
class Bench {
 public:
  explicit Bench(std::uint64_t bus_off_recovery_us = 0) {
    CHECK(kTableTennis.ok);
    bus_ = std::make_unique<can::MemoryBus>(can::kMaxRxFrames);
    bus_->set_bus_off_recovery_us(bus_off_recovery_us);
    master_ep_ = &bus_->attach();
    std::array<can::CanBus*, kNumArms> drive_buses{};
    for (auto& b : drive_buses) b = &bus_->attach();
    master_ = std::make_unique<canopen::Cia402Master>(*master_ep_);
    CHECK(master_->configure(params_).ok());
    const Vec3 start = kTableTennis.motion.segment(0).start();
    host_sim::PlantOptions plant_options;
    plant_options.brakes = true;  // the robot's holding brakes, as in every simulated robot
    Result<std::unique_ptr<host_sim::Plant>> plant = host_sim::make_plant(params_, plant_options, start);
    CHECK(plant.ok());
    Result<std::unique_ptr<host_sim::PlantPeer>> peer =
        host_sim::PlantPeer::make(params_, std::move(*plant), drive_buses, peer_options());
    CHECK(peer.ok());
    peer_ = std::move(*peer);
    stack_ = std::make_unique<ControllerStack>();
    CHECK(stack_->assemble(params_, ControllerConfig{}, *master_, clock_).ok());
    CHECK(stack_->load_motion(kTableTennis.motion).ok());
    CHECK(stack_->start().ok());
  }

  /// One tick of the firmware; the plant's process answers it at once, or (`answer` false) not
  /// yet: stalled, it takes the queued SYNCs on a later tick, as a starved process does.
  void step(bool answer = true) {
    const std::uint64_t t_us = tick_ * period_us();
    bus_->set_time_us(t_us);
    clock_.set_ns(t_us * 1000U);
    (void)stack_->tick();
    if (answer) peer_->service(t_us);
    ++tick_;
  }
  const host_sim::PlantPeer& peer() const { return *peer_; }
  const RobotParams& params() const { return params_; }
  /// Runs until `done` (at most `max_ticks`); true if it came.
  template <typename F>
  bool run_until(F done, std::uint64_t max_ticks) {
    for (std::uint64_t i = 0; i < max_ticks; ++i) {
      if (done()) return true;
      step();
    }
    return done();
  }
  bool run_to(SequencerMode m, std::uint64_t max_ticks) {
    return run_until([&] { return controller().mode() == m; }, max_ticks);
  }

  Controller& controller() { return stack_->controller(); }
  host_sim::SimulatedCia402Drive& drive(int axis) { return peer_->drives().node(axis); }
  const host_sim::PlantTruth& truth() const { return peer_->plant().truth(); }
  can::MemoryBus& bus() { return *bus_; }
  can::MemoryBus::Endpoint& master_endpoint() { return *master_ep_; }
  const canopen::Cia402Master& master() const { return *master_; }
  std::uint64_t tick() const { return tick_; }
  bool all_drives_disabled() {
    for (int i = 0; i < kNumArms; ++i) {
      if (drive(i).enabled()) return false;
    }
    return true;
  }
  double distance_to_end_m() const {
    const Motion& m = kTableTennis.motion;
    return (truth().p_m - m.segment(m.segment_count() - 1).end()).norm();
  }

 private:
  std::uint64_t period_us() const { return static_cast<std::uint64_t>(std::llround(params_.control_period_s * 1e6)); }

  RobotParams params_{};
  std::unique_ptr<can::MemoryBus> bus_;
  can::MemoryBus::Endpoint* master_ep_ = nullptr;
  std::unique_ptr<canopen::Cia402Master> master_;
  std::unique_ptr<host_sim::PlantPeer> peer_;
  SimulatedClock clock_;
  std::unique_ptr<ControllerStack> stack_;
  std::uint64_t tick_ = 0;
};

constexpr std::uint64_t kTicks = 20000;  // 20 s of robot time: far more than any step below needs

/// Mid-motion (a quarter of the way along): where a fault hurts most.
bool run_into_motion(Bench& b) {
  const double at = 0.25 * kTableTennis.motion.duration_s();
  return b.run_until(
      [&] { return b.controller().mode() == SequencerMode::kMotion && b.controller().telemetry().motion_time_s > at; },
      kTicks);
}

bool contains(const Error& e, const char* text) { return std::strstr(e.context.data(), text) != nullptr; }

}  // namespace

TEST_GROUP(Recovery){};

TEST(Recovery, DriveFaultStopResetAndFlyAgain) {
  Bench b;
  CHECK(run_into_motion(b));
  b.drive(1).inject_fault(kOverCurrent);  // drive 2: EMCY and Fault
  CHECK(b.run_to(SequencerMode::kStopped, kTicks));
  CHECK(b.controller().telemetry().stop_reason == StopReason::kDriveFault);
  CHECK_EQUAL(2, b.controller().telemetry().stop_arm);
  CHECK(b.drive(1).power_state() == host_sim::SimPowerState::kFault);
  CHECK(b.all_drives_disabled());
  CHECK(b.distance_to_end_m() > 0.01);  // stopped well before the end

  const std::uint64_t sent_before = b.master().stats().fault_resets_sent;
  const Result<void> r = b.controller().reset();
  CHECK_TEXT(r.ok(), r.error().context.data());
  CHECK(b.controller().reset_report().state == ResetState::kResetting);
  // The drive leaves Fault on the controlword's bit 7, then all three are enabled again.
  CHECK(b.run_until([&] { return b.controller().reset_report().state != ResetState::kResetting; }, kTicks));
  CHECK(b.controller().reset_report().state == ResetState::kRecovered);
  CHECK(b.master().stats().fault_resets_sent > sent_before);
  CHECK(b.drive(1).power_state() != host_sim::SimPowerState::kFault);
  CHECK(b.run_to(SequencerMode::kApproach, kTicks));
  for (int i = 0; i < kNumArms; ++i) CHECK(b.drive(i).enabled());
  // The whole motion again, from its start, to its end.
  CHECK(b.run_to(SequencerMode::kMotion, kTicks));
  CHECK(b.run_to(SequencerMode::kDone, kTicks));
  CHECK(b.controller().telemetry().stop_reason == StopReason::kNone);
  CHECK(b.distance_to_end_m() < kEndToleranceM);
  CHECK_EQUAL(1U, b.controller().reset_report().resets);
}

TEST(Recovery, RefusedWhileMovingAndTheMotionGoesOn) {
  Bench b;
  CHECK(run_into_motion(b));
  const Result<void> r = b.controller().reset();
  CHECK_FALSE(r.ok());
  CHECK(r.error().code == Status::kNotReady);
  CHECK_TEXT(contains(r.error(), "not stopped"), r.error().context.data());
  CHECK(b.controller().reset_report().state == ResetState::kNone);
  CHECK(b.run_to(SequencerMode::kDone, kTicks));
  CHECK(b.distance_to_end_m() < kEndToleranceM);
}

TEST(Recovery, RefusedDuringTheStop) {
  Bench b;
  CHECK(run_into_motion(b));
  b.drive(0).inject_fault(kOverCurrent);
  CHECK(b.run_to(SequencerMode::kStopping, kTicks));
  const Result<void> r = b.controller().reset();
  CHECK_FALSE(r.ok());
  CHECK_TEXT(contains(r.error(), "not stopped"), r.error().context.data());
  CHECK(b.run_to(SequencerMode::kStopped, kTicks));
  CHECK(b.controller().reset().ok());
  CHECK(b.run_to(SequencerMode::kDone, kTicks));
  CHECK(b.distance_to_end_m() < kEndToleranceM);
}

TEST(Recovery, AFaultThatStaysEndsTheResetStoppedAndDisabled) {
  Bench b;
  CHECK(run_into_motion(b));
  // Drive 3's heartbeats are lost from now on; its PDOs still come.
  can::FaultRule rule;
  rule.id = canopen::kCobHeartbeatBase + RobotParams{}.can.node_ids[2];
  rule.mask = 0x7FF;
  CHECK(b.bus().add_fault(rule) == Status::kOk);
  CHECK(b.run_to(SequencerMode::kStopped, kTicks));
  CHECK(b.controller().telemetry().stop_reason == StopReason::kHeartbeatLost);
  CHECK(b.controller().reset().ok());
  // No drive is enabled at any tick of the reset, nor after it failed.
  bool any_enabled = false;
  CHECK(b.run_until(
      [&] {
        any_enabled = any_enabled || !b.all_drives_disabled();
        return b.controller().reset_report().state != ResetState::kResetting;
      },
      kTicks));
  const ResetReport& rep = b.controller().reset_report();
  CHECK(rep.state == ResetState::kFailed);
  CHECK_EQUAL(3, rep.arm);
  CHECK(rep.fault == DriveFault::kHeartbeatLost);
  // It gave up after the reset's time, and nothing moved or was enabled meanwhile.
  CHECK_EQUAL(static_cast<std::uint32_t>(kResetTimeout_s / RobotParams{}.control_period_s), rep.ticks);
  CHECK(b.controller().mode() == SequencerMode::kStopped);
  for (int i = 0; i < 200; ++i) {
    b.step();
    any_enabled = any_enabled || !b.all_drives_disabled();
  }
  CHECK_FALSE(any_enabled);
  CHECK(b.controller().mode() == SequencerMode::kStopped);
}

TEST(Recovery, BusOffRefusedWhileOffRecoveredAfterTheRecoveryTime) {
  constexpr std::uint64_t kRecoveryUs = 200000;  // 200 ms, e.g. a kernel's restart-ms of 200
  Bench b(kRecoveryUs);
  CHECK(run_into_motion(b));
  b.bus().force_bus_off(b.master_endpoint(), true);
  const std::uint64_t off_at = b.tick();
  CHECK(b.run_to(SequencerMode::kStopped, kTicks));
  CHECK(b.controller().telemetry().stop_reason == StopReason::kBusOff);
  // Still off (the stop took less than the recovery time): nothing from the
  // drives for longer than the feedback-loss threshold, nothing to reset yet.
  CHECK(b.tick() - off_at < kRecoveryUs / 1000U - 10U);
  CHECK(b.tick() - off_at > ControllerConfig{}.supervision.feedback_timeout_ticks);
  const Result<void> refused = b.controller().reset();
  CHECK_FALSE(refused.ok());
  CHECK(refused.error().code == Status::kUnavailable);
  CHECK_TEXT(contains(refused.error(), "bus off"), refused.error().context.data());
  CHECK(b.controller().reset_report().state == ResetState::kNone);
  // The controller restarts after the recovery time; the drives, which lost
  // their SYNC, went to Fault by themselves meanwhile: the reset clears that too.
  CHECK(b.run_until([&] { return b.master_endpoint().error_state() == can::ErrorState::kErrorActive; }, kTicks));
  CHECK_EQUAL(1U, b.bus().bus_off_recoveries());
  CHECK(b.run_until([&] { return b.controller().reset().ok(); }, 1000));
  CHECK(b.run_to(SequencerMode::kDone, kTicks));
  CHECK_EQUAL(1U, b.controller().reset_report().resets);
  CHECK(b.distance_to_end_m() < kEndToleranceM);
}

TEST(Recovery, ResetAfterACompletedMotionFliesItAgain) {
  Bench b;
  CHECK(b.run_to(SequencerMode::kDone, kTicks));
  b.controller().request_stop(StopReason::kFinished);
  CHECK(b.run_to(SequencerMode::kStopped, kTicks));
  for (int round = 1; round <= 2; ++round) {
    CHECK(b.controller().reset().ok());
    CHECK(b.run_to(SequencerMode::kMotion, kTicks));
    CHECK(b.run_to(SequencerMode::kDone, kTicks));
    CHECK(b.distance_to_end_m() < kEndToleranceM);
    b.controller().request_stop(StopReason::kFinished);
    CHECK(b.run_to(SequencerMode::kStopped, kTicks));
  }
  CHECK_EQUAL(2U, b.controller().reset_report().resets);
}

TEST(Recovery, TheStopTheResetAndTheNextFlightAllocateNothing) {
  Bench b;
  CHECK(run_into_motion(b));
  // From the fault to the end of the next flight, every tick of the controller,
  // the master, the bus and the simulated drives, and the reset itself.
  test::AllocCounter::arm();
  b.drive(2).inject_fault(kOverCurrent);
  const bool stopped = b.run_to(SequencerMode::kStopped, kTicks);
  const bool reset = b.controller().reset().ok();
  const bool done = b.run_to(SequencerMode::kDone, kTicks);
  test::AllocCounter::disarm();
  CHECK(stopped);
  CHECK(reset);
  CHECK(done);
  CHECK_EQUAL(1U, b.controller().reset_report().resets);
  CHECK_EQUAL(0U, test::AllocCounter::count());
}

// A stalled plant process takes the SYNCs queued meanwhile one by one: a period and a TPDO for
// each, as drives that latch every RPDO at its own SYNC (not one period for all of them).
TEST(Recovery, AStalledPlantIntegratesAndAnswersEveryQueuedSync) {
  Bench b;
  CHECK(run_into_motion(b));
  const std::uint64_t periods = b.peer().periods();
  const std::uint64_t tpdos = b.drive(0).stats().tpdos_sent;
  const double t0 = b.truth().time_s;
  for (int i = 0; i < 5; ++i) b.step(false);
  CHECK_EQUAL(periods, b.peer().periods());
  b.step(true);  // the five queued SYNCs and this tick's
  CHECK_EQUAL(periods + 6U, b.peer().periods());
  CHECK_EQUAL(tpdos + 6U, b.drive(0).stats().tpdos_sent);
  DOUBLES_EQUAL(t0 + 6.0 * b.params().control_period_s, b.truth().time_s, 1e-9);
}

struct BurstRun {
  double alpha_lo_rad = 1e9;
  double alpha_hi_rad = -1e9;
  std::uint64_t completed = 0;  // flights to the motion's end
  std::uint64_t stops = 0;      // stops for any other reason, each then reset
};

/// `ticks` of the firmware with its plant stalled now and then: on a tick with probability 1/`every`,
/// no answer for 1..`max_stall` ticks, then all that was queued at once. Every stop is reset at once.
BurstRun fly_with_bursts(std::uint64_t ticks, std::uint32_t every, std::uint32_t max_stall) {
  Bench b;
  BurstRun r;
  std::uint32_t seed = 12345U;
  auto next = [&seed] {
    seed = seed * 1664525U + 1013904223U;
    return seed >> 8;
  };
  std::uint32_t stall = 0;
  for (std::uint64_t i = 0; i < ticks; ++i) {
    const bool answer = stall == 0;
    if (stall > 0) {
      --stall;
    } else if (next() % every == 0U) {
      stall = 1U + next() % max_stall;
    }
    b.step(answer);
    for (const double a : b.truth().alpha_rad) {
      r.alpha_lo_rad = std::fmin(r.alpha_lo_rad, a);
      r.alpha_hi_rad = std::fmax(r.alpha_hi_rad, a);
    }
    Controller& c = b.controller();
    if (c.mode() == SequencerMode::kDone) {
      ++r.completed;
      c.request_stop(StopReason::kFinished);
    }
    if (c.mode() == SequencerMode::kStopped && c.reset_report().state != ResetState::kResetting) {
      if (c.telemetry().stop_reason != StopReason::kFinished) ++r.stops;
      (void)c.reset();
    }
  }
  return r;
}

// A plant process starved of CPU (robotenis-plant in a loaded VM) answers in bursts: no frame
// for some periods, then every queued SYNC at once. Each SYNC is still one period with its own
// command and its own TPDO; whatever the controller then decides (fly, or stop for a late
// heartbeat or missing feedback, and be reset), the arms stay within their joint range.
TEST(Recovery, APlantAnsweringInBurstsKeepsTheArmsInTheirRange) {
  const RobotParams params{};
  // {1/every, longest stall [periods], ticks}: the harshest the longest (the arms' slow sink under
  // its stops and resets, before a disabled drive held its arm until the brake bit, passed the
  // joint limit after 38 s).
  const std::uint32_t regimes[][3] = {{200, 5, 20000}, {100, 10, 20000}, {40, 30, 60000}};
  for (const auto& g : regimes) {
    const BurstRun r = fly_with_bursts(g[2], g[0], g[1]);
    std::printf("\n  bursts 1/%u up to %u: alpha %.3f..%.3f rad, %llu completed, %llu stopped", g[0], g[1],
                r.alpha_lo_rad, r.alpha_hi_rad, static_cast<unsigned long long>(r.completed),
                static_cast<unsigned long long>(r.stops));
    CHECK(r.alpha_lo_rad > params.limits.joint_min_rad);
    CHECK(r.alpha_hi_rad < params.limits.joint_max_rad);
  }
}
