// The target link (tools/fw/target_link.*) over the loopback interface, against
// a consumer on the tick side in a thread of its own (the pair ThreadSanitizer
// checks in `make tsan`): a stand-in that pops the inbox every millisecond and
// decides by a rule of its own that the link cannot guess, so that an ack
// carrying that decision proves it came from the consumer. A stream of good
// targets with every kind of bad packet mixed in: every good one answered with
// the consumer's verdict, every bad one counted by kind, none in the inbox.
#include <arpa/inet.h>
#include <netinet/in.h>
#include <poll.h>
#include <sys/socket.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <limits>
#include <map>
#include <set>
#include <string>
#include <thread>
#include <vector>

#include "comm/target_protocol.hpp"
#include "controller/controller.hpp"
#include "host_sim/drive_side.hpp"
#include "system/controller_stack.hpp"
#include "tools/fw/target_link.hpp"

#include <CppUTest/TestHarness.h>

using namespace robotenis;
using comm::DecodeError;
using comm::TargetAck;
using comm::TargetPacket;

namespace {

/// A UDP client on the loopback interface that collects the acks.
class Client {
 public:
  explicit Client(int port) : fd_(socket(AF_INET, SOCK_DGRAM, 0)) {
    to_.sin_family = AF_INET;
    to_.sin_port = htons(static_cast<std::uint16_t>(port));
    to_.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    const int big = 1 << 20;  // room for every ack of a stream
    (void)setsockopt(fd_, SOL_SOCKET, SO_RCVBUF, &big, sizeof big);
  }
  ~Client() { close(fd_); }
  void send_bytes(const std::uint8_t* data, std::size_t size) {
    (void)sendto(fd_, data, size, 0, reinterpret_cast<const sockaddr*>(&to_), sizeof to_);
  }
  void send(const TargetPacket& p) {
    std::uint8_t b[comm::kTargetPacketBytes];
    comm::encode_target(p, b);
    send_bytes(b, sizeof b);
  }
  void send(const comm::DetectionPacket& p) {
    std::uint8_t b[comm::kDetectionPacketBytes];
    comm::encode_detection(p, b);
    send_bytes(b, sizeof b);
  }
  /// Every ack that arrives within `wait_ms` of the last one.
  void collect(int wait_ms) {
    pollfd p{fd_, POLLIN, 0};
    while (poll(&p, 1, wait_ms) > 0) drain();
  }
  void drain() {
    std::uint8_t b[256];
    for (;;) {
      const ssize_t n = recv(fd_, b, sizeof b, MSG_DONTWAIT);
      if (n < 0) return;
      TargetAck a;
      if (comm::decode_ack(b, static_cast<std::size_t>(n), a) == DecodeError::kNone) {
        acks.push_back(a);
        arrival.push_back(std::chrono::steady_clock::now());
        if (a.verdict == TargetVerdict::kAccepted ||
            a.reason == static_cast<std::uint8_t>(TargetRejection::kOutsideWorkspace)) {
          ++decided;
        }
      } else {
        ++undecodable;
      }
    }
  }
  std::vector<TargetAck> acks;
  std::vector<std::chrono::steady_clock::time_point> arrival;  // of each ack
  int decided = 0;  // acks with the consumer's decision (accepted, or its one rejection)
  int undecodable = 0;

 private:
  int fd_;
  sockaddr_in to_{};
};

/// The tick's stand-in: every millisecond it tells the link its clock, pops the
/// inbox and decides: accepted when x >= 0, else rejected as outside the
/// workspace; an accepted target is later "met" when the next one comes.
class FakeConsumer {
 public:
  FakeConsumer(TargetInbox& inbox, TargetEventQueue& events, tools::TargetLink& link, bool pop = true)
      : inbox_(inbox), events_(events), link_(link), pop_(pop), thread_([this] { run(); }) {}
  ~FakeConsumer() { stop(); }
  void stop() {
    quit_.store(true);
    if (thread_.joinable()) thread_.join();
  }
  void set_popping(bool pop) { pop_.store(pop); }
  /// After stop(): what reached the tick, in order.
  const std::vector<TargetRequest>& received() const { return received_; }

 private:
  void run() {
    std::uint64_t tick = 0;
    std::uint32_t last_accepted = 0;
    bool has_accepted = false;
    while (!quit_.load()) {
      ++tick;
      const double t = 1e-3 * static_cast<double>(tick);
      link_.publish_clock(tick, t);
      TargetRequest r;
      while (pop_.load() && inbox_.pop(r)) {
        received_.push_back(r);
        TargetEvent e{r.id, TargetVerdict::kAccepted, TargetRejection::kNone, tick, t};
        if (r.p_m.x() < 0.0) {
          e.verdict = TargetVerdict::kRejected;
          e.reason = TargetRejection::kOutsideWorkspace;
        } else {
          if (has_accepted) (void)events_.push({last_accepted, TargetVerdict::kMet, TargetRejection::kNone, tick, t});
          last_accepted = r.id;
          has_accepted = true;
        }
        (void)events_.push(e);
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(1));
    }
  }

