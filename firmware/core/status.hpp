// The one error vocabulary of the project: a status code, an Error that says
// where and by how much, and Result<T> (a value or an Error).
//
// No exceptions anywhere in firmware/: every fallible function returns a
// Status or a Result and documents which codes it can return.
#pragma once

#include <cstddef>
#include <cstdint>
#include <new>
#include <utility>

namespace robotenis {

enum class [[nodiscard]] Status : std::uint8_t {
  kOk = 0,
  kInvalidArgument,   // a parameter or input is not a finite number, or out of its domain
  kUnreachable,       // no inverse-kinematics solution: the forearm cannot reach the point
  kOutsideWorkspace,  // the point lies outside the workspace box
  kJointLimit,        // an arm angle lies outside the joint limits
  kNearSingular,      // the pose is too close to a singularity
  kCapacityExceeded,  // a fixed-capacity container is full
  kNotReady,          // the component is not in a state that allows the call
  kTimeout,           // a deadline passed without the expected answer
  kUnavailable,       // a device or interface is missing or down
  kBusOff,            // the CAN controller is bus-off
  kWouldBlock,        // nothing to receive / no room to send right now
  kMalformed,         // a frame or record does not have the expected form
  kFault,             // a drive or device reported a fault
  kIoError,           // the operating system refused an operation
};

/// A short, stable, lower-case name for a status ("joint limit").
const char* to_string(Status s);

/// An error with its context. `arm` is the arm it concerns (1..3) or 0;
/// `index` is the segment, waypoint or line (1..N) it concerns, or 0.
/// `what` names the quantity or limit (a string literal, never owned).
/// `value` and `limit` carry the offending number and the bound it broke,
/// when there is one.
struct Error {
  Status code = Status::kOk;
  std::int16_t arm = 0;
  const char* what = "";
  double value = 0.0;
  double limit = 0.0;
  std::int32_t index = 0;
};

/// Formats an error into `buf` as one line of text, e.g.
/// "joint limit: segment 3: arm 2: alpha above the joint maximum [rad] (value 1.62, limit 1.54)".
/// `index_name` is the noun used for `index` ("segment", "waypoint").
/// Never allocates. Returns `buf`.
const char* format_error(const Error& e, const char* index_name, char* buf, std::size_t size);

/// A value of type T, or an Error. T must be default-constructible and
/// copyable (every value type of the core is).
template <typename T>
class [[nodiscard]] Result {
 public:
  Result(const T& value) : value_(value) {}  // NOLINT(google-explicit-constructor)
  Result(const Error& error) : error_(error) {}  // NOLINT(google-explicit-constructor)
  Result(Status code) : error_{code} {}  // NOLINT(google-explicit-constructor)

  bool ok() const { return error_.code == Status::kOk; }
  Status status() const { return error_.code; }
  const Error& error() const { return error_; }
  /// The value; only meaningful when ok().
  const T& value() const { return value_; }
  T& value() { return value_; }
  const T& operator*() const { return value_; }
  const T* operator->() const { return &value_; }

 private:
  T value_{};
  Error error_{};
};

}  // namespace robotenis

/// Evaluates `expr` (a Status); returns it from the enclosing function unless kOk.
#define ROBOTENIS_TRY(expr)                                   \
  do {                                                        \
    const ::robotenis::Status robotenis_try_status_ = (expr); \
    if (robotenis_try_status_ != ::robotenis::Status::kOk) {  \
      return robotenis_try_status_;                           \
    }                                                         \
  } while (false)
