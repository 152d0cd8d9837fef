// A simulated CANopen CiA 402 drive in Cyclic Synchronous Velocity mode, on
// one endpoint of a can::CanBus: the other end of the master in
// drivers/canopen/, written independently of it (its own byte handling and
// object dictionary), so that the two check each other.
//
// What it models:
//   NMT      boot-up heartbeat on the first process() -> pre-operational;
//            start / stop / enter pre-operational / reset node / reset
//            communication (node id or 0 = all). Leaving operational while
//            in Operation enabled makes a quick stop.
//   SDO      an expedited server for 0x1000, 0x1001, 0x1017, 0x1400 / 0x1600 /
//            0x1800 / 0x1A00 and subs, 0x6040, 0x6041, 0x6060, 0x6061, 0x6064,
//            0x60C2, 0x60FF, and the parameters 0x6072 (u16), 0x607F, 0x6083,
//            0x6084, 0x6085 (u32; stored, not acted on). Unknown object -> abort 0x06020000, unknown sub
//            -> 0x06090011, read-only -> 0x06010002, wrong size -> 0x06070010,
//            bad value -> 0x06090030, remapping a valid PDO -> 0x08000022,
//            unmappable entry -> 0x06040041. Segmented transfers -> 0x05040001.
//   PDO      RPDO1 and TPDO1 packed by their mapping (CiA 402 defaults after a
//            reset: controlword only / statusword only, transmission type 255);
//            a synchronous RPDO (type 1..240) is applied at the next SYNC, an
//            asynchronous one at once; a synchronous TPDO (type n) is due
//            every n-th SYNC. The simulated drive has no event source, so an
//            asynchronous TPDO (254 / 255) is never sent.
//   CiA 402  the power state machine from the controlword; CSV: at each SYNC
//            the target velocity (0x60FF, counts/s) is latched and converted
//            to joint rad/s through the gear. Quick stop brakes (velocity 0,
//            still powered) for quick_stop_time_us, then Switch on disabled.
//   Faults   inject_fault(code): EMCY (code, error register 0x01) and Fault
//            (or Fault alone, without the EMCY, when asked);
//            the same by itself (0x8130) when SYNC stops in Operation enabled;
//            reaction active -> Fault at the next SYNC; a fault reset (rising
//            edge of controlword bit 7) clears it, with an EMCY 0x0000.
//   Heartbeat every producer period (0x1017) in every NMT state but initialising.
//
// It does not own the plant: velocity_ref_rad_s() and enabled() go to the
// plant's drive input; set_position_counts() takes the measured motor counts
// (64-bit), sent in the TPDO as the 32-bit wrapping position actual.
//
// Each tick, in this order: process(now) (frames, SYNC latching, heartbeat),
// then the owner updates the position, then publish_feedback() sends the
// TPDO due for the SYNC. No allocation anywhere.
#pragma once

#include <array>
#include <cstdint>

#include "drivers/can/can_bus.hpp"
#include "params/robot_params.hpp"

namespace robotenis::host_sim {

enum class SimNmtState : std::uint8_t { kInitialising, kPreOperational, kOperational, kStopped };
enum class SimPowerState : std::uint8_t {
  kNotReadyToSwitchOn,
  kSwitchOnDisabled,
  kReadyToSwitchOn,
  kSwitchedOn,
  kOperationEnabled,
  kQuickStopActive,
  kFaultReactionActive,
  kFault,
};

const char* to_string(SimNmtState s);
const char* to_string(SimPowerState s);

struct SimDriveOptions {
  std::uint8_t node_id = 1;  // 1..127
  DriveParams drive{};
  /// Quick stop active lasts this long, then Switch on disabled. [µs]
  std::uint64_t quick_stop_time_us = 100000;
  /// In Operation enabled, no SYNC for this long is a communication fault:
  /// EMCY 0x8130 and Fault (the drive powers off by itself, as real drives
  /// do when their master falls silent, e.g. bus-off). 0 disables. [µs]
  std::uint64_t sync_timeout_us = 10000;
};

/// One PDO's communication and mapping parameters (0x14xx/0x16xx, 0x18xx/0x1Axx).
struct SimPdo {
  std::uint32_t cob_id = 0;              // sub 1, bit 31 = invalid
  std::uint8_t transmission_type = 255;  // sub 2
  std::uint8_t count = 0;                // mapping sub 0
  std::array<std::uint32_t, 4> map{};    // mapping subs 1..4
};

/// The drive's object dictionary, readable by tests.
struct SimObjects {
  std::uint16_t heartbeat_ms = 0;    // 0x1017
  SimPdo rpdo1;                      // 0x1400 / 0x1600
  SimPdo tpdo1;                      // 0x1800 / 0x1A00
  std::uint16_t controlword = 0;     // 0x6040
  std::int8_t mode = 0;              // 0x6060 (0: no mode)
  std::uint8_t interp_units = 0;     // 0x60C2 sub 1 (0: not set)
  std::int8_t interp_index = 0;      // 0x60C2 sub 2
  std::int32_t target_velocity = 0;  // 0x60FF, counts/s
  std::uint8_t error_register = 0;   // 0x1001
  // Parameters a drive-specific set-up writes (stored and read back, not acted on):
  std::uint16_t max_torque_permille = 1000;   // 0x6072, of the rated torque
  std::uint32_t max_profile_velocity = 0;     // 0x607F
  std::uint32_t profile_acceleration = 0;     // 0x6083
  std::uint32_t profile_deceleration = 0;     // 0x6084
  std::uint32_t quick_stop_deceleration = 0;  // 0x6085
};

struct SimDriveStats {
  std::uint64_t frames_received = 0;
  std::uint64_t malformed = 0;  // wrong DLC, unknown NMT command, ...
  std::uint64_t sdo_requests = 0;
  std::uint64_t sdo_aborts_sent = 0;
  std::uint32_t last_abort_code = 0;
  std::uint64_t rpdo_received = 0;
  std::uint64_t rpdo_length_errors = 0;  // DLC not the mapped length (ignored)
  std::uint64_t syncs = 0;
  std::uint64_t tpdos_sent = 0;
  std::uint64_t heartbeats_sent = 0;
  std::uint64_t emcys_sent = 0;
  std::uint64_t nmt_commands = 0;
  std::uint64_t send_failures = 0;
  std::uint64_t sync_timeouts = 0;  // the communication watchdog tripped
};

class SimulatedCia402Drive {
 public:
  SimulatedCia402Drive(can::CanBus& bus, const SimDriveOptions& options);
  SimulatedCia402Drive(const SimulatedCia402Drive&) = delete;
  SimulatedCia402Drive& operator=(const SimulatedCia402Drive&) = delete;

