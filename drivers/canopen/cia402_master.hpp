// The CANopen CiA 402 master of the drive bus (SPEC section 8): the
// controller's DrivePort on a CAN bus with three drives in Cyclic Synchronous
// Velocity mode. The controller is the SYNC producer, once a tick.
//
// One tick (the DrivePort contract: read first, write last):
//   read(now)   drains the bus without blocking: TPDO1 of every drive (sent at
//               the previous SYNC), heartbeats, EMCYs, SDO responses; updates
//               the feedback (fresh only when this cycle's TPDO arrived; a
//               missing one is counted, and the controller's Supervisor, which
//               owns the feedback-loss threshold, decides when it is too many)
//               and the supervision of the bus (heartbeat, EMCY, bus-off).
//   write(now)  advances start-up (NMT, SDO configuration) and each drive's
//               power state machine toward cmd.enable, then sends the frames in
//               this order: SDO / NMT, RPDO1 of drives 1, 2, 3, SYNC. The drives
//               latch the RPDO (synchronous, type 1) at that SYNC, and answer
//               it with TPDO1, which the next read() takes.
//
// Start-up, per node, in the first cycles after configure():
//   NMT reset communication (all nodes) -> wait for the boot-up ->
//   19 expedited SDO transfers, one per cycle: 0x6060 = 9 (CSV), 0x60C2 =
//   (1, -3) (1 ms), RPDO1 0x1400/0x1600 and TPDO1 0x1800/0x1A00 remapped by the
//   standard sequence (invalidate the COB-ID, type 1, count 0, entries, count,
//   valid COB-ID), 0x1017 = heartbeat producer time, then the drive-specific
//   writes of MasterOptions::setup (each with its read-back when asked; none
//   by default), then read back 0x6061 ->
//   NMT start -> the first TPDO1 -> operational. With the simulated drives, in
//   lock step, every drive reports Operation enabled at the read of tick 24 when
//   enable is asked from tick 0 (1 boot + 19 SDO + 1 start + 3 power steps).
//
// Faults (AxisFeedback::fault), latched: the first one stays until the
// command's enable rises again (false -> true), or for as long as the command
// asks for a fault reset (DriveCommand::fault_reset, with enable false); both
// send a drive in Fault the fault reset (controlword bit 7, a rising edge every
// second cycle until it leaves Fault) and restart a failed configuration. A
// bus-off is acknowledged only once the bus is back (the CAN layer's restart). A latched fault blocks new
// enabling; a drive already in Operation enabled follows cmd.enable, so that the
// controller's own controlled stop still acts on it.
//   kBusOff          the bus's error_state() is bus-off (overrides the others)
//   kHeartbeatLost   no heartbeat for heartbeat_timeout_us, or an unexpected boot-up
//   kDriveFault      an EMCY with a non-zero code (error_code), or the statusword in
//                    Fault / Fault reaction active
//   kConfiguration   an SDO transfer aborted (NodeStatus::last_abort_code), timed out
//                    after its retries, or a read-back did not match; or, after the
//                    NMT start, no TPDO1 within start_timeout_us (MasterStats::start_timeouts)
// The master never declares kFeedbackLost: a missing TPDO1 is `fresh = false`
// (counted in NodeStatus::missed_in_row and MasterStats::missed_tpdo).
//
// Nothing allocates: all state is fixed-size members. No exceptions, no OS.
#pragma once

#include <array>
#include <cstdint>

#include "core/status.hpp"
#include "drive/drive_port.hpp"
#include "drivers/can/can_bus.hpp"
#include "drivers/canopen/codec.hpp"
#include "drivers/canopen/drive_setup.hpp"
#include "drivers/canopen/sdo_client.hpp"
#include "drivers/canopen/units.hpp"
#include "params/robot_params.hpp"

