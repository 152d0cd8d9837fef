// An in-process CAN bus: several endpoints in one process, each a CanBus.
// A frame sent by one endpoint reaches every other endpoint (never its sender,
// like a bus without loopback), stamped with the bus time. The bus never reads
// a clock: time comes in through set_time_us(), so every run is deterministic.
//
// All memory (the endpoints and their receive queues, the queue of delayed
// frames, the fault rules) is inside the MemoryBus object, sized by the limits
// below: nothing is ever allocated, so that the bus can run on a
// microcontroller too (static storage; about 66 KB with these limits).
//
// Faults are injected by rules that match frames by id and mask and drop,
// delay or corrupt them; any endpoint, or all of them, can be forced bus-off.
//
//   MemoryBus bus(64);
//   CanBus& controller = bus.attach();
//   CanBus& drive = bus.attach();
//   bus.set_time_us(1000);
//   (void)controller.send(frame);   // drive.receive() now yields it, stamped 1000
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>

#include "drivers/can/can_bus.hpp"
#include "drivers/can/ring_buffer.hpp"

namespace robotenis::can {

/// The largest value of the 4-bit DLC field (above 8: not a valid classic frame).
inline constexpr std::uint8_t kMaxDlcCode = 15;

/// What a fault rule does to the frames it acts on.
enum class FaultAction : std::uint8_t {
  kDrop,         // the frame reaches no endpoint
  kDelay,        // the frame arrives when the bus time reaches send time + delay_us
  kCorruptData,  // data bits set in data_xor are flipped
  kCorruptDlc,   // the frame arrives with dlc = bad_dlc (above 8: receivers count it malformed)
};

/// Which identifier format a rule matches.
enum class FrameFormat : std::uint8_t { kAny, kStandard, kExtended };

/// A fault rule. It matches frames with (frame.id & mask) == (id & mask) in the
/// given format; among the matching frames it acts on the `first`-th (1-based)
/// and the `count` - 1 that follow it, or on all from the `first`-th on when
/// count is 0. "Only the 3rd SYNC": first = 3, count = 1; "the next 5 frames":
/// first = 1, count = 5; "always": first = 1, count = 0.
struct FaultRule {
  std::uint32_t id = 0;
  std::uint32_t mask = 0;  // 0: every id
  FrameFormat format = FrameFormat::kAny;
  FaultAction action = FaultAction::kDrop;
  std::uint32_t first = 1;
  std::uint32_t count = 0;
  std::uint64_t delay_us = 0;                          // kDelay
  std::array<std::uint8_t, kMaxDataBytes> data_xor{};  // kCorruptData
  std::uint8_t bad_dlc = kMaxDlcCode;                  // kCorruptDlc, 0..15
};

/// What the fault rules did, over the whole bus.
struct FaultCounters {
  std::uint64_t dropped = 0;
  std::uint64_t delayed = 0;
  std::uint64_t corrupted = 0;
  std::uint64_t in_flight_full = 0;  // delayed frames refused: the in-flight queue was full
};

/// The limits of one MemoryBus, fixed at compile time.
inline constexpr std::size_t kMaxEndpoints = 8;
inline constexpr std::size_t kMaxRxFrames = 256;  // per endpoint
inline constexpr std::size_t kMaxInFlightFrames = 256;
inline constexpr std::size_t kMaxFaultRules = 16;

class MemoryBus;

/// One node on a MemoryBus.
class MemoryBusEndpoint final : public CanBus {
 public:
  /// Frames waiting in the receive queue.
  std::size_t pending() const { return rx_.size(); }

 private:
  friend class MemoryBus;

  /// @retval kOk               delivered (or held, when a delay rule applies)
  /// @retval kInvalidArgument  dlc > 8 or id out of range (counted as malformed)
  /// @retval kBusOff           this endpoint is bus-off
  /// @retval kWouldBlock       a delayed frame found the in-flight queue full
  Status DoSend(const Frame& frame) override;
  /// @retval kOk / kWouldBlock
  Status DoReceive(Frame& out) override;
  ErrorState DoErrorState() const override { return state_; }
  const BusCounters& DoCounters() const override { return counters_; }

  MemoryBus* bus_ = nullptr;  // null: not on a bus (attach() refused)
  RingBuffer<Frame, kMaxRxFrames> rx_;
  ErrorState state_ = ErrorState::kErrorActive;
  std::uint64_t bus_off_since_us_ = 0;  // bus time it went bus-off
  BusCounters counters_;
};

class MemoryBus {
 public:
  using Endpoint = MemoryBusEndpoint;