  TargetInbox& inbox_;
  TargetEventQueue& events_;
  tools::TargetLink& link_;
  std::atomic<bool> pop_;
  std::atomic<bool> quit_{false};
  std::vector<TargetRequest> received_;  // this thread's until stop()
  std::thread thread_;
};

TargetPacket good(std::uint32_t seq, std::uint64_t stamp_us, double x) {
  TargetPacket p;
  p.seq = seq;
  p.timestamp_us = stamp_us;
  p.p_m = Vec3(x, 0.01, 0.8);
  p.t_arrive_s = 5.0;
  p.v_m_s = Vec3(0.0, 0.0, -0.5);
  return p;
}

/// The acks of one sequence number, in arrival order.
std::vector<TargetAck> acks_of(const std::vector<TargetAck>& all, std::uint32_t seq) {
  std::vector<TargetAck> out;
  for (const TargetAck& a : all)
    if (a.seq == seq) out.push_back(a);
  return out;
}

struct Rig {
  TargetInbox inbox;
  TargetEventQueue events;
  std::unique_ptr<tools::TargetLink> link;
  explicit Rig(const tools::TargetLinkOptions& o = {}) {
    Result<std::unique_ptr<tools::TargetLink>> l = tools::TargetLink::open("127.0.0.1", 0, inbox, events, o);
    CHECK_TEXT(l.ok(), l.ok() ? "" : l.error().context.data());
    link = std::move(*l);
  }
};

}  // namespace

TEST_GROUP(UdpEndpoint){};

TEST(UdpEndpoint, AddressAndPortOrAnErrorNamingTheOption) {
  const Result<tools::UdpEndpoint> e = tools::parse_udp_endpoint("127.0.0.1:7000", "--targets-udp");
  CHECK(e.ok());
  STRCMP_EQUAL("127.0.0.1", e->address.c_str());
  CHECK_EQUAL(7000, e->port);
  CHECK(tools::parse_udp_endpoint("0.0.0.0:0", "--targets-udp").ok());
  CHECK_FALSE(tools::parse_udp_endpoint("0.0.0.0:0", "X", 1).ok());
  for (const char* bad : {"", "7000", ":7000", "127.0.0.1", "127.0.0.1:", "127.0.0.1:x", "127.0.0.1:70000",
                          "127.0.0.1:-1", "127.0.0.1:+5", "127.0.0.1:5x", "localhost:7000", "1.2.3:7000", "::1:7000"}) {
    const Result<tools::UdpEndpoint> r = tools::parse_udp_endpoint(bad, "--targets-udp");
    CHECK_FALSE_TEXT(r.ok(), bad);
    CHECK(r.error().code == Status::kInvalidArgument);
    STRCMP_CONTAINS("--targets-udp", r.error().context.data());
  }
}

TEST_GROUP(TargetLink){};

TEST(TargetLink, TheAckIsTheConsumersDecision) {
  Rig rig;
  FakeConsumer consumer(rig.inbox, rig.events, *rig.link);
  Client client(rig.link->port());
  client.send(good(10, 100, 0.05));
  client.send(good(11, 200, -0.05));
  client.collect(500);
  consumer.stop();
  const std::vector<TargetAck> a10 = acks_of(client.acks, 10), a11 = acks_of(client.acks, 11);
  CHECK_EQUAL(1U, a10.size());
  CHECK(a10[0].verdict == TargetVerdict::kAccepted);
  CHECK(a10[0].timestamp_us == 100U);  // echoed
  CHECK(a10[0].tick > 0U);
  DOUBLES_EQUAL(1e-3 * static_cast<double>(a10[0].tick), a10[0].motion_time_s, 1e-12);  // the consumer's clock
  CHECK_EQUAL(1U, a11.size());
  CHECK(a11[0].verdict == TargetVerdict::kRejected);
  UNSIGNED_LONGS_EQUAL(static_cast<unsigned>(TargetRejection::kOutsideWorkspace), a11[0].reason);
  CHECK_EQUAL(2U, consumer.received().size());
  CHECK_EQUAL(2U, a11[0].drops.received);
}

