// robotenis-fwcmd: sends one operator command to a running robotenis-fw over
// UDP (the protocol of tools/fw/operator_link.hpp) and prints its reply.
//
//   robotenis-fwcmd --port P [--address A] [--timeout-ms T] COMMAND
//   robotenis-fwcmd --port P --raw TEXT      (any datagram, e.g. to see a bad one refused)
//
// Exit status: 0 the reply is "OK ...", 3 it is "ERR ..." (the command was
// refused; the reason is printed), 1 no reply in time or a socket error, 2 bad input.
#include <arpa/inet.h>
#include <netinet/in.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <string>

#include <CLI/CLI.hpp>

#include "tools/cli/cli_main.hpp"

namespace {

constexpr const char* kProg = "robotenis-fwcmd";

struct Options {
  int port = 0;
  std::string address = "127.0.0.1", command, raw;
  int timeout_ms = 2000;
};

int ask(const Options& o) {
  sockaddr_in to{};
  to.sin_family = AF_INET;
  to.sin_port = htons(static_cast<std::uint16_t>(o.port));
  if (inet_pton(AF_INET, o.address.c_str(), &to.sin_addr) != 1) {
    std::fprintf(stderr, "%s: error: --address: '%s' is not an IPv4 address\n", kProg, o.address.c_str());
    return robotenis::tools::kExitBadInput;
  }
  const std::string text = o.raw.empty() ? o.command : o.raw;
  const int fd = socket(AF_INET, SOCK_DGRAM | SOCK_CLOEXEC, 0);
  if (fd < 0 || sendto(fd, text.data(), text.size(), 0, reinterpret_cast<const sockaddr*>(&to), sizeof to) < 0) {
    std::fprintf(stderr, "%s: error: cannot send to %s:%d (%s)\n", kProg, o.address.c_str(), o.port,
                 std::strerror(errno));
    if (fd >= 0) close(fd);
    return robotenis::tools::kExitFailure;
  }
  pollfd p{fd, POLLIN, 0};
  char buf[512];
  const ssize_t n = poll(&p, 1, o.timeout_ms) > 0 ? recv(fd, buf, sizeof buf - 1, 0) : -1;
  close(fd);
  if (n <= 0) {
    std::fprintf(stderr, "%s: error: no reply from %s:%d within %d ms\n", kProg, o.address.c_str(), o.port,
                 o.timeout_ms);
    return robotenis::tools::kExitFailure;
  }
  buf[n] = '\0';
  std::fputs(buf, stdout);
  return std::strncmp(buf, "OK", 2) == 0 ? 0 : robotenis::tools::kExitStopped;
}

}  // namespace

int main(int argc, char** argv) {
  return robotenis::tools::guarded_main(kProg, [&] {
    CLI::App app{"robotenis-fwcmd: one operator command (RESET, STOP, STATUS) to robotenis-fw over UDP"};
    Options o;
    app.add_option("--port", o.port, "robotenis-fw's --udp-port")->required()->check(CLI::Range(1, 65535));
    app.add_option("--address", o.address, "robotenis-fw's address (default 127.0.0.1)");
    app.add_option("--timeout-ms", o.timeout_ms, "wait this long for the reply (default 2000)")
        ->check(CLI::Range(1, 60000));
    app.add_option("--raw", o.raw, "send this text as it is instead of a command");
    app.add_option("command", o.command, "RESET, STOP or STATUS");
    try {
      app.parse(argc, argv);
    } catch (const CLI::ParseError& e) {
      return app.exit(e) == 0 ? 0 : robotenis::tools::kExitBadInput;
    }
    if (o.command.empty() == o.raw.empty()) {
      std::fprintf(stderr, "%s: error: give one COMMAND or --raw TEXT\n", kProg);
      return robotenis::tools::kExitBadInput;
    }
    return ask(o);
  });
}