namespace robotenis::canopen {

/// The master's defaults: a heartbeat every 10 ms; 20 ms for an SDO answer
/// (a drive answers within a few ms); 100 ms for a boot-up and for the first
/// TPDO after NMT start.
inline constexpr std::uint16_t kDefaultHeartbeatProducer_ms = 10;
inline constexpr std::uint64_t kDefaultSdoTimeout_us = 20000;
inline constexpr std::uint64_t kDefaultBootTimeout_us = 100000;
inline constexpr std::uint64_t kDefaultStartTimeout_us = 100000;

struct MasterOptions {
  /// Heartbeat producer time written to each drive's 0x1017. [ms] 1..65535
  std::uint16_t heartbeat_producer_ms = kDefaultHeartbeatProducer_ms;
  /// Heartbeat consumer timeout. [µs] 0: 3 x the producer time.
  std::uint64_t heartbeat_timeout_us = 0;
  /// Time an SDO transfer may wait for its response. [µs] > 0
  std::uint64_t sdo_timeout_us = kDefaultSdoTimeout_us;
  /// Times a timed-out SDO transfer is sent again before the node fails.
  std::uint8_t sdo_retries = 2;
  /// Send NMT reset communication to all nodes at start and wait for their boot-up.
  bool reset_nodes_on_start = true;
  /// Waiting for a boot-up longer than this starts the configuration anyway
  /// (a node that is not there then fails by SDO timeout). [µs]
  std::uint64_t boot_timeout_us = kDefaultBootTimeout_us;
  /// After NMT start, the first TPDO1 must arrive within this, or the node's
  /// configuration has failed (kConfiguration). [µs] > 0
  std::uint64_t start_timeout_us = kDefaultStartTimeout_us;
  /// Frames read() takes from the bus at most in one call (bounds its time).
  std::uint32_t max_frames_per_read = 64;
  /// The drive-specific SDO writes (drive_setup.hpp), after the master's own
  /// set-up; each one read back and compared when it asks for it.
  DriveSetup setup{};
};

/// Where a node is in its life cycle, as the master drives it.
enum class NodePhase : std::uint8_t {
  kUnconfigured,  // configure() done, nothing sent yet
  kWaitBoot,      // NMT reset sent, waiting for the boot-up
  kConfiguring,   // SDO configuration running
  kStarting,      // NMT start sent, waiting for the first TPDO1
  kOperational,   // cyclic PDO exchange
  kFailed,        // configuration failed (kConfiguration); retried on an enable edge
  kStopped,       // shutdown() sent NMT stop
};

const char* to_string(NodePhase p);

/// What the master knows of one drive (axis i = node_ids[i]).
struct NodeStatus {
  std::uint8_t node_id = 0;
  NodePhase phase = NodePhase::kUnconfigured;
  NmtState nmt = NmtState::kBootUp;  // from the last heartbeat
  bool heartbeat_seen = false;
  PowerState power = PowerState::kUnknown;  // from the last statusword
  std::uint16_t statusword = 0;
  std::uint16_t controlword = 0;              // last sent
  std::int32_t target_velocity_counts_s = 0;  // last sent
  std::int64_t position_counts = 0;           // unwrapped, 64-bit
  std::uint8_t config_step = 0;               // SDO transfers confirmed
  std::uint8_t config_steps = 0;              // of this many
  std::uint32_t last_abort_code = 0;          // SDO abort code of a failed configuration
  std::uint16_t last_emcy_code = 0;
  std::uint32_t missed_in_row = 0;  // consecutive cycles without TPDO1
  DriveFault fault = DriveFault::kNone;
  std::uint16_t error_code = 0;
};

/// Counters, for telemetry. Hot-path failures are counted, never asserted.
struct MasterStats {
  std::uint64_t cycles = 0;  // write() calls that ran a cycle
  std::uint64_t frames_received = 0;
  std::uint64_t frames_sent = 0;
  std::uint64_t malformed_frames = 0;   // wrong DLC, unknown command, ... (ignored)
  std::uint64_t unexpected_frames = 0;  // well formed but not expected now (ignored)
  std::uint64_t tx_failed = 0;          // sends the bus refused (queue full, bus-off)
  std::uint64_t sdo_transfers = 0;      // confirmed
  std::uint64_t sdo_timeouts = 0;
  std::uint64_t sdo_aborts = 0;      // aborted by a server
  std::uint64_t sdo_unexpected = 0;  // responses that answered no transfer
  std::uint64_t missed_tpdo = 0;     // axis-cycles without TPDO1 while operational
  std::uint64_t start_timeouts = 0;  // nodes started that sent no TPDO1 in time
  std::uint64_t emcy_received = 0;   // every EMCY, error resets (code 0) included
  std::uint64_t emcy_faults = 0;     // of them, those reporting a fault (code not 0)
  std::uint64_t heartbeats_received = 0;
  std::uint64_t unexpected_bootups = 0;  // a node restarted while configured
  std::uint64_t heartbeat_timeouts = 0;
  std::uint64_t bus_off_cycles = 0;
  std::uint64_t fault_reset_cycles = 0;  // cycles run with DriveCommand::fault_reset set
  std::uint64_t fault_resets_sent = 0;   // controlwords with bit 7 set (each a rising edge)
  // Bus load of one cycle: the frames this master received in read() (the
  // drives' answers to the previous SYNC) and sent in write().
  std::uint32_t last_cycle_frames = 0;
  std::uint64_t last_cycle_bits = 0;
  double last_cycle_load = 0.0;       // share of bitrate x period
  double max_cycle_load = 0.0;        // over all cycles since configure()
  double max_operational_load = 0.0;  // over the cycles with every node operational
};

class Cia402Master final : public DrivePort {
 public:
  explicit Cia402Master(can::CanBus& bus) : bus_(*this, bus) {}
  Cia402Master(const Cia402Master&) = delete;
  Cia402Master& operator=(const Cia402Master&) = delete;

