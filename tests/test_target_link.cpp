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
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <limits>
#include <map>
#include <string>
#include <thread>
#include <vector>

#include "comm/target_protocol.hpp"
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

TEST(TargetLink, BadOpenArguments) {
  TargetInbox inbox;
  TargetEventQueue events;
  CHECK(tools::TargetLink::open("127.0.0.1", 70000, inbox, events).error().code == Status::kInvalidArgument);
  CHECK(tools::TargetLink::open("nowhere", 0, inbox, events).error().code == Status::kInvalidArgument);
  CHECK(tools::TargetLink::open("192.0.2.1", 0, inbox, events).error().code == Status::kIoError);  // not ours
}
