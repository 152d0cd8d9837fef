// Run-time targets and camera detections over UDP (the protocol of
// firmware/comm/target_protocol.hpp, docs/target-protocol.md): a receiver
// thread owns the socket, checks each datagram (framing, CRC, fields, the
// sequence rule), pushes the good targets into the controller's TargetInbox
// and answers each from the TargetEventQueue the control tick fills: the
// acknowledgement says what the controller decided, not what the receiver
// guessed. A packet refused before the controller (its fields, the sequence
// rule, a full inbox) is answered by the receiver with its reason; a datagram
// whose framing or CRC is wrong is counted and not answered.
//
// Detections (the player's, robotenis-fw --play) have a sequence rule of their
// own and go into the player's DetectionInbox; the receiver answers each at
// once (accepted: in the inbox), so that the vision computer learns the motion
// clock it stamps the exposures on. Without an inbox each is refused, not ready;
// so is a target while the player is the one that sends the controller targets
// (TargetLinkOptions::take_targets false: the controller's inbox has one producer).
//
// Threads: the receiver is the inboxes' only producer and the event queue's
// only consumer; the control tick is the other side of each (SpscQueue, no
// locks). The loop tells the receiver its clock with publish_clock() (atomics only).
#pragma once

#include <array>
#include <atomic>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <string>
#include <thread>

#include "comm/target_protocol.hpp"
#include "core/status.hpp"
#include "game/detection.hpp"
#include "planning/target.hpp"

namespace robotenis::tools {

/// An IPv4 address and a UDP port, from "ADDR:PORT" (e.g. "127.0.0.1:7000", "0.0.0.0:7000").
struct UdpEndpoint {
  std::string address;
  int port = 0;
};

/// @retval kInvalidArgument  not ADDR:PORT, not a dotted IPv4 address, or a port outside
///                           `min_port`..65535; the message names `option`.
Result<UdpEndpoint> parse_udp_endpoint(const std::string& text, const char* option, int min_port = 0);

/// What the receiver saw, by kind; read from any thread.
struct TargetLinkCounters {
  std::uint64_t datagrams = 0;        // received
  std::uint64_t forwarded = 0;        // pushed into the inbox
  std::uint64_t bad_magic = 0;        // not this protocol (or shorter than the magic)
  std::uint64_t truncated = 0;        // shorter than the message
  std::uint64_t bad_length = 0;       // length field or datagram size not the message's
  std::uint64_t bad_flags = 0;        // a reserved byte not 0
  std::uint64_t bad_crc = 0;          //
  std::uint64_t bad_version = 0;      //
  std::uint64_t invalid = 0;          // a field not finite or out of bounds (answered)
  std::uint64_t stale = 0;            // the sequence rule (answered)
  std::uint64_t duplicate = 0;        //
  std::uint64_t reordered = 0;        //
  std::uint64_t queue_full = 0;       // the inbox was full (answered)
  std::uint64_t acks_sent = 0;        // acknowledgements sent (the link's own and the controller's)
  std::uint64_t events = 0;           // decisions taken from the event queue
  std::uint64_t unmatched = 0;        // decisions on an id the receiver no longer remembers (not answered)
  std::uint64_t sequence_resets = 0;  // the reference forgotten after the idle time (targets' or detections')
  // Detections (the errors above count both messages):
  std::uint64_t detections = 0;            // datagrams that claimed to be a detection
  std::uint64_t detections_forwarded = 0;  // pushed into the player's inbox
  std::uint64_t not_taken = 0;             // good packets of a kind the link does not take (answered: not ready)
};

struct TargetLinkOptions {
  /// The sequence reference is forgotten after this long without a packet passed on [ms].
  int idle_reset_ms = 1000;
  /// The receiver wakes at least this often to forward the controller's decisions [ms].
  int poll_ms = 1;
  /// Where detections go (the player's inbox; it must outlive the link); none: each is refused.
  game::DetectionInbox* detections = nullptr;
  /// Whether targets go into the controller's inbox; false while the player sends them (each is
  /// refused, not ready) - the decisions the controller reports are then drained and counted.
  bool take_targets = true;
};

class TargetLink {
 public:
  /// Binds a UDP socket to `address`:`port` (port 0: any free port) and starts the receiver.
  /// The inbox and the event queue must outlive the link.
  /// @retval kInvalidArgument  a bad address or port
  /// @retval kIoError          the socket could not be opened or bound
  static Result<std::unique_ptr<TargetLink>> open(const std::string& address, int port, TargetInbox& inbox,
                                                  TargetEventQueue& events, const TargetLinkOptions& options = {});
  ~TargetLink();
  TargetLink(const TargetLink&) = delete;
  TargetLink& operator=(const TargetLink&) = delete;

  int port() const { return port_; }

  /// The loop's side, every tick: the controller's tick and motion clock, which the
  /// receiver's own answers carry. Atomics only; no allocation, no system call.
  void publish_clock(std::uint64_t tick, double motion_time_s);

  TargetLinkCounters counters() const;
  /// The counts the acknowledgements carry.
  comm::DropCounts drops() const;

 private:
  struct Peer {
    std::array<std::uint8_t, 16> addr{};  // a sockaddr_in
    unsigned len = 0;
  };
  /// A target passed on, waiting for (or having had) the controller's decisions.
  struct Pending {
    bool used = false;
    comm::PacketId id;
    Peer peer;
  };
  static constexpr std::size_t kPending = 64;

  TargetLink(int fd, int port, TargetInbox& inbox, TargetEventQueue& events, const TargetLinkOptions& options);
  void receive_loop();
  void serve(const std::uint8_t* data, std::size_t size, const Peer& peer, std::uint64_t now_ms);
  void serve_detection(const std::uint8_t* data, std::size_t size, const Peer& peer, std::uint64_t now_ms);
  void count_error(comm::DecodeError e);
  /// The sequence rule for one kind of message (its gate, the time it last passed one on): the
  /// reference forgotten after the idle time, the verdict counted when it is not kNewer.
  comm::SequenceVerdict check_sequence(comm::SequenceGate& gate, std::uint64_t last_ms, const comm::PacketId& id,
                                       std::uint64_t now_ms);
  /// The receiver's own answer: rejected for `reason`, or (reason 0) a detection accepted.
  void answer(const Peer& peer, const comm::PacketId& id, std::uint8_t reason,
              comm::MessageKind kind = comm::MessageKind::kTarget);
  void forward_events();
  void send_ack(const Peer& peer, const comm::TargetAck& ack);

  int fd_ = -1;
  int port_ = 0;
  TargetInbox& inbox_;
  TargetEventQueue& events_;
  TargetLinkOptions options_;
  std::atomic<bool> quit_{false};
  std::atomic<std::uint64_t> clock_tick_{0}, clock_time_bits_{0};
  // The receiver thread's own state.
  comm::SequenceGate gate_, detection_gate_;
  std::uint64_t last_forward_ms_ = 0, last_detection_ms_ = 0;
  std::array<Pending, kPending> pending_{};
  std::size_t next_pending_ = 0;
  struct Counts {
    std::atomic<std::uint64_t> datagrams{0}, forwarded{0}, bad_magic{0}, truncated{0}, bad_length{0}, bad_flags{0},
        bad_crc{0}, bad_version{0}, invalid{0}, stale{0}, duplicate{0}, reordered{0}, queue_full{0}, acks_sent{0},
        events{0}, unmatched{0}, sequence_resets{0}, detections{0}, detections_forwarded{0}, not_taken{0};
  } n_;
  std::thread thread_;
};

}  // namespace robotenis::tools
