// The target protocol: run-time targets and camera detections from a vision
// computer to the controller, one datagram each, and the controller's
// acknowledgement of each (docs/target-protocol.md has the byte tables and an
// example of each in hex).
//
// The three messages are 80 bytes, little-endian, IEEE-754 binary64 numbers, closed
// by a CRC-32 (IEEE 802.3: reflected polynomial 0xEDB88320, initial value and
// final xor 0xFFFFFFFF; check value of "123456789" 0xCBF43926) over every byte
// before it. A target or a detection carries a sequence number and the sender's timestamp;
// SequenceGate keeps the rule that only a packet newer than the last accepted
// one is acted on (serial-number arithmetic, RFC 1982, so the number may wrap).
//
// Pure: no OS header, no heap, no clock. The same code runs on the board's
// receiver, on a microcontroller and in the reference client.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>

#include "game/detection.hpp"
#include "planning/target.hpp"

namespace robotenis::comm {

inline constexpr std::uint8_t kTargetProtocolVersion = 1;
inline constexpr std::size_t kTargetPacketBytes = 80;
inline constexpr std::size_t kTargetAckBytes = 80;
inline constexpr std::size_t kDetectionPacketBytes = 80;
/// The first four bytes: "RTTG" for a target, "RTDT" for a detection, "RTAK" for an acknowledgement.
inline constexpr std::uint8_t kTargetMagic[4] = {'R', 'T', 'T', 'G'};
inline constexpr std::uint8_t kDetectionMagic[4] = {'R', 'T', 'D', 'T'};
inline constexpr std::uint8_t kAckMagic[4] = {'R', 'T', 'A', 'K'};

/// Sanity bounds of the protocol, far outside any robot: the planner checks the robot's own.
inline constexpr double kMaxAbsPosition_m = 10.0;
inline constexpr double kMaxAbsVelocity_m_s = 100.0;
inline constexpr double kMaxTArrive_s = 1.0e6;    // about 11.6 days of motion clock (t_exposure too)
inline constexpr double kMaxAbsPixel_px = 1.0e5;  // a detection's image coordinates

/// CRC-32 (IEEE 802.3, as in Ethernet, zlib, PNG) of `size` bytes.
std::uint32_t crc32(const std::uint8_t* data, std::size_t size);

/// One target as it travels.
struct TargetPacket {
  std::uint32_t seq = 0;           // the sender's number; newer than the last accepted one to be acted on
  std::uint64_t timestamp_us = 0;  // the sender's clock when it sent it [us]; echoed in the acknowledgement
  Vec3 p_m = Vec3::Zero();         // where to be [m], base frame
  double t_arrive_s = 0.0;         // when, on the controller's motion clock [s]
  Vec3 v_m_s = Vec3::Zero();       // with which velocity [m/s]
};

/// Why a datagram is not a target packet. The first error found, in this order.
enum class DecodeError : std::uint8_t {
  kNone = 0,
  kBadMagic,    // shorter than the magic, or not "RTTG" / "RTAK": not this protocol
  kBadVersion,  // another version of the protocol
  kTruncated,   // shorter than its message
  kBadLength,   // the length field is not the message's length, or the datagram is longer than it says
  kBadCrc,      // the CRC does not match: corrupted on the way
  kBadFlags,    // a reserved byte is not 0
  kInvalid,     // a number not finite, or outside the protocol's bounds (or an unknown code in an ack)
};

const char* to_string(DecodeError e);

/// Writes the packet into `out` (kTargetPacketBytes). Every field is written as
/// it is; a packet that breaks check_fields() is still encoded (the receiver
/// refuses it), so that a test or a fuzz harness can send one.
void encode_target(const TargetPacket& p, std::uint8_t (&out)[kTargetPacketBytes]);

/// The sequence number and timestamp of a packet, for the answer to one whose fields are refused.
struct PacketId {
  std::uint32_t seq = 0;
  std::uint64_t timestamp_us = 0;
};

/// Decodes one datagram. kNone: `out` holds the packet and every field passed check_fields().
/// kInvalid: the framing and the CRC were right, `out` is untouched and `id` (if given) holds the
/// packet's number and timestamp, so that the refusal can be answered. Never reads past data[size - 1].
DecodeError decode_target(const std::uint8_t* data, std::size_t size, TargetPacket& out, PacketId* id = nullptr);

/// The numbers of a packet: finite and within the protocol's bounds.
bool check_fields(const TargetPacket& p);

/// The request the core takes (the id is the sequence number).
TargetRequest to_request(const TargetPacket& p);

/// One synchronised exposure of the two cameras as it travels: where each found the ball.
struct DetectionPacket {
  std::uint32_t seq = 0;            // the exposure's number (game::Detection::frame); newer than the last accepted
  std::uint64_t timestamp_us = 0;   // the sender's clock at the exposure [us]; must grow
  double t_exposure_s = 0.0;        // when the exposure was taken, on the controller's motion clock [s]
  std::array<bool, 2> seen{};       // the ball found in camera 1, camera 2
  std::array<game::Pixel, 2> px{};  // where [px]; a camera that did not see it: ignored (0 by convention)
};

/// Writes the packet into `out` (kDetectionPacketBytes), as it is (see encode_target).
void encode_detection(const DetectionPacket& p, std::uint8_t (&out)[kDetectionPacketBytes]);
/// Decodes one datagram, as decode_target does: kInvalid leaves `out` untouched and fills `id`.
DecodeError decode_detection(const std::uint8_t* data, std::size_t size, DetectionPacket& out, PacketId* id = nullptr);
/// The numbers of a detection: finite and within the protocol's bounds (the pixels of a camera
/// that did not see the ball too).
bool check_fields(const DetectionPacket& p);
/// What the player's estimator takes.
game::Detection to_detection(const DetectionPacket& p);

/// Which message a datagram claims to be, by its first four bytes alone.
enum class MessageKind : std::uint8_t { kTarget = 0, kDetection = 1, kUnknown = 0xFF };
MessageKind message_kind(const std::uint8_t* data, std::size_t size);

/// Why a packet was refused before it reached the controller, beside the
/// TargetRejection codes (kInvalid, kQueueFull) the link answers with itself.
/// Their values share the acknowledgement's reason byte with TargetRejection.
enum class LinkRejection : std::uint8_t {
  kDuplicate = 32,  // the sequence number of the last accepted packet again
  kReordered = 33,  // older than the last accepted packet: overtaken on the way
  kStale = 34,      // a newer number but a timestamp not after the last accepted one's
};

/// The reason byte's name: a TargetRejection or a LinkRejection; "unknown" for other values.
const char* reason_name(std::uint8_t reason);
/// Whether `reason` is a code of TargetRejection or LinkRejection.
bool known_reason(std::uint8_t reason);

/// Packets dropped by the receiver, by kind, as the acknowledgement reports them
/// (since the receiver started; each wraps at 2^32).
struct DropCounts {
  std::uint32_t received = 0;     // datagrams
  std::uint32_t malformed = 0;    // bad magic, truncated, bad length, reserved bytes not 0
  std::uint32_t bad_crc = 0;      //
  std::uint32_t bad_version = 0;  //
  std::uint32_t invalid = 0;      // a field not finite or out of the protocol's bounds
  std::uint32_t stale = 0;        // LinkRejection::kStale
  std::uint32_t duplicate = 0;    // LinkRejection::kDuplicate
  std::uint32_t reordered = 0;    // LinkRejection::kReordered
  std::uint32_t queue_full = 0;   // the controller's inbox was full
};

/// The controller's answer to one target (or news of an earlier one: superseded, met), or the
/// receiver's to one detection (accepted: in the player's inbox).
struct TargetAck {
  MessageKind answers = MessageKind::kTarget;  // what it answers: a target or a detection
  std::uint32_t seq = 0;                       // the target's sequence number
  std::uint64_t timestamp_us = 0;              // the target's timestamp, echoed (the sender's round trip)
  TargetVerdict verdict = TargetVerdict::kRejected;
  std::uint8_t reason = 0;     // TargetRejection or LinkRejection value; 0 unless rejected
  std::uint64_t tick = 0;      // the controller tick of the decision (or the last tick the link knew)
  double motion_time_s = 0.0;  // the motion clock at that tick [s]: the sender times t_arrive on it
  DropCounts drops;
};

void encode_ack(const TargetAck& a, std::uint8_t (&out)[kTargetAckBytes]);
/// kNone: `out` holds the ack, its verdict, reason and kind are known codes and its clock is finite.
DecodeError decode_ack(const std::uint8_t* data, std::size_t size, TargetAck& out);

/// What the sequence rule says of a packet.
enum class SequenceVerdict : std::uint8_t { kNewer, kDuplicate, kReordered, kStale };

/// Serial-number comparison (RFC 1982, 32 bits): a is after b when (a - b) mod 2^32
/// lies in 1 .. 2^31 - 1. At exactly 2^31 apart neither is after the other.
bool seq_after(std::uint32_t a, std::uint32_t b);

/// The sequence rule. Before the first accepted packet (and after reset()),
/// every packet is newer. Then a packet is newer when its number is after the
/// last accepted one (serial arithmetic) and its timestamp is after that one's;
/// same number: duplicate; an earlier number (or 2^31 apart): reordered; a later
/// number with a timestamp not after: stale.
class SequenceGate {
 public:
  SequenceVerdict check(std::uint32_t seq, std::uint64_t timestamp_us) const;
  /// The packet was acted on: it is the reference now.
  void accept(std::uint32_t seq, std::uint64_t timestamp_us);
  /// Forget the reference (the sender may start its numbering afresh).
  void reset() { has_last_ = false; }
  bool has_last() const { return has_last_; }
  std::uint32_t last_seq() const { return last_seq_; }

 private:
  bool has_last_ = false;
  std::uint32_t last_seq_ = 0;
  std::uint64_t last_timestamp_us_ = 0;
};

/// The reason code of a sequence verdict other than kNewer.
LinkRejection to_rejection(SequenceVerdict v);

}  // namespace robotenis::comm
