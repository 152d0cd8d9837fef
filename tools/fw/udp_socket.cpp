#include "tools/fw/udp_socket.hpp"

#include <arpa/inet.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include <cerrno>
#include <cstdint>
#include <cstring>

namespace robotenis::tools {

Result<BoundUdp> bind_udp(const std::string& address, int port, const char* port_option, const char* address_option,
                          int receive_buffer_bytes) {
  constexpr int kMaxPort = 65535;
  if (port < 0 || port > kMaxPort) {
    return make_error(Status::kInvalidArgument, "%s: %d is not a UDP port (0..65535)", port_option, port);
  }
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_port = htons(static_cast<std::uint16_t>(port));
  if (inet_pton(AF_INET, address.c_str(), &a.sin_addr) != 1) {
    return make_error(Status::kInvalidArgument, "%s: '%s' is not an IPv4 address", address_option, address.c_str());
  }
  const int fd = socket(AF_INET, SOCK_DGRAM | SOCK_CLOEXEC, 0);
  if (fd < 0) return make_error(Status::kIoError, "UDP socket: %s", std::strerror(errno));
  if (receive_buffer_bytes > 0) {
    (void)setsockopt(fd, SOL_SOCKET, SO_RCVBUF, &receive_buffer_bytes, sizeof receive_buffer_bytes);
  }
  if (bind(fd, reinterpret_cast<const sockaddr*>(&a), sizeof a) != 0) {
    const int e = errno;
    close(fd);
    return make_error(Status::kIoError, "UDP %s:%d: cannot bind (%s)", address.c_str(), port, std::strerror(e));
  }
  socklen_t len = sizeof a;
  (void)getsockname(fd, reinterpret_cast<sockaddr*>(&a), &len);
  return BoundUdp{fd, ntohs(a.sin_port)};
}

}  // namespace robotenis::tools