  /// `rx_capacity`: frames each endpoint's receive queue holds (the default
  /// for attach()), 1..kMaxRxFrames. `max_in_flight`: delayed frames the bus
  /// holds at once (0: rx_capacity), up to kMaxInFlightFrames. `max_rules`:
  /// fault rules that can be active at once, up to kMaxFaultRules. Larger
  /// values are cut to the limits.
  explicit MemoryBus(std::size_t rx_capacity, std::size_t max_in_flight = 0, std::size_t max_rules = kMaxFaultRules);
  MemoryBus(const MemoryBus&) = delete;
  MemoryBus& operator=(const MemoryBus&) = delete;

  /// Adds an endpoint. The reference stays valid as long as the bus. Beyond
  /// kMaxEndpoints it returns a spare endpoint that is not on the bus: it
  /// is bus-off for good (refuses to send, receives nothing), and counted in
  /// attach_refused().
  Endpoint& attach();
  Endpoint& attach(std::size_t rx_capacity);
  std::size_t endpoint_count() const { return endpoint_count_; }
  std::size_t attach_refused() const { return attach_refused_; }

  /// Advances the bus time and delivers the delayed frames that are due, in
  /// order of arrival time (then of sending). A time earlier than the current
  /// one is ignored: bus time never goes back.
  void set_time_us(std::uint64_t t_us);
  std::uint64_t time_us() const { return now_us_; }

  /// @retval kOk                a rule was added
  /// @retval kInvalidArgument   first == 0, or bad_dlc > 15
  /// @retval kCapacityExceeded  max_rules rules are already active
  Status add_fault(const FaultRule& rule);
  void clear_faults();

  /// Puts every endpoint (or one) bus-off, or back to error-active. A bus-off
  /// endpoint refuses to send (kBusOff) and receives nothing.
  void force_bus_off(bool on);
  void force_bus_off(Endpoint& endpoint, bool on);
  /// Sets an endpoint's error state; each change counts as an error frame.
  void force_error_state(Endpoint& endpoint, ErrorState state);
  /// The bus-off recovery of a CAN controller (ISO 11898-1: 128 x 11 recessive
  /// bits, then the driver's restart): an endpoint put bus-off returns to
  /// error-active once the bus time has moved on by `recovery_us` after it went
  /// off (counted as an error frame, like the restart report of a real
  /// controller). 0, the default: it stays bus-off until force_bus_off(false).
  void set_bus_off_recovery_us(std::uint64_t recovery_us) { bus_off_recovery_us_ = recovery_us; }
  std::uint64_t bus_off_recovery_us() const { return bus_off_recovery_us_; }
  /// Recoveries from bus-off made by the recovery time, over the whole bus.
  std::uint64_t bus_off_recoveries() const { return bus_off_recoveries_; }

  const FaultCounters& fault_counters() const { return faults_; }
  /// Bits of every frame put on the bus, stuffing included (the bus load).
  std::uint64_t bits_on_bus() const { return bits_on_bus_; }
  /// Delayed frames not yet delivered.
  std::size_t in_flight() const { return in_flight_.size(); }

 private:
  friend class MemoryBusEndpoint;

  struct InFlight {
    Frame frame;
    const Endpoint* from = nullptr;
    std::uint64_t due_us = 0;
  };
  struct RuleSlot {
    FaultRule rule;
    std::uint64_t matched = 0;
  };

  Status transmit(const Endpoint& from, const Frame& frame);
  void deliver(const Endpoint* from, const Frame& frame, std::uint64_t stamp_us);
  void recover_bus_off();

  std::size_t rx_capacity_;
  std::size_t endpoint_count_ = 0;
  std::size_t attach_refused_ = 0;
  std::array<Endpoint, kMaxEndpoints> endpoints_;
  Endpoint spare_;  // what attach() returns when every endpoint is taken
  RingBuffer<InFlight, kMaxInFlightFrames> in_flight_;
  RingBuffer<RuleSlot, kMaxFaultRules> rules_;
  std::uint64_t now_us_ = 0;
  std::uint64_t bits_on_bus_ = 0;
  std::uint64_t bus_off_recovery_us_ = 0;
  std::uint64_t bus_off_recoveries_ = 0;
  FaultCounters faults_;
};

}  // namespace robotenis::can