  /// Takes the robot's drive and bus parameters and the options; resets all
  /// state. The next write() starts the bring-up.
  /// The parameters are checked by validate(RobotParams) (whose error is
  /// returned as it is), then what only the master needs: the period as 0x60C2
  /// can carry it, and the options.
  /// @retval kOk               ready
  /// @retval kInvalidArgument  `what` names the bad parameter or option
  Result<void> configure(const RobotParams& params, const MasterOptions& options = MasterOptions{});

  /// For shutdown: every drive that is started gets controlword quick stop
  /// (when in Operation enabled) or disable voltage, target 0, then a SYNC so
  /// that they latch it, then NMT stop to all nodes. Later reads report no
  /// feedback; later writes send nothing.
  /// @retval kOk / kNotReady (not configured) / the bus's error (bus-off, queue full)
  Status shutdown(std::uint64_t now_us);

  /// True when every node is operational (cyclic PDOs running).
  bool operational() const;
  const NodeStatus& node(int axis) const { return nodes_[static_cast<std::size_t>(axis)].status; }
  const MasterStats& stats() const { return stats_; }
  const MasterOptions& options() const { return options_; }
  /// The heartbeat timeout in force since configure(): MasterOptions' or, when 0 there, three of
  /// the drives' producer periods.
  std::uint64_t heartbeat_timeout_us() const { return heartbeat_timeout_us_; }
  const CountConverter& units() const { return units_; }

 private:
  // Every frame goes through this wrapper, which counts the bits of what was
  // accepted for the bus load.
  class CountingBus final : public can::CanBus {
   public:
    CountingBus(Cia402Master& owner, can::CanBus& bus) : owner_(owner), bus_(bus) {}
    can::CanBus& inner() { return bus_; }

   private:
    Status DoSend(const can::Frame& frame) override;
    Status DoReceive(can::Frame& out) override { return bus_.receive(out); }
    can::ErrorState DoErrorState() const override { return bus_.error_state(); }
    const can::BusCounters& DoCounters() const override { return bus_.counters(); }
    Cia402Master& owner_;
    can::CanBus& bus_;
  };

