#include "core/status.hpp"

#include <cstdio>

namespace robotenis {

const char* to_string(Status s) {
  switch (s) {
    case Status::kOk: return "ok";
    case Status::kInvalidArgument: return "invalid argument";
    case Status::kUnreachable: return "unreachable";
    case Status::kOutsideWorkspace: return "outside workspace";
    case Status::kJointLimit: return "joint limit";
    case Status::kNearSingular: return "near singular";
    case Status::kCapacityExceeded: return "capacity exceeded";
    case Status::kNotReady: return "not ready";
    case Status::kTimeout: return "timeout";
    case Status::kUnavailable: return "unavailable";
    case Status::kBusOff: return "bus off";
    case Status::kWouldBlock: return "would block";
    case Status::kMalformed: return "malformed";
    case Status::kFault: return "fault";
    case Status::kIoError: return "i/o error";
  }
  return "unknown status";
}

const char* format_error(const Error& e, const char* index_name, char* buf, std::size_t size) {
  if (size == 0) return buf;
  int n = 0;
  if (e.index != 0) {
    n = std::snprintf(buf, size, "%s: %s %d: %s", to_string(e.code), index_name,
                      static_cast<int>(e.index), e.what);
  } else {
    n = std::snprintf(buf, size, "%s: %s", to_string(e.code), e.what);
  }
  if (n < 0 || static_cast<std::size_t>(n) >= size) return buf;
  if (e.value != 0.0 || e.limit != 0.0) {
    std::snprintf(buf + n, size - static_cast<std::size_t>(n), " (value %.6g, limit %.6g)",
                  e.value, e.limit);
  }
  return buf;
}

}  // namespace robotenis