TEST(TargetLink, AStreamWithBadPacketsMixedIn) {
  Rig rig;
  FakeConsumer consumer(rig.inbox, rig.events, *rig.link);
  Client client(rig.link->port());
  constexpr int kGood = 1000;
  std::map<std::uint32_t, double> sent_x;  // the good ones
  int garbage = 0, bad_crc = 0, bad_version = 0, truncated = 0, bad_length = 0;
  int stale = 0, duplicate = 0, reordered = 0, invalid = 0;
  std::vector<std::uint32_t> answered_bad;  // seq numbers of refused packets answered by the link
  const std::uint32_t first = 0xFFFFFF00U;  // the numbers wrap to 0 during the stream
  // Paced at a little more than 500 Hz, with at most kWindow targets waiting for their decision: a sender
  // that watches its acks never fills the inbox, whatever the machine's load does to the consumer thread.
  constexpr int kWindow = 8;
  const auto start = std::chrono::steady_clock::now();
  auto next = start;
  for (int i = 0; i < kGood; ++i) {
    while (i - client.decided > kWindow) client.collect(1);
    const std::uint32_t seq = first + static_cast<std::uint32_t>(3 * i);  // gaps are fine
    const std::uint64_t stamp = 1000U + 10U * static_cast<std::uint64_t>(i);
    const double x = (i % 7 == 3) ? -0.05 : 0.001 * (i % 50);
    client.send(good(seq, stamp, x));
    sent_x[seq] = x;
    std::uint8_t b[comm::kTargetPacketBytes];
    comm::encode_target(good(seq + 1, stamp + 5, 0.02), b);
    switch (i % 9) {
      case 0: {
        const std::uint8_t junk[] = {0xde, 0xad, 0xbe, 0xef, 1, 2, 3};
        client.send_bytes(junk, sizeof junk);
        ++garbage;
        break;
      }
      case 1:
        b[30] ^= 0x10U;
        client.send_bytes(b, sizeof b);
        ++bad_crc;
        break;
      case 2:
        b[4] = 2;
        client.send_bytes(b, sizeof b);
        ++bad_version;
        break;
      case 3:
        client.send_bytes(b, 50);
        ++truncated;
        break;
      case 4:
        client.send(good(seq, stamp + 1, 0.03));
        ++duplicate;
        answered_bad.push_back(seq);
        break;
      case 5:
        client.send(good(seq - 1, stamp + 1, 0.03));
        ++reordered;
        answered_bad.push_back(seq - 1);
        break;
      case 6:
        client.send(good(seq + 1, stamp, 0.03));
        ++stale;
        answered_bad.push_back(seq + 1);
        break;
      case 7: {
        TargetPacket p = good(seq + 2, stamp + 5, 0.03);
        p.t_arrive_s = std::numeric_limits<double>::infinity();
        client.send(p);
        ++invalid;
        answered_bad.push_back(seq + 2);
        break;
      }
      default: {
        std::uint8_t longer[comm::kTargetPacketBytes + 20] = {};
        std::memcpy(longer, b, sizeof b);
        client.send_bytes(longer, sizeof longer);
        ++bad_length;
        break;
      }
    }
    client.drain();
    next += std::chrono::microseconds(1900);  // a little faster than 500 Hz
    std::this_thread::sleep_until(next);
  }
  const double stream_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  std::printf("\n  %d targets and %d bad packets in %.3f s: %.0f targets/s\n", kGood, kGood, stream_s,
              kGood / stream_s);
  client.collect(500);
  // A last refused packet, answered by the link after everything before it was counted.
  TargetPacket probe = good(7, 7, 0.0);
  probe.p_m.z() = std::numeric_limits<double>::quiet_NaN();
  client.send(probe);
  ++invalid;
  client.collect(300);
  consumer.stop();

  // Every good target reached the consumer, in order, and nothing else did.
  const std::vector<TargetRequest>& got = consumer.received();
  CHECK_EQUAL(static_cast<std::size_t>(kGood), got.size());
  std::size_t k = 0;
  for (int i = 0; i < kGood && k < got.size(); ++i, ++k) {
    UNSIGNED_LONGS_EQUAL(first + static_cast<std::uint32_t>(3 * i), got[k].id);
  }
  // Each good one has exactly one accepted-or-rejected ack, the consumer's decision.
  for (const auto& [seq, x] : sent_x) {
    int decisions = 0;
    for (const TargetAck& a : acks_of(client.acks, seq)) {
      if (a.verdict == TargetVerdict::kMet) continue;
      if (a.reason == static_cast<std::uint8_t>(comm::LinkRejection::kDuplicate)) continue;  // the resent copy
      ++decisions;
      if (x < 0.0) {
        CHECK(a.verdict == TargetVerdict::kRejected);
        UNSIGNED_LONGS_EQUAL(static_cast<unsigned>(TargetRejection::kOutsideWorkspace), a.reason);
      } else {
        CHECK(a.verdict == TargetVerdict::kAccepted);
        UNSIGNED_LONGS_EQUAL(0, a.reason);
      }
    }
    CHECK_EQUAL_TEXT(1, decisions, std::to_string(seq).c_str());
  }
  // The refused packets the link answers: with its reason (the numbers it refused are not good ones).
  for (std::uint32_t seq : answered_bad) {
    bool refused = false;
    for (const TargetAck& a : acks_of(client.acks, seq)) {
      refused = refused || (a.verdict == TargetVerdict::kRejected &&
                            (a.reason == static_cast<std::uint8_t>(comm::LinkRejection::kDuplicate) ||
                             a.reason == static_cast<std::uint8_t>(comm::LinkRejection::kReordered) ||
                             a.reason == static_cast<std::uint8_t>(comm::LinkRejection::kStale) ||
                             a.reason == static_cast<std::uint8_t>(TargetRejection::kInvalid)));
    }
    CHECK_TEXT(refused, std::to_string(seq).c_str());
  }
  const tools::TargetLinkCounters n = rig.link->counters();
  CHECK_EQUAL(static_cast<std::uint64_t>(kGood), n.forwarded);
  CHECK_EQUAL(static_cast<std::uint64_t>(garbage), n.bad_magic);
  CHECK_EQUAL(static_cast<std::uint64_t>(bad_crc), n.bad_crc);
  CHECK_EQUAL(static_cast<std::uint64_t>(bad_version), n.bad_version);
  CHECK_EQUAL(static_cast<std::uint64_t>(truncated), n.truncated);
  CHECK_EQUAL(static_cast<std::uint64_t>(bad_length), n.bad_length);
  CHECK_EQUAL(static_cast<std::uint64_t>(duplicate), n.duplicate);
  CHECK_EQUAL(static_cast<std::uint64_t>(reordered), n.reordered);
  CHECK_EQUAL(static_cast<std::uint64_t>(stale), n.stale);
  CHECK_EQUAL(static_cast<std::uint64_t>(invalid), n.invalid);
  CHECK_EQUAL(0U, n.queue_full);
  CHECK_EQUAL(0U, n.unmatched);
  CHECK_EQUAL(static_cast<std::uint64_t>(2 * kGood + 1), n.datagrams);
  CHECK_EQUAL(0, client.undecodable);
  // Answered: every good one (its decision, and "met" for all accepted but the last) and the link's refusals.
  CHECK_EQUAL(n.acks_sent, client.acks.size());
  // The probe's answer carries the link's counters.
  const std::vector<TargetAck> last = acks_of(client.acks, 7);
  CHECK_EQUAL(1U, last.size());
  UNSIGNED_LONGS_EQUAL(static_cast<unsigned>(TargetRejection::kInvalid), last[0].reason);
  const comm::DropCounts d = last[0].drops;
  CHECK_EQUAL(static_cast<std::uint32_t>(2 * kGood + 1), d.received);
  CHECK_EQUAL(static_cast<std::uint32_t>(bad_crc), d.bad_crc);
  CHECK_EQUAL(static_cast<std::uint32_t>(bad_version), d.bad_version);
  CHECK_EQUAL(static_cast<std::uint32_t>(invalid), d.invalid);
  CHECK_EQUAL(static_cast<std::uint32_t>(duplicate), d.duplicate);
  CHECK_EQUAL(static_cast<std::uint32_t>(reordered), d.reordered);
  CHECK_EQUAL(static_cast<std::uint32_t>(garbage + truncated + bad_length), d.malformed);
  CHECK_EQUAL(static_cast<std::uint32_t>(stale), d.stale);
}

