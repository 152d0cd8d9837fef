// robotenis send-target ADDR:PORT X Y Z T_ARRIVE VX VY VZ [--repeat N --rate HZ] [--seq S] [--timeout-ms T]
//
// The reference client of the target protocol (docs/target-protocol.md): sends
// a target to robotenis-fw --targets-udp and waits for the controller's
// acknowledgement. With --repeat N it streams N packets (the same target, the
// sequence number and timestamp advancing) at --rate HZ and reports what came
// back and the round-trip times it measured (from the timestamp each ack echoes).
//
// Exit status: 0 accepted (every one), 3 rejected (the reason is printed; any
// one of a stream), 1 no answer within the timeout (or a socket error), 2 bad
// input (nothing sent).
#include <arpa/inet.h>
#include <netinet/in.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <map>
#include <memory>
#include <string>
#include <thread>
#include <vector>

#include "comm/target_protocol.hpp"
#include "commands.hpp"
#include "config/parse.hpp"
#include "tools/cli/cli_main.hpp"
#include "tools/fw/target_link.hpp"

namespace robotenis::tools {
namespace {

constexpr const char* kProg = "robotenis send-target";

struct SendOptions {
  std::string endpoint;
  std::vector<std::string> values;  // X Y Z T_ARRIVE VX VY VZ
  int repeat = 1;
  double rate_hz = 100.0;
  long long seq = -1;  // -1: from the wall clock, so that consecutive runs are newer
  int timeout_ms = 1000;
};

std::uint64_t steady_us() {
  return static_cast<std::uint64_t>(
      std::chrono::duration_cast<std::chrono::microseconds>(std::chrono::steady_clock::now().time_since_epoch())
          .count());
}

Result<comm::TargetPacket> target_of(const SendOptions& o) {
  static const char* const names[7] = {"X", "Y", "Z", "T_ARRIVE", "VX", "VY", "VZ"};
  if (o.values.size() != 7) {
    return make_error(Status::kInvalidArgument, "expected X Y Z T_ARRIVE VX VY VZ (7 numbers), got %zu",
                      o.values.size());
  }
  double v[7];
  for (std::size_t k = 0; k < 7; ++k) {
    ROBOTENIS_ASSIGN_OR_RETURN(v[k], config::parse_number(o.values[k], names[k]));
  }
  comm::TargetPacket p;
  p.p_m = Vec3(v[0], v[1], v[2]);
  p.t_arrive_s = v[3];
  p.v_m_s = Vec3(v[4], v[5], v[6]);
  if (!comm::check_fields(p)) {
    return make_error(Status::kInvalidArgument,
                      "outside the protocol's bounds: |X|,|Y|,|Z| <= %g m, 0 <= T_ARRIVE <= %g s, |V| <= %g m/s",
                      comm::kMaxAbsPosition_m, comm::kMaxTArrive_s, comm::kMaxAbsVelocity_m_s);
  }
  if (o.seq < -1 || o.seq > 0xFFFFFFFFLL) return make_error(Status::kInvalidArgument, "--seq: must be in 0..2^32-1");
  const auto wall_ms =
      std::chrono::duration_cast<std::chrono::milliseconds>(std::chrono::system_clock::now().time_since_epoch())
          .count();
  p.seq = static_cast<std::uint32_t>(o.seq >= 0 ? o.seq : wall_ms & 0xFFFFFFFFLL);
  return p;
}

/// What came back for a stream.
struct Tally {
  std::map<std::uint32_t, comm::TargetAck> decision;  // by seq: accepted or rejected
  std::vector<double> rtt_ms;                         // per decision
  comm::TargetAck last;
  bool any = false;
};

void take_acks(int fd, Tally& t, std::uint32_t first, std::uint32_t count) {
  std::array<std::uint8_t, 256> b{};
  for (;;) {
    const ssize_t n = recv(fd, b.data(), b.size(), MSG_DONTWAIT);
    if (n < 0) return;
    comm::TargetAck a;
    if (comm::decode_ack(b.data(), static_cast<std::size_t>(n), a) != comm::DecodeError::kNone) continue;
    const std::uint64_t now = steady_us();
    t.last = a;
    t.any = true;
    if (a.seq - first >= count) continue;  // not one of ours
    if (a.verdict != TargetVerdict::kAccepted && a.verdict != TargetVerdict::kRejected) continue;
    if (t.decision.emplace(a.seq, a).second) t.rtt_ms.push_back(1e-3 * static_cast<double>(now - a.timestamp_us));
  }
}

double percentile(std::vector<double> v, double q) {
  if (v.empty()) return 0.0;
  std::sort(v.begin(), v.end());
  const auto i = static_cast<std::size_t>(std::lround(q * static_cast<double>(v.size() - 1)));
  return v[std::min(i, v.size() - 1)];
}

int report(const SendOptions& o, const Tally& t, std::uint32_t first, double send_s) {
  const auto count = static_cast<std::uint32_t>(o.repeat);
  std::size_t accepted = 0;
  std::map<std::uint8_t, std::size_t> rejected;
  for (const auto& [seq, a] : t.decision) {
    if (a.verdict == TargetVerdict::kAccepted) ++accepted;
    if (a.verdict == TargetVerdict::kRejected) ++rejected[a.reason];
  }
  const std::size_t unanswered = count - t.decision.size();
  if (o.repeat == 1) {
    if (t.decision.empty()) {
      std::fprintf(stderr, "%s: error: no acknowledgement of seq %u from %s within %d ms\n", kProg, first,
                   o.endpoint.c_str(), o.timeout_ms);
      return kExitFailure;
    }
    const comm::TargetAck& a = t.decision.begin()->second;
    const bool ok = a.verdict == TargetVerdict::kAccepted;
    if (ok) {
      std::printf("seq %u accepted", a.seq);
    } else {
      std::printf("seq %u rejected: %s (code %u)", a.seq, comm::reason_name(a.reason), a.reason);
    }
    std::printf(" at tick %llu, motion clock %.6f s, round trip %.3f ms\n", static_cast<unsigned long long>(a.tick),
                a.motion_time_s, t.rtt_ms.front());
    return ok ? 0 : kExitStopped;
  }
  std::printf("%s: %d sent in %.3f s (%.0f /s): %zu accepted, %zu rejected, %zu unanswered\n", kProg, o.repeat, send_s,
              static_cast<double>(o.repeat) / send_s, accepted, t.decision.size() - accepted, unanswered);
  for (const auto& [reason, n] : rejected)
    std::printf("  rejected %zu: %s (code %u)\n", n, comm::reason_name(reason), reason);
  if (!t.rtt_ms.empty()) {
    std::printf("  round trip [ms]: median %.3f, p99 %.3f, max %.3f\n", percentile(t.rtt_ms, 0.5),
                percentile(t.rtt_ms, 0.99), percentile(t.rtt_ms, 1.0));
  }
  if (t.any) {
    const comm::DropCounts& d = t.last.drops;
    std::printf(
        "  receiver: %u received, dropped %u malformed, %u bad CRC, %u bad version, %u invalid, %u stale, "
        "%u duplicate, %u reordered, %u queue full; motion clock %.6f s\n",
        d.received, d.malformed, d.bad_crc, d.bad_version, d.invalid, d.stale, d.duplicate, d.reordered, d.queue_full,
        t.last.motion_time_s);
  }
  if (unanswered > 0) return kExitFailure;
  return accepted == t.decision.size() ? 0 : kExitStopped;
}

Result<int> run_send_target(const SendOptions& o) {
  ROBOTENIS_ASSIGN_OR_RETURN(const UdpEndpoint to, parse_udp_endpoint(o.endpoint, "ADDR:PORT", 1));
  ROBOTENIS_ASSIGN_OR_RETURN(comm::TargetPacket p, target_of(o));
  if (o.repeat < 1 || o.repeat > 10000000) return make_error(Status::kInvalidArgument, "--repeat: must be >= 1");
  if (!(o.rate_hz > 0.0 && o.rate_hz <= 100000.0)) {
    return make_error(Status::kInvalidArgument, "--rate: must be in (0, 100000] Hz");
  }
  if (o.timeout_ms < 1 || o.timeout_ms > 60000) return make_error(Status::kInvalidArgument, "--timeout-ms: 1..60000");
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_port = htons(static_cast<std::uint16_t>(to.port));
  (void)inet_pton(AF_INET, to.address.c_str(), &a.sin_addr);
  const int fd = socket(AF_INET, SOCK_DGRAM | SOCK_CLOEXEC, 0);
  if (fd < 0) return run_time_failure(make_error(Status::kIoError, "UDP socket: %s", std::strerror(errno)));
  const int big = 1 << 20;
  (void)setsockopt(fd, SOL_SOCKET, SO_RCVBUF, &big, sizeof big);
  const std::uint32_t first = p.seq;
  Tally t;
  const auto period = std::chrono::duration<double>(1.0 / o.rate_hz);
  const auto start = std::chrono::steady_clock::now();
  for (int i = 0; i < o.repeat; ++i) {
    std::this_thread::sleep_until(start + std::chrono::duration_cast<std::chrono::steady_clock::duration>(period * i));
    p.seq = first + static_cast<std::uint32_t>(i);
    p.timestamp_us = steady_us();
    std::uint8_t b[comm::kTargetPacketBytes];
    comm::encode_target(p, b);
    if (sendto(fd, b, sizeof b, 0, reinterpret_cast<const sockaddr*>(&a), sizeof a) < 0) {
      const int e = errno;
      close(fd);
      return run_time_failure(
          make_error(Status::kIoError, "cannot send to %s (%s)", o.endpoint.c_str(), std::strerror(e)));
    }
    take_acks(fd, t, first, static_cast<std::uint32_t>(o.repeat));
  }
  const double send_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  pollfd pf{fd, POLLIN, 0};
  while (t.decision.size() < static_cast<std::size_t>(o.repeat) && poll(&pf, 1, o.timeout_ms) > 0) {
    take_acks(fd, t, first, static_cast<std::uint32_t>(o.repeat));
  }
  close(fd);
  return report(o, t, first, send_s);
}

}  // namespace

void add_send_target_command(CLI::App& app, Commands& commands) {
  auto o = std::make_shared<SendOptions>();
  CLI::App* c = app.add_subcommand(
      "send-target",
      "Send a target to robotenis-fw --targets-udp and wait for the controller's answer (docs/target-protocol.md)");
  c->add_option("endpoint", o->endpoint, "ADDR:PORT of robotenis-fw's --targets-udp")->required();
  c->add_option(
       "target", o->values,
       "X Y Z [m] T_ARRIVE [s, on the motion clock] VX VY VZ [m/s]: be at (X,Y,Z) at T_ARRIVE with that velocity")
      ->expected(7)
      ->required();
  c->add_option("--repeat", o->repeat, "send the target N times, the sequence number advancing (default 1)");
  c->add_option("--rate", o->rate_hz, "packets per second with --repeat (default 100)");
  c->add_option("--seq", o->seq, "the first sequence number (default: the wall clock in ms, mod 2^32)");
  c->add_option("--timeout-ms", o->timeout_ms, "wait this long for the answers after the last packet (default 1000)");
  commands.push_back({c, [o] { return run_send_target(*o); }});
}

}  // namespace robotenis::tools
