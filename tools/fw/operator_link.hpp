// The operator's commands to robotenis-fw: a small text protocol over UDP, and
// SIGUSR1. A receiver thread owns the socket; the real-time loop takes at most
// one command per tick from a single-slot mailbox (atomics only, no lock, no
// allocation on the loop's side) and leaves its answer there, which the
// receiver sends back.
//
// The protocol (one command a datagram, ASCII, at most kMaxCommandBytes bytes,
// an optional trailing "\n" or "\r\n"; case matters):
//   RESET    after a stop: reset the drives' faults, enable them again holding
//            where the robot stands, fly the motion again from the approach
//   STOP     a controlled stop (the process keeps running, waiting for RESET)
//   STATUS   the controller's mode, the last stop's reason and the counters
// Every reply is one datagram: "OK <what was done or the status>\n" or
// "ERR <reason>\n". A datagram that is not a command ("ERR bad command: ...")
// is counted and answered and never reaches the controller: it cannot move the
// robot. SIGUSR1 is RESET without a reply.
#pragma once

#include <sys/types.h>

#include <array>
#include <atomic>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <string>
#include <thread>

#include "core/status.hpp"

namespace robotenis::tools {

enum class OperatorCommand : std::uint8_t { kNone = 0, kReset, kStop, kStatus };

const char* to_string(OperatorCommand c);

inline constexpr std::size_t kMaxCommandBytes = 64;
inline constexpr std::size_t kMaxAnswerBytes = 256;

/// One datagram's command, or why it is none (the error's context says what was wrong).
Result<OperatorCommand> parse_operator_command(const char* data, std::size_t size);

/// What the link saw; read from any thread.
struct OperatorLinkCounters {
  std::uint64_t datagrams = 0;  // received
  std::uint64_t bad = 0;        // not a command (answered ERR, never passed on)
  std::uint64_t commands = 0;   // passed on to the loop
  std::uint64_t busy = 0;       // refused: the previous command was not answered yet
};

class OperatorLink {
 public:
  /// Binds a UDP socket to `address`:`port` (port 0: any free port) and starts the receiver.
  /// @retval kInvalidArgument  a bad address or port
  /// @retval kIoError          the socket could not be opened or bound
  static Result<std::unique_ptr<OperatorLink>> open(const std::string& address, int port);
  ~OperatorLink();
  OperatorLink(const OperatorLink&) = delete;
  OperatorLink& operator=(const OperatorLink&) = delete;

  /// The bound port.
  int port() const { return port_; }

  /// The loop's side: a command waiting for it, if any. After taking one, the
  /// loop must answer() it (the next command waits for that).
  bool take(OperatorCommand& cmd);
  /// The answer to the command taken last ("OK ..." or "ERR ..."); cut to kMaxAnswerBytes - 1.
  void answer(const char* text);

  OperatorLinkCounters counters() const;

 private:
  OperatorLink(int fd, int port);
  void receive_loop();
  void serve(const char* data, std::size_t size, const void* peer, unsigned peer_len);
  void reply(const void* peer, unsigned peer_len, const char* text) const;

  int fd_ = -1;
  int port_ = 0;
  std::atomic<bool> quit_{false};
  // The mailbox: the receiver posts (request_seq_ + 1) after writing
  // request_cmd_; the loop answers by writing answer_ and then done_seq_.
  std::atomic<std::uint8_t> request_cmd_{0};
  std::atomic<std::uint32_t> request_seq_{0};
  std::atomic<std::uint32_t> taken_seq_{0};  // the loop's own: last taken
  std::atomic<std::uint32_t> done_seq_{0};
  std::array<char, kMaxAnswerBytes> answer_{};
  std::atomic<std::uint64_t> datagrams_{0}, bad_{0}, commands_{0}, busy_{0};
  std::thread thread_;
};

/// SIGUSR1 -> a pending RESET; install once, before the loop.
void install_reset_signal();
/// True once per SIGUSR1 received (the flag is cleared by reading it).
bool take_reset_signal();

}  // namespace robotenis::tools
