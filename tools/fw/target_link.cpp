#include "tools/fw/target_link.hpp"

#include <arpa/inet.h>
#include <netinet/in.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <cstdlib>
#include <cstring>

#include "tools/fw/udp_socket.hpp"

namespace robotenis::tools {
namespace {

constexpr int kMaxPort = 65535;
// One more than a message: a longer datagram is seen as too long, not cut to size.
constexpr std::size_t kReceiveBytes = comm::kTargetPacketBytes + 1;
static_assert(comm::kDetectionPacketBytes == comm::kTargetPacketBytes, "one receive buffer for both messages");
static_assert(sizeof(sockaddr_in) <= 16, "a peer's address fits Peer::addr");

std::uint64_t steady_ms() {
  return static_cast<std::uint64_t>(
      std::chrono::duration_cast<std::chrono::milliseconds>(std::chrono::steady_clock::now().time_since_epoch())
          .count());
}

std::uint32_t low32(std::uint64_t v) { return static_cast<std::uint32_t>(v & 0xFFFFFFFFU); }

}  // namespace

Result<UdpEndpoint> parse_udp_endpoint(const std::string& text, const char* option, int min_port) {
  const std::size_t colon = text.rfind(':');
  if (colon == std::string::npos || colon == 0 || colon + 1 == text.size()) {
    return make_error(Status::kInvalidArgument, "%s: '%s' is not ADDR:PORT (e.g. 127.0.0.1:7000)", option,
                      text.c_str());
  }
  UdpEndpoint e;
  e.address = text.substr(0, colon);
  in_addr a{};
  if (inet_pton(AF_INET, e.address.c_str(), &a) != 1) {
    return make_error(Status::kInvalidArgument, "%s: '%s' is not an IPv4 address", option, e.address.c_str());
  }
  const std::string port = text.substr(colon + 1);
  char* end = nullptr;
  errno = 0;
  const long p = std::strtol(port.c_str(), &end, 10);
  if (errno != 0 || end == port.c_str() || *end != '\0' || port[0] == '-' || port[0] == '+' || p < min_port ||
      p > kMaxPort) {
    return make_error(Status::kInvalidArgument, "%s: '%s' is not a UDP port (%d..65535)", option, port.c_str(),
                      min_port);
  }
  e.port = static_cast<int>(p);
  return e;
}

Result<std::unique_ptr<TargetLink>> TargetLink::open(const std::string& address, int port, TargetInbox& inbox,
                                                     TargetEventQueue& events, const TargetLinkOptions& options) {
  if (options.idle_reset_ms < 1 || options.poll_ms < 1) {
    return make_error(Status::kInvalidArgument, "target link: idle reset and poll period must be >= 1 ms");
  }
  // Room for a burst: a second of a 1 kHz stream while the receiver is not scheduled (the kernel may cap it).
  constexpr int kReceiveBuffer = 1 << 20;
  ROBOTENIS_ASSIGN_OR_RETURN(const BoundUdp udp,
                             bind_udp(address, port, "--targets-udp", "--targets-udp", kReceiveBuffer));
  std::unique_ptr<TargetLink> link(new TargetLink(udp.fd, udp.port, inbox, events, options));
  link->thread_ = std::thread([l = link.get()] { l->receive_loop(); });
  return link;
}

TargetLink::TargetLink(int fd, int port, TargetInbox& inbox, TargetEventQueue& events, const TargetLinkOptions& options)
    : fd_(fd), port_(port), inbox_(inbox), events_(events), options_(options) {}

TargetLink::~TargetLink() {
  quit_.store(true);
  if (thread_.joinable()) thread_.join();
  if (fd_ >= 0) close(fd_);
}

void TargetLink::publish_clock(std::uint64_t tick, double motion_time_s) {
  std::uint64_t bits = 0;
  std::memcpy(&bits, &motion_time_s, sizeof bits);
  clock_time_bits_.store(bits, std::memory_order_relaxed);
  clock_tick_.store(tick, std::memory_order_release);
}

TargetLinkCounters TargetLink::counters() const {
  TargetLinkCounters c;
  c.datagrams = n_.datagrams.load();
  c.forwarded = n_.forwarded.load();
  c.bad_magic = n_.bad_magic.load();
  c.truncated = n_.truncated.load();
  c.bad_length = n_.bad_length.load();
  c.bad_flags = n_.bad_flags.load();
  c.bad_crc = n_.bad_crc.load();
  c.bad_version = n_.bad_version.load();
  c.invalid = n_.invalid.load();
  c.stale = n_.stale.load();
  c.duplicate = n_.duplicate.load();
  c.reordered = n_.reordered.load();
  c.queue_full = n_.queue_full.load();
  c.acks_sent = n_.acks_sent.load();
  c.events = n_.events.load();
  c.unmatched = n_.unmatched.load();
  c.sequence_resets = n_.sequence_resets.load();
  c.detections = n_.detections.load();
  c.detections_forwarded = n_.detections_forwarded.load();
  c.not_taken = n_.not_taken.load();
  return c;
}

comm::DropCounts TargetLink::drops() const {
  const TargetLinkCounters c = counters();
  comm::DropCounts d;
  d.received = low32(c.datagrams);
  d.malformed = low32(c.bad_magic + c.truncated + c.bad_length + c.bad_flags);
  d.bad_crc = low32(c.bad_crc);
  d.bad_version = low32(c.bad_version);
  d.invalid = low32(c.invalid);
  d.stale = low32(c.stale);
  d.duplicate = low32(c.duplicate);
  d.reordered = low32(c.reordered);
  d.queue_full = low32(c.queue_full);
  return d;
}

void TargetLink::send_ack(const Peer& peer, const comm::TargetAck& ack) {
  std::uint8_t b[comm::kTargetAckBytes];
  comm::encode_ack(ack, b);
  // A lost answer is the sender's to notice (UDP); the decision stands either way.
  if (sendto(fd_, b, sizeof b, MSG_DONTWAIT, reinterpret_cast<const sockaddr*>(peer.addr.data()), peer.len) ==
      static_cast<ssize_t>(sizeof b)) {
    ++n_.acks_sent;
  }
}

void TargetLink::answer(const Peer& peer, const comm::PacketId& id, std::uint8_t reason, comm::MessageKind kind) {
  comm::TargetAck a;
  a.answers = kind;
  a.seq = id.seq;
  a.timestamp_us = id.timestamp_us;
  a.verdict = reason == 0 ? TargetVerdict::kAccepted : TargetVerdict::kRejected;
  a.reason = reason;
  a.tick = clock_tick_.load(std::memory_order_acquire);
  const std::uint64_t bits = clock_time_bits_.load(std::memory_order_relaxed);
  std::memcpy(&a.motion_time_s, &bits, sizeof bits);
  a.drops = drops();
  send_ack(peer, a);
}

void TargetLink::count_error(comm::DecodeError e) {
  switch (e) {
    case comm::DecodeError::kBadMagic: ++n_.bad_magic; break;
    case comm::DecodeError::kBadVersion: ++n_.bad_version; break;
    case comm::DecodeError::kTruncated: ++n_.truncated; break;
    case comm::DecodeError::kBadLength: ++n_.bad_length; break;
    case comm::DecodeError::kBadCrc: ++n_.bad_crc; break;
    case comm::DecodeError::kBadFlags: ++n_.bad_flags; break;
    case comm::DecodeError::kInvalid: ++n_.invalid; break;
    case comm::DecodeError::kNone: break;
  }
}

comm::SequenceVerdict TargetLink::check_sequence(comm::SequenceGate& gate, std::uint64_t last_ms,
                                                 const comm::PacketId& id, std::uint64_t now_ms) {
  if (gate.has_last() && now_ms - last_ms > static_cast<std::uint64_t>(options_.idle_reset_ms)) {
    gate.reset();
    ++n_.sequence_resets;
  }
  const comm::SequenceVerdict v = gate.check(id.seq, id.timestamp_us);
  if (v == comm::SequenceVerdict::kStale) ++n_.stale;
  if (v == comm::SequenceVerdict::kDuplicate) ++n_.duplicate;
  if (v == comm::SequenceVerdict::kReordered) ++n_.reordered;
  return v;
}

void TargetLink::serve_detection(const std::uint8_t* data, std::size_t size, const Peer& peer, std::uint64_t now_ms) {
  constexpr comm::MessageKind kKind = comm::MessageKind::kDetection;
  ++n_.detections;
  comm::DetectionPacket p;
  comm::PacketId id;
  const comm::DecodeError e = comm::decode_detection(data, size, p, &id);
  if (e != comm::DecodeError::kNone) {
    count_error(e);
    if (e == comm::DecodeError::kInvalid) {
      answer(peer, id, static_cast<std::uint8_t>(TargetRejection::kInvalid), kKind);
    }
    return;
  }
  id = comm::PacketId{p.seq, p.timestamp_us};
  if (options_.detections == nullptr) {
    ++n_.not_taken;
    answer(peer, id, static_cast<std::uint8_t>(TargetRejection::kNotReady), kKind);
    return;
  }
  const comm::SequenceVerdict v = check_sequence(detection_gate_, last_detection_ms_, id, now_ms);
  if (v != comm::SequenceVerdict::kNewer) {
    answer(peer, id, static_cast<std::uint8_t>(comm::to_rejection(v)), kKind);
    return;
  }
  if (!options_.detections->push(comm::to_detection(p))) {
    ++n_.queue_full;
    answer(peer, id, static_cast<std::uint8_t>(TargetRejection::kQueueFull), kKind);
    return;
  }
  detection_gate_.accept(p.seq, p.timestamp_us);
  last_detection_ms_ = now_ms;
  ++n_.detections_forwarded;
  answer(peer, id, 0, kKind);
}

void TargetLink::serve(const std::uint8_t* data, std::size_t size, const Peer& peer, std::uint64_t now_ms) {
  ++n_.datagrams;
  if (comm::message_kind(data, size) == comm::MessageKind::kDetection) {
    serve_detection(data, size, peer, now_ms);
    return;
  }
  comm::TargetPacket p;
  comm::PacketId id;
  const comm::DecodeError e = comm::decode_target(data, size, p, &id);
  if (e != comm::DecodeError::kNone) {
    count_error(e);
    if (e == comm::DecodeError::kInvalid) answer(peer, id, static_cast<std::uint8_t>(TargetRejection::kInvalid));
    return;
  }
  id = comm::PacketId{p.seq, p.timestamp_us};
  if (!options_.take_targets) {
    ++n_.not_taken;
    answer(peer, id, static_cast<std::uint8_t>(TargetRejection::kNotReady));
    return;
  }
  const comm::SequenceVerdict v = check_sequence(gate_, last_forward_ms_, id, now_ms);
  if (v != comm::SequenceVerdict::kNewer) {
    answer(peer, id, static_cast<std::uint8_t>(comm::to_rejection(v)));
    return;
  }
  if (!inbox_.push(comm::to_request(p))) {
    ++n_.queue_full;
    answer(peer, id, static_cast<std::uint8_t>(TargetRejection::kQueueFull));
    return;
  }
  // The decisions on it are read by this thread only (forward_events), after this.
  pending_[next_pending_] = Pending{true, id, peer};
  next_pending_ = (next_pending_ + 1) % kPending;
  gate_.accept(p.seq, p.timestamp_us);
  last_forward_ms_ = now_ms;
  ++n_.forwarded;
}

void TargetLink::forward_events() {
  TargetEvent ev;
  while (events_.pop(ev)) {
    ++n_.events;
    // The newest target of that number first: a sender may reuse numbers after the idle reset.
    const Pending* found = nullptr;
    for (std::size_t k = 1; k <= kPending && found == nullptr; ++k) {
      const Pending& c = pending_[(next_pending_ + kPending - k) % kPending];
      if (c.used && c.id.seq == ev.id) found = &c;
    }
    if (found == nullptr) {
      ++n_.unmatched;
      continue;
    }
    comm::TargetAck a;
    a.seq = ev.id;
    a.timestamp_us = found->id.timestamp_us;
    a.verdict = ev.verdict;
    a.reason = static_cast<std::uint8_t>(ev.reason);
    a.tick = ev.tick;
    a.motion_time_s = ev.motion_time_s;
    a.drops = drops();
    send_ack(found->peer, a);
  }
}

void TargetLink::receive_loop() {
  std::array<std::uint8_t, kReceiveBytes> buf{};
  while (!quit_.load()) {
    forward_events();
    pollfd p{fd_, POLLIN, 0};
    if (poll(&p, 1, options_.poll_ms) <= 0) continue;
    for (;;) {  // everything waiting, then the decisions again
      sockaddr_in peer{};
      socklen_t peer_len = sizeof peer;
      const ssize_t n = recvfrom(fd_, buf.data(), buf.size(), MSG_DONTWAIT | MSG_TRUNC,
                                 reinterpret_cast<sockaddr*>(&peer), &peer_len);
      if (n < 0) break;
      Peer from;
      std::memcpy(from.addr.data(), &peer, sizeof peer);
      from.len = static_cast<unsigned>(peer_len);
      // MSG_TRUNC: n is the datagram's real length; the bytes beyond the buffer are not read.
      const auto size = static_cast<std::size_t>(n);
      // A longer datagram is decoded as its first kReceiveBytes bytes: one more than a message, a bad length.
      serve(buf.data(), size < buf.size() ? size : buf.size(), from, steady_ms());
    }
  }
}

}  // namespace robotenis::tools