  /// Boots on the first call; takes every received frame (with `up_to_sync`: up to and
  /// including the next SYNC, the rest left queued); sends the heartbeat when due.
  /// True when it took a SYNC.
  bool process(std::uint64_t now_us, bool up_to_sync = false);
  /// The measured motor position, in counts (64-bit; the TPDO carries it wrapped to 32 bits).
  void set_position_counts(std::int64_t counts) { position_counts_ = counts; }
  /// Sends TPDO1 if a SYNC made it due since the last call.
  void publish_feedback();
  /// A drive fault with this CiA 402 error code (e.g. 0x2310 overcurrent):
  /// Fault reaction active, then Fault; an EMCY is sent unless `with_emcy` is
  /// false (a drive that faults silently: only its statusword tells).
  void inject_fault(std::uint16_t error_code, bool with_emcy = true);

  /// The latched target, joint side; 0 unless in Operation enabled and CSV.
  double velocity_ref_rad_s() const;
  /// Powered: Operation enabled, or braking in Quick stop active.
  bool enabled() const;

  std::uint8_t node_id() const { return options_.node_id; }
  SimNmtState nmt_state() const { return nmt_; }
  SimPowerState power_state() const { return power_; }
  std::uint16_t statusword() const;
  std::int32_t position_actual() const;  // the wrapped value the TPDO carries
  std::int32_t latched_target_counts_s() const { return latched_target_; }
  const SimObjects& objects() const { return od_; }
  const SimDriveStats& stats() const { return stats_; }

 private:
  void boot(std::uint64_t now_us, bool reset_application);
  void reset_communication_objects();
  void handle(const can::Frame& f, std::uint64_t now_us);
  void handle_nmt(const can::Frame& f, std::uint64_t now_us);
  void handle_sync(std::uint64_t now_us);
  void handle_rpdo(const can::Frame& f, std::uint64_t now_us);
  void handle_sdo(const can::Frame& f, std::uint64_t now_us);
  // SDO object access: 0 or an abort code.
  std::uint32_t read_object(std::uint16_t index, std::uint8_t sub, std::uint32_t& value, std::uint8_t& size) const;
  std::uint32_t write_object(std::uint16_t index, std::uint8_t sub, std::uint32_t value, std::uint8_t size,
                             bool size_indicated, std::uint64_t now_us);
  std::uint32_t write_pdo(SimPdo& pdo, bool receive, std::uint16_t index, std::uint8_t sub, std::uint32_t value,
                          std::uint8_t size, bool size_indicated);
  void write_controlword(std::uint16_t cw, std::uint64_t now_us);
  void leave_operational(std::uint64_t now_us);
  void enter_power(SimPowerState s, std::uint64_t now_us);
  void send_frame(const can::Frame& f);
  void send_emcy(std::uint16_t code, std::uint8_t error_register);

  can::CanBus& bus_;
  SimDriveOptions options_;
  double counts_per_rad_ = 1.0;
  bool booted_ = false;
  SimNmtState nmt_ = SimNmtState::kInitialising;
  SimPowerState power_ = SimPowerState::kNotReadyToSwitchOn;
  std::uint64_t power_since_us_ = 0;
  SimObjects od_{};
  bool fault_active_ = false;
  std::uint16_t fault_code_ = 0;
  // RPDO data received, waiting for the SYNC (synchronous RPDO).
  bool rpdo_pending_ = false;
  std::uint16_t pending_controlword_ = 0;
  std::int32_t pending_target_ = 0;
  std::int8_t pending_mode_ = 0;
  bool pending_has_mode_ = false;
  std::int32_t latched_target_ = 0;
  std::uint32_t sync_count_ = 0;
  bool tpdo_due_ = false;
  std::int64_t position_counts_ = 0;
  std::uint64_t last_heartbeat_us_ = 0;
  std::uint64_t last_sync_us_ = 0;  // last SYNC, or entry into Operation enabled
  SimDriveStats stats_{};
};

}  // namespace robotenis::host_sim