TEST(TargetLink, AFullInboxIsAnsweredQueueFullAndTheNumberMayBeSentAgain) {
  Rig rig;
  FakeConsumer consumer(rig.inbox, rig.events, *rig.link, false);  // not popping
  Client client(rig.link->port());
  for (std::uint32_t s = 1; s <= kTargetInbox + 1; ++s) client.send(good(s, s, 0.01));
  client.collect(300);
  const std::vector<TargetAck> last = acks_of(client.acks, kTargetInbox + 1);
  CHECK_EQUAL(1U, last.size());
  UNSIGNED_LONGS_EQUAL(static_cast<unsigned>(TargetRejection::kQueueFull), last[0].reason);
  CHECK_EQUAL(1U, last[0].drops.queue_full);
  CHECK_EQUAL(1U, client.acks.size());  // the others wait for the consumer
  consumer.set_popping(true);
  client.collect(300);                                          // the first 16 decided: room again
  client.send(good(kTargetInbox + 1, kTargetInbox + 1, 0.01));  // the refused number again: taken now
  client.collect(500);
  consumer.stop();
  CHECK_EQUAL(kTargetInbox + 1, consumer.received().size());
  const std::vector<TargetAck> again = acks_of(client.acks, kTargetInbox + 1);
  CHECK_EQUAL(2U, again.size());
  CHECK(again[1].verdict == TargetVerdict::kAccepted);
}

TEST(TargetLink, TheSequenceReferenceIsForgottenAfterTheIdleTime) {
  tools::TargetLinkOptions o;
  o.idle_reset_ms = 50;
  Rig rig(o);
  FakeConsumer consumer(rig.inbox, rig.events, *rig.link);
  Client client(rig.link->port());
  client.send(good(1000, 5000, 0.01));
  client.collect(200);             // > 50 ms of silence
  client.send(good(3, 10, 0.01));  // a restarted sender
  client.collect(200);
  consumer.stop();
  CHECK_EQUAL(2U, consumer.received().size());
  CHECK_EQUAL(1U, rig.link->counters().sequence_resets);
  CHECK(acks_of(client.acks, 3).at(0).verdict == TargetVerdict::kAccepted);
}

TEST(TargetLink, WithoutTheIdleTimeARestartedSenderIsReordered) {
  Rig rig;
  FakeConsumer consumer(rig.inbox, rig.events, *rig.link);
  Client client(rig.link->port());
  client.send(good(1000, 5000, 0.01));
  client.send(good(3, 10, 0.01));
  client.collect(300);
  consumer.stop();
  CHECK_EQUAL(1U, consumer.received().size());
  UNSIGNED_LONGS_EQUAL(33, acks_of(client.acks, 3).at(0).reason);
}

namespace {

comm::DetectionPacket detection(std::uint32_t seq, std::uint64_t stamp_us, double t_s) {
  comm::DetectionPacket p;
  p.seq = seq;
  p.timestamp_us = stamp_us;
  p.t_exposure_s = t_s;
  p.seen = {true, seq % 3 != 0};
  p.px = {game::Pixel{100.0 + seq, 200.0}, game::Pixel{300.0, 400.0 + seq}};
  return p;
}

/// The acks that answer a detection, in arrival order.
std::vector<TargetAck> detection_acks(const std::vector<TargetAck>& all) {
  std::vector<TargetAck> out;
  for (const TargetAck& a : all)
    if (a.answers == comm::MessageKind::kDetection) out.push_back(a);
  return out;
}

}  // namespace

