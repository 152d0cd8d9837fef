// The simulated side of the drives: the software plant and the drives that
// connect it to a controller. One builder for every program that needs a
// simulated robot:
//   SimulatedRobot  in-process, for the lock-step simulation (robotenis sim,
//                   the benchmark, the tests): the plant behind in-process
//                   drives (SimBus::kDirect), or behind the whole CAN stack -
//                   a CiA 402 master, an in-memory bus and three simulated
//                   CiA 402 drives (SimBus::kCan). port() is the controller's
//                   DrivePort.
//   PlantPeer       the plant behind three simulated CiA 402 drives on the
//                   caller's buses (robotenis-plant: one SocketCAN socket per
//                   drive), advancing one control period per SYNC.
// Everything is allocated by the make() functions; nothing afterwards.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <string>

#include "core/status.hpp"
#include "drive/drive_port.hpp"
#include "drivers/can/can_bus.hpp"
#include "drivers/can/memory_bus.hpp"
#include "drivers/canopen/cia402_master.hpp"
#include "host_sim/canopen/simulated_drive_bus.hpp"
#include "host_sim/direct_drives.hpp"
#include "host_sim/plant.hpp"
#include "params/robot_params.hpp"

namespace robotenis::host_sim {

/// How the controller reaches the plant's drives.
enum class SimBus : std::uint8_t {
  kDirect,  // in-process drives (DirectDrives)
  kCan,     // CiA 402 master -> in-memory CAN bus -> three simulated CiA 402 drives
};

/// A fault injected at a given time (SimBus::kCan only): on the bus, in a
/// drive, in its encoder or its power stage, or in the controller's timing.
struct BusFault {
  enum class Kind : std::uint8_t {
    kNone,
    kHeartbeatStop,     // the drive's heartbeats are dropped from `at_s` on
    kTpdoStop,          // the drive's TPDO1 is dropped from `at_s` on
    kEmcy,              // the drive faults: EMCY and Fault state
    kBusOff,            // every controller on the bus goes bus-off
    kCorruptTpdo,       // two consecutive TPDO1 of the drive get a bad DLC (malformed, ignored)
    kDriveFault,        // the drive goes to Fault by itself: statusword only, no EMCY
    kEncoderJump,       // the position the drive reports jumps by kEncoderJumpRad (joint side) and stays off
    kEncoderFrozen,     // the position the drive reports stays at its value of `at_s`
    kTorqueLost,        // the drive stays in Operation enabled but delivers no torque (the arm is free)
    kTorqueSaturated,   // the drive's torque limit falls to kSaturatedTorqueScale of its rating
    kDelayedFrames,     // kDelayedFrameCount consecutive TPDO1 of the drive arrive 1.5 periods late
    kReorderedFrames,   // one TPDO1 of the drive is held back behind the next one
    kSyncJitter,        // SYNCs late by half a period, irregularly, over kJitterWindow cycles (bus-wide)
    kTickOverrun,       // the controller's tick arrives kOverrunPeriods periods late (bus-wide)
    kTargetStreamStop,  // the target mode only: no target of the stream is sent from `at_s` (motion clock) on
  };
  Kind kind = Kind::kNone;
  int axis = 1;       // 1..3
  double at_s = 1.0;  // simulation time of the injection
};

// The sizes of the injected faults (what the fault matrix measures).
inline constexpr double kEncoderJumpRad = 0.05;         // ~2.9 deg, tens of mm at the tool
inline constexpr double kSaturatedTorqueScale = 0.1;    // 15 N m of the reference drive's 150 N m
inline constexpr std::uint32_t kDelayedFrameCount = 5;  // a burst of late feedback
inline constexpr std::uint32_t kJitterWindow = 40;      // SYNC cycles over which SYNCs are late
inline constexpr std::uint64_t kOverrunPeriods = 5;     // how late the controller's tick is

/// One fault kind as the command line and the fault matrix name it.
struct FaultKindInfo {
  BusFault::Kind kind;
  const char* name;            // the --fault word
  bool bus_wide;               // concerns the whole bus, not one drive
  const char* not_applicable;  // nullptr, or why the kind cannot be injected in this build
  const char* description;
};

/// Every kind but kNone, in the order of the enum.
const FaultKindInfo* fault_kinds(std::size_t& count);
/// The entry of `kind` (nullptr for kNone).
const FaultKindInfo* fault_kind_info(BusFault::Kind kind);

/// One of the names of fault_kinds(); a kind that is not applicable is refused with its reason.
Result<BusFault::Kind> parse_bus_fault(const std::string& text);

/// The plant, configured for `params` and `options`, at rest at `start_m`.
Result<std::unique_ptr<Plant>> make_plant(const RobotParams& params, const PlantOptions& options, const Vec3& start_m);

/// What the CAN side of a simulation measured (SimBus::kCan).
struct BusReport {
  double load_percent = 0.0;      // mean share of the bus one operational 1 ms cycle uses
  double load_max_percent = 0.0;  // the busiest operational cycle
  std::uint64_t frames_sent = 0, frames_received = 0, malformed = 0, missed_tpdo = 0, sdo_transfers = 0;
};

class SimulatedRobot {
 public:
  /// The plant at rest at `start_m` behind the drives of `bus`. Over CAN, the
  /// master is configured and the arms are braked until the drives are enabled.
  static Result<std::unique_ptr<SimulatedRobot>> make(const RobotParams& params, const PlantOptions& plant_options,
                                                      const Vec3& start_m, SimBus bus);

