// The one error vocabulary of the project, from the control core to the
// drivers, the loaders and the command line:
//
//   Status     a code (what kind of failure), for the hot paths that need no more
//   Error      a code and where and by how much: the arm, the segment or line,
//              the quantity, the offending value and its limit, and an optional
//              line of context text (a file name, an option), held inline
//   Result<T>  a value or an Error; Result<void> is the result of an action
//
// All three are [[nodiscard]]: a result cannot be dropped silently.
// ROBOTENIS_TRY(expr) returns the failure of a Status or Result from the
// enclosing function (which may return a Status or any Result);
// ROBOTENIS_ASSIGN_OR_RETURN(lhs, expr) assigns the value of a Result or returns
// its failure. No exceptions anywhere in firmware/ and drivers/: every fallible
// function returns one of these and documents which codes it can return. The
// command line turns an Error into its one-line message at the edge.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <utility>

namespace robotenis {

// clang-format 14 misreads an attribute on an enum and re-indents its body.
// clang-format off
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
  kDriveLimit,        // a motion needs more torque or joint speed than the drives give
};
// clang-format on

/// A short, stable, lower-case name for a status ("joint limit").
const char* to_string(Status s);

/// Room for the context line of an Error (a file name and line, an option and
/// its text), terminating zero included. Longer text is cut.
inline constexpr std::size_t kErrorContextSize = 128;

/// An error with its context. `arm` is the arm it concerns (1..3) or 0;
/// `index` is the segment, waypoint or line (1..N) it concerns, or 0.
/// `what` names the quantity or limit (a string literal, never owned).
/// `value` and `limit` carry the offending number and the bound it broke,
/// when there is one. `context`, when not empty, says where (see with_context).
struct [[nodiscard]] Error {
  Status code = Status::kOk;
  std::int16_t arm = 0;
  const char* what = "";
  double value = 0.0;
  double limit = 0.0;
  std::int32_t index = 0;
  std::array<char, kErrorContextSize> context{};

  bool ok() const { return code == Status::kOk; }
  Status status() const { return code; }
};

/// An error whose whole message is `fmt` (printf-style) in the context line:
/// for messages that quote the user's text ("--vmax: 'abc' is not a number").
Error make_error(Status code, const char* fmt, ...) __attribute__((format(printf, 2, 3)));

/// Prefixes the context of `e` with `fmt` (printf-style), "prefix: old context",
/// and returns it: the layers above say where an error from below happened.
Error with_context(Error e, const char* fmt, ...) __attribute__((format(printf, 2, 3)));

/// Formats an error into `buf` as one line of text, e.g.
/// "motion file 'm.csv': joint limit: segment 3: arm 2: alpha above the joint maximum [rad] (value 1.62, limit 1.54)".
/// `index_name` is the noun used for `index` ("segment", "waypoint", "line").
/// Never allocates. Returns `buf`.
const char* format_error(const Error& e, const char* index_name, char* buf, std::size_t size);

namespace detail {
/// What ROBOTENIS_TRY returns: converts to a Status and to any Result.
struct Failure {
  Error error;
  operator Status() const { return error.code; }  // NOLINT(google-explicit-constructor)
};
}  // namespace detail

/// A value of type T, or an Error. T must be default-constructible (every
/// value type of the core is); move-only types are allowed.
template <typename T>
class [[nodiscard]] Result {
 public:
  Result(const T& value) : value_(value) {}              // NOLINT(google-explicit-constructor)
  Result(T&& value) : value_(std::move(value)) {}        // NOLINT(google-explicit-constructor)
  Result(const Error& error) : error_(error) {}          // NOLINT(google-explicit-constructor)
  Result(Status code) : error_{code} {}                  // NOLINT(google-explicit-constructor)
  Result(const detail::Failure& f) : error_(f.error) {}  // NOLINT(google-explicit-constructor)

  bool ok() const { return error_.code == Status::kOk; }
  Status status() const { return error_.code; }
  const Error& error() const { return error_; }
  /// The value; only meaningful when ok().
  const T& value() const { return value_; }
  T& value() { return value_; }
  const T& operator*() const { return value_; }
  T& operator*() { return value_; }
  const T* operator->() const { return &value_; }
  T* operator->() { return &value_; }

 private:
  T value_{};
  Error error_{};
};

/// The result of an action: success, or an Error. `return {};` is success.
template <>
class [[nodiscard]] Result<void> {
 public:
  Result() = default;
  Result(const Error& error) : error_(error) {}          // NOLINT(google-explicit-constructor)
  Result(Status code) : error_{code} {}                  // NOLINT(google-explicit-constructor)
  Result(const detail::Failure& f) : error_(f.error) {}  // NOLINT(google-explicit-constructor)

  bool ok() const { return error_.code == Status::kOk; }
  Status status() const { return error_.code; }
  const Error& error() const { return error_; }
  /// The error itself (code kOk on success), for code that keeps it.
  operator const Error&() const { return error_; }  // NOLINT(google-explicit-constructor)

 private:
  Error error_{};
};

namespace detail {
inline bool is_ok(Status s) { return s == Status::kOk; }
inline bool is_ok(const Error& e) { return e.code == Status::kOk; }
template <typename T>
bool is_ok(const Result<T>& r) {
  return r.ok();
}
inline Error error_of(Status s) {
  Error e;
  e.code = s;
  return e;
}
inline const Error& error_of(const Error& e) { return e; }
template <typename T>
const Error& error_of(const Result<T>& r) {
  return r.error();
}
}  // namespace detail

}  // namespace robotenis

#define ROBOTENIS_CONCAT_INNER_(a, b) a##b
#define ROBOTENIS_CONCAT_(a, b) ROBOTENIS_CONCAT_INNER_(a, b)

/// Evaluates `expr` (a Status, an Error or a Result); returns its failure from
/// the enclosing function (which returns a Status or a Result) unless it is ok.
#define ROBOTENIS_TRY(expr)                                                                 \
  do {                                                                                      \
    const auto& robotenis_try_r_ = (expr);                                                  \
    if (!::robotenis::detail::is_ok(robotenis_try_r_)) {                                    \
      return ::robotenis::detail::Failure{::robotenis::detail::error_of(robotenis_try_r_)}; \
    }                                                                                       \
  } while (false)

/// `lhs = value of expr` (a Result), or returns its failure from the enclosing function.
#define ROBOTENIS_ASSIGN_OR_RETURN(lhs, expr) \
  ROBOTENIS_ASSIGN_OR_RETURN_IMPL_(ROBOTENIS_CONCAT_(robotenis_result_, __LINE__), lhs, expr)
// `tmp` is a name and `lhs` may be a declaration (`const Vec3 p`): neither takes parentheses.
// NOLINTBEGIN(bugprone-macro-parentheses)
#define ROBOTENIS_ASSIGN_OR_RETURN_IMPL_(tmp, lhs, expr)           \
  auto tmp = (expr);                                               \
  if (!tmp.ok()) return ::robotenis::detail::Failure{tmp.error()}; \
  lhs = std::move(tmp.value())
// NOLINTEND(bugprone-macro-parentheses)