TEST(TargetLink, DetectionsGoIntoThePlayersInboxEachAnsweredAtOnce) {
  game::DetectionInbox dets;
  tools::TargetLinkOptions o;
  o.detections = &dets;
  Rig rig(o);
  rig.link->publish_clock(77, 0.077);
  Client client(rig.link->port());
  std::vector<std::uint32_t> good_seqs;
  for (std::uint32_t i = 0; i < 6; ++i) {  // one at a time: the answers in the order sent
    const std::uint32_t seq = 100 + i;
    client.send(detection(seq, 5000U + 5000U * i, 0.1 + 0.005 * i));
    good_seqs.push_back(seq);
    if (i == 2) {
      client.send(detection(102, 99999, 0.2));  // the same number again: duplicate
      client.send(detection(101, 99999, 0.2));  // an older one: reordered
      client.send(detection(150, 15000, 0.2));  // a newer number, an old timestamp: stale
      comm::DetectionPacket nan_px = detection(151, 99999, 0.2);
      nan_px.px[1].u = std::numeric_limits<double>::quiet_NaN();
      client.send(nan_px);  // invalid, answered
      std::uint8_t b[comm::kDetectionPacketBytes];
      comm::encode_detection(detection(152, 99999, 0.2), b);
      b[40] ^= 0x04U;
      client.send_bytes(b, sizeof b);  // bad CRC: counted, not answered
      client.send(good(7, 7, 0.05));   // a target: to the controller's inbox, not the player's
    }
    client.collect(100);
  }
  client.collect(200);
  // In the player's inbox: the six good ones, in order, as sent.
  game::Detection d;
  for (const std::uint32_t seq : good_seqs) {
    CHECK_TEXT(dets.pop(d), ("detection " + std::to_string(seq) + " not in the inbox").c_str());
    UNSIGNED_LONGS_EQUAL(seq, d.frame);
    DOUBLES_EQUAL(0.1 + 0.005 * (seq - 100), d.t_exposure_s, 0.0);
    CHECK(d.seen[1] == (seq % 3 != 0));
    DOUBLES_EQUAL(100.0 + seq, d.px[0].u, 0.0);
    DOUBLES_EQUAL(400.0 + seq, d.px[1].v, 0.0);
  }
  CHECK_FALSE(dets.pop(d));
  TargetRequest r;
  CHECK(rig.inbox.pop(r));
  UNSIGNED_LONGS_EQUAL(7, r.id);
  CHECK_FALSE(rig.inbox.pop(r));
  // The answers: accepted for each good one, the reason for each refusal, with the clock.
  const std::vector<TargetAck> acks = detection_acks(client.acks);
  LONGS_EQUAL(10, acks.size());
  std::map<std::uint32_t, std::uint8_t> reason;
  for (const TargetAck& a : acks) {
    CHECK(a.tick == 77U);
    DOUBLES_EQUAL(0.077, a.motion_time_s, 0.0);
    CHECK_TEXT(reason.count(a.seq) == 0 || a.seq == 102 || a.seq == 101, "one answer a packet");
    if (a.verdict == TargetVerdict::kAccepted) {
      UNSIGNED_LONGS_EQUAL(0, a.reason);
    } else {
      CHECK(a.verdict == TargetVerdict::kRejected);
      reason[a.seq] = a.reason;
    }
  }
  int accepted = 0;
  for (const TargetAck& a : acks) accepted += a.verdict == TargetVerdict::kAccepted ? 1 : 0;
  LONGS_EQUAL(6, accepted);
  UNSIGNED_LONGS_EQUAL(static_cast<unsigned>(comm::LinkRejection::kDuplicate), reason[102]);
  UNSIGNED_LONGS_EQUAL(static_cast<unsigned>(comm::LinkRejection::kReordered), reason[101]);
  UNSIGNED_LONGS_EQUAL(static_cast<unsigned>(comm::LinkRejection::kStale), reason[150]);
  UNSIGNED_LONGS_EQUAL(static_cast<unsigned>(TargetRejection::kInvalid), reason[151]);
  CHECK(reason.count(152) == 0);
  const tools::TargetLinkCounters n = rig.link->counters();
  CHECK(n.datagrams == 12U);
  CHECK(n.detections == 11U);
  CHECK(n.detections_forwarded == 6U);
  CHECK(n.forwarded == 1U);  // the target
  CHECK(n.duplicate == 1U && n.reordered == 1U && n.stale == 1U && n.invalid == 1U && n.bad_crc == 1U);
  CHECK(n.not_taken == 0U);
}

TEST(TargetLink, ADetectionWithoutAPlayerAndATargetWhileOneIsPlayingAreRefusedNotReady) {
  {
    Rig rig;  // no player: a detection is refused
    Client client(rig.link->port());
    client.send(detection(1, 1, 0.1));
    client.collect(200);
    const std::vector<TargetAck> acks = detection_acks(client.acks);
    LONGS_EQUAL(1, acks.size());
    CHECK(acks[0].verdict == TargetVerdict::kRejected);
    UNSIGNED_LONGS_EQUAL(static_cast<unsigned>(TargetRejection::kNotReady), acks[0].reason);
    CHECK(rig.link->counters().not_taken == 1U);
  }
  game::DetectionInbox dets;
  tools::TargetLinkOptions o;
  o.detections = &dets;
  o.take_targets = false;  // the player sends the targets
  Rig rig(o);
  Client client(rig.link->port());
  client.send(good(1, 1, 0.05));
  client.collect(200);
  LONGS_EQUAL(1, client.acks.size());
  CHECK(client.acks[0].answers == comm::MessageKind::kTarget);
  UNSIGNED_LONGS_EQUAL(static_cast<unsigned>(TargetRejection::kNotReady), client.acks[0].reason);
  TargetRequest r;
  CHECK_FALSE(rig.inbox.pop(r));
  CHECK(rig.link->counters().not_taken == 1U);
  CHECK(rig.link->counters().forwarded == 0U);
}

TEST(TargetLink, AFullDetectionInboxIsAnsweredQueueFull) {
  game::DetectionInbox probe;
  std::size_t capacity = 0;
  while (probe.push(game::Detection{})) ++capacity;
  game::DetectionInbox dets;
  tools::TargetLinkOptions o;
  o.detections = &dets;
  Rig rig(o);
  Client client(rig.link->port());
  const std::size_t sent = capacity + 4;
  for (std::uint32_t i = 0; i < sent; ++i) client.send(detection(10 + i, 100U + i, 0.01 * i));
  client.collect(300);
  const std::vector<TargetAck> acks = detection_acks(client.acks);
  LONGS_EQUAL(sent, acks.size());
  std::size_t full = 0;
  for (const TargetAck& a : acks) full += a.reason == static_cast<std::uint8_t>(TargetRejection::kQueueFull) ? 1 : 0;
  LONGS_EQUAL(4, full);
  CHECK(rig.link->counters().queue_full == 4U);
  CHECK(rig.link->counters().detections_forwarded == capacity);
}

