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
  std::size_t n = 0;
  auto append = [&](int written) {
    if (written > 0) n += static_cast<std::size_t>(written);
    if (n >= size) n = size - 1;
  };
  append(std::snprintf(buf, size, "%s: ", to_string(e.code)));
  if (e.index != 0) append(std::snprintf(buf + n, size - n, "%s %d: ", index_name, static_cast<int>(e.index)));
  if (e.arm != 0) append(std::snprintf(buf + n, size - n, "arm %d: ", static_cast<int>(e.arm)));
  append(std::snprintf(buf + n, size - n, "%s", e.what));
  if (n + 1 >= size) return buf;
  if (e.value != 0.0 || e.limit != 0.0) {
    std::snprintf(buf + n, size - n, " (value %.6g, limit %.6g)", e.value, e.limit);
  }
  return buf;
}

}  // namespace robotenis
