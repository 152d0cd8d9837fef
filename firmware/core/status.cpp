#include "core/status.hpp"

#include <cstdarg>
#include <cstdio>
#include <cstring>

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
    case Status::kDriveLimit: return "drive limit";
  }
  return "unknown status";
}

namespace {

void vformat_into(std::array<char, kErrorContextSize>& out, const char* fmt, std::va_list args) {
  // A longer text is cut to fit: the context line is best effort, never a failure.
  (void)std::vsnprintf(out.data(), out.size(), fmt, args);
}

}  // namespace

Error make_error(Status code, const char* fmt, ...) {
  Error e;
  e.code = code;
  std::va_list args;
  va_start(args, fmt);
  vformat_into(e.context, fmt, args);
  va_end(args);
  return e;
}

Error with_context(Error e, const char* fmt, ...) {
  std::array<char, kErrorContextSize> prefix{};
  std::va_list args;
  va_start(args, fmt);
  vformat_into(prefix, fmt, args);
  va_end(args);
  // prefix, then ": " and the old context when there is one, cut to fit.
  std::array<char, kErrorContextSize> joined{};
  std::size_t n = 0;
  auto put = [&](const char* text) {
    for (; *text != '\0' && n + 1 < joined.size(); ++text) joined[n++] = *text;
  };
  put(prefix.data());
  if (e.context[0] != '\0') {
    put(": ");
    put(e.context.data());
  }
  joined[n] = '\0';
  e.context = joined;
  return e;
}

const char* format_error(const Error& e, const char* index_name, char* buf, std::size_t size) {
  if (size == 0) return buf;
  buf[0] = '\0';
  std::size_t n = 0;
  auto append = [&](int written) {
    if (written > 0) n += static_cast<std::size_t>(written);
    if (n >= size) n = size - 1;
  };
  const bool has_context = e.context[0] != '\0';
  const bool has_what = e.what != nullptr && e.what[0] != '\0';
  if (has_context) {
    append(std::snprintf(buf, size, "%s", e.context.data()));
    if (!has_what && e.index == 0 && e.arm == 0) return buf;  // the context is the whole message
    append(std::snprintf(buf + n, size - n, ": "));
  }
  append(std::snprintf(buf + n, size - n, "%s: ", to_string(e.code)));
  if (e.index != 0) append(std::snprintf(buf + n, size - n, "%s %d: ", index_name, static_cast<int>(e.index)));
  if (e.arm != 0) append(std::snprintf(buf + n, size - n, "arm %d: ", static_cast<int>(e.arm)));
  append(std::snprintf(buf + n, size - n, "%s", has_what ? e.what : ""));
  if (n + 1 >= size) return buf;
  if (e.value != 0.0 || e.limit != 0.0) {
    append(std::snprintf(buf + n, size - n, " (value %.6g, limit %.6g)", e.value, e.limit));
  }
  return buf;
}

}  // namespace robotenis
