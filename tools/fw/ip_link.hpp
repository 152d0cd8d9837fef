// What `ip -details -json link show dev IFACE` (iproute2) says of a CAN
// interface, for robotenis-fw --preflight.
#pragma once

#include <string>

#include "platform/linux/preflight.hpp"

namespace robotenis::tools {

/// Parses ip's JSON answer; `exists` is false for an empty list or an unparsable answer.
platform::CanLinkInfo parse_ip_link_json(const std::string& json_text);

}  // namespace robotenis::tools