  struct ConfigStep {
    bool upload = false;
    std::uint16_t index = 0;
    std::uint8_t subindex = 0;
    std::uint32_t value = 0;  // download: written; upload: expected
    std::uint8_t size = 1;
  };
  static constexpr std::size_t kOwnSteps = 19;  // the master's own set-up, its read-back included
  static constexpr std::size_t kMaxSteps = kOwnSteps + 2 * kMaxSetupWrites;

  struct Node {
    NodeStatus status;
    SdoClient sdo;
    PositionUnwrapper unwrap;
    std::array<ConfigStep, kMaxSteps> steps{};
    std::uint8_t retries_left = 0;
    std::uint64_t phase_since_us = 0;
    bool booted = false;  // boot-up seen while waiting for it
    bool tpdo_this_cycle = false;
    bool heartbeat_supervised = false;
    std::uint64_t last_heartbeat_us = 0;
    std::uint16_t emcy_pending_code = 0;  // a non-zero EMCY seen in this read
    bool emcy_pending = false;
  };

  Status DoRead(std::uint64_t now_us, DriveFeedback& out) override;
  Status DoWrite(std::uint64_t now_us, const DriveCommand& cmd) override;

  Result<void> choose_interpolation_period(double period_s);
  /// The heartbeat consumer timeout the options give [µs], or why they are wrong.
  static Result<std::uint64_t> check_options(const MasterOptions& options);

  // read(): take the frames, supervise each node, report its feedback.
  void take_frames(std::uint64_t now_us);
  void handle(const can::Frame& f, std::uint64_t now_us);
  void on_tpdo1(const can::Frame& f, Node* n);
  void on_heartbeat(const can::Frame& f, Node* n, std::uint64_t now_us);
  void on_bootup(Node& n, std::uint64_t now_us);
  void on_emcy(const can::Frame& f, Node* n);
  void on_sdo_response(const can::Frame& f, Node* n);
  void supervise(Node& n, std::uint64_t now_us);
  void report(const Node& n, bool bus_off, AxisFeedback& a) const;
  Node* node_of(std::uint8_t node_id);

  // write(): faults acknowledged on an enable edge, start-up, cyclic frames.
  void acknowledge_faults(std::uint64_t now_us, bool bus_off);
  Status start_bus(std::uint64_t now_us);
  void advance_start_up(std::uint64_t now_us);
  Status send_cyclic(const DriveCommand& cmd);

  void latch(Node& n, DriveFault fault, std::uint16_t error_code);
  void build_steps(Node& n);
  void enter(Node& n, NodePhase phase, std::uint64_t now_us);
  void fail_configuration(Node& n, std::uint32_t abort_code);
  void restart_configuration(Node& n, std::uint64_t now_us);
  void advance_configuration(Node& n, std::uint64_t now_us);
  Status send_step(Node& n, std::uint64_t now_us);
  std::uint16_t next_controlword(const Node& n, const DriveCommand& cmd) const;
  Status send(const can::Frame& f);
  void close_cycle();

  CountingBus bus_;
  RobotParams params_{};
  MasterOptions options_{};
  CountConverter units_{};
  std::uint64_t heartbeat_timeout_us_ = 0;  // set by configure()
  bool configured_ = false;
  bool started_ = false;  // the first write() ran
  bool stopped_ = false;  // shutdown() ran
  bool last_enable_ = false;
  bool sync_sent_ = false;         // the previous write() put a SYNC on the bus
  std::uint8_t interp_units_ = 1;  // 0x60C2, set by configure()
  std::int8_t interp_index_ = 0;
  std::array<Node, kNumArms> nodes_{};
  MasterStats stats_{};
  std::uint32_t cycle_frames_ = 0;
  std::uint64_t cycle_bits_ = 0;
};

}  // namespace robotenis::canopen