TEST(TargetLink, BadOpenArguments) {
  TargetInbox inbox;
  TargetEventQueue events;
  CHECK(tools::TargetLink::open("127.0.0.1", 70000, inbox, events).error().code == Status::kInvalidArgument);
  CHECK(tools::TargetLink::open("nowhere", 0, inbox, events).error().code == Status::kInvalidArgument);
  CHECK(tools::TargetLink::open("192.0.2.1", 0, inbox, events).error().code == Status::kIoError);  // not ours
}

// ---------------------------------------------------------------------------
// The real controller: ControllerStack in the target mode, CiA 402 master on
// the in-memory CAN bus with three simulated drives and the plant, ticked in a
// thread of the test at 1 kHz of wall time (as robotenis-fw's loop does); the
// link on its inbox and event queue; targets streamed by the test at 500 Hz,
// their t_arrive timed from the motion clock the acks carry.

namespace {

const Vec3 kReady(0.0, 0.0, 0.75);

class TickClock final : public Clock {
 public:
  void set(std::uint64_t ns) { ns_.store(ns); }

 private:
  std::uint64_t DoNowNs() const override { return ns_.load(); }
  std::atomic<std::uint64_t> ns_{0};
};

/// The firmware's loop on the simulated robot: tick, tell the link the clock, sleep to the next millisecond.
class ControllerRig {
 public:
  ControllerRig() {
    auto r = host_sim::SimulatedRobot::make(params_, host_sim::PlantOptions{}, kReady, host_sim::SimBus::kCan);
    CHECK_TEXT(r.ok(), r.ok() ? "" : r.error().context.data());
    robot_ = std::move(*r);
    CHECK(stack_->assemble(params_, ControllerConfig{}, robot_->port(), clock_).ok());
    CHECK(stack_->start_targets(kReady).ok());
    Controller& c = stack_->controller();
    Result<std::unique_ptr<tools::TargetLink>> l =
        tools::TargetLink::open("127.0.0.1", 0, c.target_inbox(), c.target_events());
    CHECK(l.ok());
    link_ = std::move(*l);
    thread_ = std::thread([this] { loop(); });
  }
  ~ControllerRig() { stop(); }
  void stop() {
    quit_.store(true);
    if (thread_.joinable()) thread_.join();
  }
  bool wait_ready() {
    for (int i = 0; i < 5000 && !ready_.load(); ++i) std::this_thread::sleep_for(std::chrono::milliseconds(1));
    return ready_.load();
  }
  tools::TargetLink& link() { return *link_; }
  /// After stop(): the controller, for its plan in force.
  const Controller& controller() const { return stack_->controller(); }

 private:
  void loop() {
    Controller& c = stack_->controller();
    auto next = std::chrono::steady_clock::now();
    for (std::uint64_t tick = 0; !quit_.load(); ++tick) {
      clock_.set(tick * stack_->period_ns());
      robot_->begin_tick(tick * 1000U);
      (void)stack_->tick();
      robot_->advance(tick * 1000U);
      link_->publish_clock(c.telemetry().tick, c.motion_time_s());
      if (c.mode() == SequencerMode::kMotion && c.signals().plan.path != nullptr) ready_.store(true);
      next += std::chrono::milliseconds(1);
      std::this_thread::sleep_until(next);
    }
  }

  RobotParams params_{};
  std::unique_ptr<host_sim::SimulatedRobot> robot_;
  TickClock clock_;
  std::unique_ptr<ControllerStack> stack_ = std::make_unique<ControllerStack>();
  std::unique_ptr<tools::TargetLink> link_;
  std::atomic<bool> quit_{false}, ready_{false};
  std::thread thread_;
};

/// The motion clock now, from the last ack: its clock plus the wall time since it came.
struct MotionClock {
  double at_ack_s = 0.0;
  std::chrono::steady_clock::time_point ack_time;
  double now_s() const {
    return at_ack_s + std::chrono::duration<double>(std::chrono::steady_clock::now() - ack_time).count();
  }
};

}  // namespace

TEST_GROUP(TargetLinkOnTheController){};