  /// The controller's drives.
  DrivePort& port();
  Plant& plant() { return *plant_; }
  const Plant& plant() const { return *plant_; }
  bool over_can() const { return master_ != nullptr; }

  /// Before the controller's tick at `now_us`: the bus's clock.
  void begin_tick(std::uint64_t now_us);
  /// After the controller's tick: this cycle's bus load, once the bus is up.
  void sample_load();
  /// After the controller's tick: the plant integrates one period with the command now due.
  void advance(std::uint64_t now_us);
  /// Injects `fault` now (no effect with SimBus::kDirect, kNone, kTickOverrun
  /// (the simulation's loop delays the tick) and kTargetStreamStop).
  void inject(const BusFault& fault, const RobotParams& params);

  /// The drives' states at the end of a run, e.g. "switch on disabled, fault, operation enabled".
  std::string drive_states() const;

  /// True when every drive is disabled.
  bool all_disabled() const;
  /// The bus figures (all zero with SimBus::kDirect).
  BusReport bus_report() const;

 private:
  SimulatedRobot() = default;
  Result<void> build_can(const RobotParams& params);

  std::unique_ptr<Plant> plant_;
  std::unique_ptr<DirectDrives> direct_;
  std::unique_ptr<can::MemoryBus> memory_bus_;
  can::MemoryBus::Endpoint* master_endpoint_ = nullptr;
  std::unique_ptr<canopen::Cia402Master> master_;
  std::unique_ptr<SimulatedDriveBus> nodes_;
  double load_sum_ = 0.0;
  std::uint64_t load_n_ = 0;
};

/// robotenis-plant's timing of the simulated drives.
struct PlantPeerOptions {
  std::uint64_t quick_stop_time_us = 100000;  // quick stop ramp of a drive
  std::uint64_t sync_timeout_us = 10000;      // a drive without SYNC this long in Operation enabled faults
  bool brakes = false;                        // holding brakes: the arms are held while no drive is enabled
};

class PlantPeer {
 public:
  /// `plant` (from make_plant()) behind three simulated CiA 402 drives, drive i on `buses[i]`.
  static Result<std::unique_ptr<PlantPeer>> make(const RobotParams& params, std::unique_ptr<Plant> plant,
                                                 const std::array<can::CanBus*, kNumArms>& buses,
                                                 const PlantPeerOptions& options);

  /// The drives take their frames and send heartbeats; for every SYNC queued
  /// since the last call, in order: the drives latch that SYNC's command, the
  /// plant integrates one period with it, the drives publish that SYNC's feedback.
  /// @return the periods integrated by this call
  std::uint64_t service(std::uint64_t now_us);

  const Plant& plant() const { return *plant_; }
  const SimulatedDriveBus& drives() const { return *drives_; }
  SimulatedDriveBus& drives() { return *drives_; }  // fault injection (robotenis-plant --inject-*)
  std::uint64_t periods() const { return periods_; }

 private:
  PlantPeer() = default;

  std::unique_ptr<Plant> plant_;
  std::unique_ptr<SimulatedDriveBus> drives_;
  std::uint64_t periods_ = 0;
};

}  // namespace robotenis::host_sim
