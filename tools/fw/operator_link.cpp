#include "tools/fw/operator_link.hpp"

#include <arpa/inet.h>
#include <netinet/in.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <csignal>
#include <cstdio>
#include <cstring>

#include "tools/fw/udp_socket.hpp"

namespace robotenis::tools {
namespace {

constexpr int kPollMs = 100;              // the receiver looks at quit_ this often
constexpr int kAnswerWaitMs = 500;        // the loop answers within a tick; this is a dead loop
constexpr std::size_t kQuotedBytes = 16;  // of a bad datagram, quoted in the reply

std::atomic<bool> g_reset_signal{false};
static_assert(std::atomic<bool>::is_always_lock_free, "a signal handler may only touch lock-free atomics");

extern "C" void on_reset_signal(int) { g_reset_signal.store(true, std::memory_order_relaxed); }

/// The datagram's text, printable, for an error message.
std::string quoted(const char* data, std::size_t size) {
  std::string s;
  for (std::size_t i = 0; i < size && i < kQuotedBytes; ++i) {
    const auto c = static_cast<unsigned char>(data[i]);
    if (c >= 0x20 && c < 0x7F) {
      s += static_cast<char>(c);
    } else {
      char hex[8];
      (void)std::snprintf(hex, sizeof hex, "\\x%02x", c);
      s += hex;
    }
  }
  if (size > kQuotedBytes) s += "...";
  return s;
}

}  // namespace

const char* to_string(OperatorCommand c) {
  switch (c) {
    case OperatorCommand::kNone: return "none";
    case OperatorCommand::kReset: return "RESET";
    case OperatorCommand::kStop: return "STOP";
    case OperatorCommand::kStatus: return "STATUS";
  }
  return "unknown";
}

Result<OperatorCommand> parse_operator_command(const char* data, std::size_t size) {
  if (data == nullptr || size == 0) return make_error(Status::kInvalidArgument, "bad command: empty datagram");
  if (size > kMaxCommandBytes) {
    return make_error(Status::kInvalidArgument, "bad command: %zu bytes, more than %zu", size, kMaxCommandBytes);
  }
  std::size_t n = size;
  if (n > 0 && data[n - 1] == '\n') --n;
  if (n > 0 && data[n - 1] == '\r') --n;
  const std::string word(data, n);
  if (word == "RESET") return OperatorCommand::kReset;
  if (word == "STOP") return OperatorCommand::kStop;
  if (word == "STATUS") return OperatorCommand::kStatus;
  return make_error(Status::kInvalidArgument, "bad command: '%s' (expected RESET, STOP or STATUS)",
                    quoted(data, size).c_str());
}

Result<std::unique_ptr<OperatorLink>> OperatorLink::open(const std::string& address, int port) {
  ROBOTENIS_ASSIGN_OR_RETURN(const BoundUdp udp, bind_udp(address, port, "--udp-port", "--udp-address"));
  std::unique_ptr<OperatorLink> link(new OperatorLink(udp.fd, udp.port));
  link->thread_ = std::thread([l = link.get()] { l->receive_loop(); });
  return link;
}

OperatorLink::OperatorLink(int fd, int port) : fd_(fd), port_(port) {}

OperatorLink::~OperatorLink() {
  quit_.store(true);
  if (thread_.joinable()) thread_.join();
  if (fd_ >= 0) close(fd_);
}

bool OperatorLink::take(OperatorCommand& cmd) {
  const std::uint32_t seq = request_seq_.load(std::memory_order_acquire);
  if (seq == taken_seq_.load(std::memory_order_relaxed)) return false;
  taken_seq_.store(seq, std::memory_order_relaxed);
  cmd = static_cast<OperatorCommand>(request_cmd_.load(std::memory_order_relaxed));
  return true;
}

void OperatorLink::answer(const char* text) {
  (void)std::snprintf(answer_.data(), answer_.size(), "%s", text);
  done_seq_.store(taken_seq_.load(std::memory_order_relaxed), std::memory_order_release);
}

OperatorLinkCounters OperatorLink::counters() const {
  return {datagrams_.load(), bad_.load(), commands_.load(), busy_.load()};
}

void OperatorLink::reply(const void* peer, unsigned peer_len, const char* text) const {
  // A lost reply is the sender's to notice (UDP); the command stands either way.
  (void)sendto(fd_, text, std::strlen(text), MSG_DONTWAIT, static_cast<const sockaddr*>(peer), peer_len);
}

void OperatorLink::serve(const char* data, std::size_t size, const void* peer, unsigned peer_len) {
  ++datagrams_;
  const Result<OperatorCommand> cmd = parse_operator_command(data, size);
  if (!cmd.ok()) {
    ++bad_;
    reply(peer, peer_len, (std::string("ERR ") + cmd.error().context.data() + "\n").c_str());
    return;
  }
  const std::uint32_t seq = request_seq_.load(std::memory_order_relaxed);
  if (done_seq_.load(std::memory_order_acquire) != seq) {
    ++busy_;
    reply(peer, peer_len, "ERR busy: the controller has not answered the previous command\n");
    return;
  }
  ++commands_;
  request_cmd_.store(static_cast<std::uint8_t>(*cmd), std::memory_order_relaxed);
  request_seq_.store(seq + 1, std::memory_order_release);
  for (int waited = 0; waited < kAnswerWaitMs; ++waited) {
    if (done_seq_.load(std::memory_order_acquire) == seq + 1) {
      reply(peer, peer_len, (std::string(answer_.data()) + "\n").c_str());
      return;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
  }
  reply(peer, peer_len, "ERR timeout: the controller did not answer within 500 ms\n");
}

void OperatorLink::receive_loop() {
  std::array<char, kMaxCommandBytes + 1> buf{};  // one more: a longer datagram is seen as too long
  while (!quit_.load()) {
    pollfd p{fd_, POLLIN, 0};
    if (poll(&p, 1, kPollMs) <= 0) continue;
    sockaddr_in peer{};
    socklen_t peer_len = sizeof peer;
    const ssize_t n =
        recvfrom(fd_, buf.data(), buf.size(), MSG_DONTWAIT | MSG_TRUNC, reinterpret_cast<sockaddr*>(&peer), &peer_len);
    if (n < 0) continue;
    // MSG_TRUNC: n is the datagram's real length, even beyond the buffer.
    const auto size = static_cast<std::size_t>(n);
    serve(buf.data(), size, &peer, peer_len);
  }
}

void install_reset_signal() {
  struct sigaction sa {};
  sa.sa_handler = on_reset_signal;
  sigemptyset(&sa.sa_mask);
  sa.sa_flags = SA_RESTART;
  (void)sigaction(SIGUSR1, &sa, nullptr);
}

bool take_reset_signal() { return g_reset_signal.exchange(false, std::memory_order_relaxed); }

}  // namespace robotenis::tools