TEST(TargetLinkOnTheController, AStreamAt500HzWithBadPacketsMixedIn) {
  ControllerRig rig;
  CHECK_TEXT(rig.wait_ready(), "the controller never held at the ready point");
  std::this_thread::sleep_for(std::chrono::milliseconds(50));  // the motion clock runs from the first tick ready
  Client client(rig.link().port());
  // Ask the motion clock: a target at t = 0 is refused (not in the future), with the clock.
  TargetPacket ask = good(1, 1, 0.0);
  ask.t_arrive_s = 0.0;
  client.send(ask);
  client.collect(200);
  CHECK_EQUAL(1U, client.acks.size());
  UNSIGNED_LONGS_EQUAL(static_cast<unsigned>(TargetRejection::kNotInFuture), client.acks[0].reason);
  MotionClock mc{client.acks[0].motion_time_s, client.arrival[0]};
  CHECK_TEXT(mc.at_ack_s > 0.0,
             ("tick " + std::to_string(client.acks[0].tick) + " clock " + std::to_string(mc.at_ack_s)).c_str());

  constexpr int kGood = 1000;
  std::map<std::uint32_t, Vec3> sent;  // the good ones: where they asked the robot to be
  std::map<std::uint32_t, bool> outside;
  int garbage = 0, bad_crc = 0, bad_version = 0, truncated = 0, stale = 0, reordered = 0;
  const auto start = std::chrono::steady_clock::now();
  auto next = start;
  double stroke_arrive_s = 0.0;
  // A sender that watches its acks: at most kWindow targets without an answer, so that the inbox (16)
  // never fills when this machine's load stalls the tick thread (which runs without real-time priority here).
  constexpr std::size_t kWindow = 8;
  std::set<std::uint32_t> unanswered;
  std::size_t seen = 0;
  const auto take_answers = [&] {
    for (; seen < client.acks.size(); ++seen) unanswered.erase(client.acks[seen].seq);
  };
  std::map<std::uint32_t, std::chrono::steady_clock::time_point> sent_at;
  for (int i = 0; i < kGood; ++i) {
    const auto seq = static_cast<std::uint32_t>(10 + 2 * i);
    const std::uint64_t stamp = 100U + 10U * static_cast<std::uint64_t>(i);
    for (take_answers(); unanswered.size() >= kWindow; take_answers()) client.collect(1);
    // As a vision computer refines its estimate of where the ball will be: strokes of 100 packets
    // (0.2 s) aiming at one point 10 cm from the ready point and one arrival time, 0.35 s after the
    // stroke began, the point jittering by a millimetre; every tenth packet far below the workspace.
    const int stroke = i / 100;
    if (i % 100 == 0) stroke_arrive_s = mc.now_s() + 0.35;
    TargetPacket p = good(seq, stamp, 0.1 * std::cos(stroke) + 0.001 * std::sin(7.0 * i));
    p.p_m.y() = 0.1 * std::sin(stroke);
    p.p_m.z() = i % 10 == 5 ? 3.0 : 0.75 + 0.001 * std::cos(5.0 * i);
    p.v_m_s = Vec3::Zero();
    p.t_arrive_s = stroke_arrive_s;
    sent_at[seq] = std::chrono::steady_clock::now();
    unanswered.insert(seq);
    client.send(p);
    sent[seq] = p.p_m;
    outside[seq] = i % 10 == 5;
    std::uint8_t b[comm::kTargetPacketBytes];
    comm::encode_target(good(seq + 1, stamp + 5, 0.0), b);
    switch (i % 6) {
      case 0: {
        const std::uint8_t junk[] = {'R', 'T', 'T', 'X', 0, 0};
        client.send_bytes(junk, sizeof junk);
        ++garbage;
        break;
      }
      case 1:
        b[50] ^= 0x01U;
        client.send_bytes(b, sizeof b);
        ++bad_crc;
        break;
      case 2:
        b[4] = 0;
        client.send_bytes(b, sizeof b);
        ++bad_version;
        break;
      case 3:
        client.send_bytes(b, 79);
        ++truncated;
        break;
      case 4:
        client.send(good(seq + 1, stamp, 0.0));
        ++stale;
        break;
      default:
        client.send(good(seq - 1, stamp + 1, 0.0));
        ++reordered;
        break;
    }
    client.drain();
    if (!client.acks.empty()) {
      const TargetAck& a = client.acks.back();
      mc = MotionClock{a.motion_time_s, client.arrival.back()};  // decided a tick or two before it came
    }
    next += std::chrono::microseconds(2000);
    std::this_thread::sleep_until(next);
  }
  const double stream_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  client.collect(500);
  rig.stop();

  // Every good one: the controller's decision, in one of the shapes it can take: accepted (later perhaps
  // superseded by a newer one, or met), rejected with the planner's reason, or superseded unplanned (a newer
  // target came in the same tick: newest wins).
  std::uint32_t last_accepted = 0;
  int accepted = 0, rejected = 0, unplanned = 0, refused_feasible = 0;
  for (const auto& [seq, p] : sent) {
    const std::vector<TargetAck> a = acks_of(client.acks, seq);
    CHECK_TEXT(!a.empty() && a.size() <= 2, (std::to_string(seq) + ": " + std::to_string(a.size()) + " acks").c_str());
    if (a[0].verdict == TargetVerdict::kAccepted) {
      ++accepted;
      last_accepted = seq;
      CHECK_TEXT(!outside[seq], std::to_string(seq).c_str());
      CHECK(a.size() == 1 || a[1].verdict == TargetVerdict::kSuperseded || a[1].verdict == TargetVerdict::kMet);
    } else if (a[0].verdict == TargetVerdict::kRejected) {
      ++rejected;
      CHECK_EQUAL(1U, a.size());
      if (!outside[seq] && refused_feasible++ < 5) {
        std::printf("\n  seq %u rejected: %s (motion clock %.4f)", seq, comm::reason_name(a[0].reason),
                    a[0].motion_time_s);
      }
      if (outside[seq]) {
        UNSIGNED_LONGS_EQUAL(static_cast<unsigned>(TargetRejection::kOutsideWorkspace), a[0].reason);
      }
    } else {
      ++unplanned;
      CHECK_TEXT(a[0].verdict == TargetVerdict::kSuperseded && a.size() == 1, std::to_string(seq).c_str());
    }
  }
  CHECK_EQUAL(0, refused_feasible);
  CHECK(accepted > 0);  // how many depends on how often the tick found two in the inbox (the machine)
  CHECK(rejected > 0);
  // The ack is the controller's: the plan in force goes through the last accepted target.
  const Vec3 through = rig.controller().target_planner().in_force().piece(0).end();
  CHECK_TEXT((through - sent[last_accepted]).norm() < 1e-9, "the plan in force is not the last accepted target");

  const tools::TargetLinkCounters n = rig.link().counters();
  CHECK_EQUAL(static_cast<std::uint64_t>(kGood + 1), n.forwarded);  // and the clock probe
  CHECK_EQUAL(static_cast<std::uint64_t>(garbage), n.bad_magic);
  CHECK_EQUAL(static_cast<std::uint64_t>(bad_crc), n.bad_crc);
  CHECK_EQUAL(static_cast<std::uint64_t>(bad_version), n.bad_version);
  CHECK_EQUAL(static_cast<std::uint64_t>(truncated), n.truncated);
  CHECK_EQUAL(static_cast<std::uint64_t>(stale), n.stale);
  CHECK_EQUAL(static_cast<std::uint64_t>(reordered), n.reordered);
  CHECK_EQUAL(0U, n.queue_full + n.invalid + n.duplicate + n.bad_length + n.bad_flags + n.unmatched);
  CHECK_EQUAL(static_cast<std::uint64_t>(2 * kGood + 1), n.datagrams);
  CHECK_EQUAL(n.acks_sent, client.acks.size());
  // The time from a target's sending to its decision's ack (printed, not asserted: a figure for the README).
  std::vector<double> latency_ms;
  for (std::size_t k = 0; k < client.acks.size(); ++k) {
    const auto it = sent_at.find(client.acks[k].seq);
    if (it == sent_at.end() || client.acks[k].verdict == TargetVerdict::kMet) continue;
    if (acks_of(client.acks, client.acks[k].seq)[0].verdict != client.acks[k].verdict) continue;  // the first only
    latency_ms.push_back(1e3 * std::chrono::duration<double>(client.arrival[k] - it->second).count());
  }
  std::sort(latency_ms.begin(), latency_ms.end());
  if (!latency_ms.empty()) {
    std::printf("\n  send to decision ack [ms]: median %.3f, p99 %.3f, max %.3f (%zu acks)",
                latency_ms[latency_ms.size() / 2], latency_ms[latency_ms.size() * 99 / 100], latency_ms.back(),
                latency_ms.size());
  }
  std::printf(
      "\n  controller: %d targets (+%d bad) in %.3f s: %.0f targets/s; %d accepted, %d rejected, %d superseded "
      "unplanned\n",
      kGood, kGood, stream_s, kGood / stream_s, accepted, rejected, unplanned);
}

