// A UDP socket bound to an IPv4 address and port, for the firmware's links
// (the operator link, the target link). `port_option` and `address_option`
// name the command-line options in messages ("--udp-port", "--targets-udp").
#pragma once

#include <string>

#include "core/status.hpp"

namespace robotenis::tools {

struct BoundUdp {
  int fd = -1;
  int port = 0;  // the port bound (the one the kernel chose when asked for 0)
};

/// @param receive_buffer_bytes  SO_RCVBUF to ask for (0: the kernel's default; it may cap the request)
/// @retval kInvalidArgument  a port outside 0..65535 or an address that is not IPv4 dotted decimal
/// @retval kIoError          no socket, or the bind refused (the reason from the OS)
Result<BoundUdp> bind_udp(const std::string& address, int port, const char* port_option, const char* address_option,
                          int receive_buffer_bytes = 0);

}  // namespace robotenis::tools