// ---------------------------------------------------------------------------
// robotenis send-target, the reference client, against the link and the stand-in consumer.

namespace {

struct Run {
  int status = -1;
  std::string out;
};

Run run_cli(const std::string& args) {
  Run r;
  const std::string cmd = std::string(ROBOTENIS_CLI_PATH) + " " + args + " 2>&1";
  FILE* p = popen(cmd.c_str(), "r");
  if (p == nullptr) return r;
  char buf[512];
  while (std::fgets(buf, sizeof buf, p) != nullptr) r.out += buf;
  const int st = pclose(p);
  r.status = WIFEXITED(st) ? WEXITSTATUS(st) : -1;
  return r;
}

}  // namespace

TEST_GROUP(SendTarget){};

TEST(SendTarget, ExitStatusesAndTheStream) {
  Rig rig;
  FakeConsumer consumer(rig.inbox, rig.events, *rig.link);
  const std::string at = "127.0.0.1:" + std::to_string(rig.link->port());
  Run r = run_cli("send-target " + at + " 0.05 0 0.8 1.5 0 0 0 --seq 100");
  CHECK_EQUAL_TEXT(0, r.status, r.out.c_str());
  STRCMP_CONTAINS("seq 100 accepted", r.out.c_str());
  r = run_cli("send-target " + at + " -0.05 0 0.8 1.5 0 0 0 --seq 101");  // the consumer refuses x < 0
  CHECK_EQUAL_TEXT(3, r.status, r.out.c_str());
  STRCMP_CONTAINS("rejected: outside the workspace (code 5)", r.out.c_str());
  r = run_cli("send-target " + at + " 0.05 0 0.8 1.5 0 0 0 --seq 101");  // the same number again: refused
  CHECK_EQUAL_TEXT(3, r.status, r.out.c_str());
  STRCMP_CONTAINS("duplicate (code 32)", r.out.c_str());
  r = run_cli("send-target " + at + " 0.05 0 0.8 1.5 0 0 0 --seq 200 --repeat 1000 --rate 1000");
  // Every one answered; accepted, or (when this machine's load stalls the consumer thread for more than
  // 16 packets) refused as the inbox was full: the only rejection the stand-in makes of x >= 0.
  STRCMP_CONTAINS("1000 sent", r.out.c_str());
  STRCMP_CONTAINS(" rejected, 0 unanswered", r.out.c_str());
  const std::size_t reasons = r.out.find("\n  rejected ");
  const bool only_queue_full = reasons != std::string::npos &&
                               r.out.find("\n  rejected ", reasons + 1) == std::string::npos &&
                               r.out.find("target queue full (code 11)") != std::string::npos;
  CHECK_TEXT((r.status == 0 && reasons == std::string::npos) || (r.status == 3 && only_queue_full), r.out.c_str());
  std::printf("\n  %s", r.out.c_str());
  r = run_cli("send-target " + at + " 0.05 0 nan 1.5 0 0 0");
  CHECK_EQUAL_TEXT(2, r.status, r.out.c_str());
  STRCMP_CONTAINS("Z", r.out.c_str());
  r = run_cli("send-target 127.0.0.1 0.05 0 0.8 1.5 0 0 0");
  CHECK_EQUAL_TEXT(2, r.status, r.out.c_str());
  consumer.stop();
  // 100, 101 and the stream (less any refused for a full inbox); not the duplicate, not the bad input.
  CHECK_EQUAL(1002U - rig.link->counters().queue_full, consumer.received().size());
  // Nobody listening: no answer, exit 1.
  const int port = rig.link->port();
  rig.link.reset();
  r = run_cli("send-target 127.0.0.1:" + std::to_string(port) + " 0.05 0 0.8 1.5 0 0 0 --timeout-ms 100");
  CHECK_EQUAL_TEXT(1, r.status, r.out.c_str());
  STRCMP_CONTAINS("no acknowledgement", r.out.c_str());
}
