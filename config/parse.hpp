// Strict parsing of the numbers, points and names that users type, for the
// command-line programs and the files they read: decimal notation only (no
// hex, no "inf", no blanks), every failure a Result whose message names what
// was being read and quotes the text.
#pragma once

#include <string>

#include "control/control_law.hpp"
#include "core/status.hpp"
#include "dynamics/inverse_dynamics.hpp"
#include "kinematics/kinematics.hpp"

namespace robotenis::config {

/// A finite number in decimal notation; "<what>: '<text>' is not a finite number" otherwise.
Result<double> parse_number(const std::string& text, const std::string& what);
/// A number > 0.
Result<double> parse_positive(const std::string& text, const std::string& what);
/// A number >= 0.
Result<double> parse_nonnegative(const std::string& text, const std::string& what);
/// A number in [lo, hi].
Result<double> parse_in_range(const std::string& text, const std::string& what, double lo, double hi);
/// "X,Y,Z" in metres.
Result<Vec3> parse_point(const std::string& text, const std::string& what);

/// "full", "lumped", "massless" (named `what` in the message).
Result<DynamicsModel> parse_model(const std::string& text, const std::string& what = "--model");
/// "ffpd", "ffpd-vel", "pd-vel", "pd".
Result<ControlForm> parse_control(const std::string& text, const std::string& what = "--control");

/// An error about the file at `path`: "<kind> '<path>'<rest>", where `rest`
/// starts with its own separator (": cannot be opened", " line 3: ..."). A
/// path too long for the error's context line is shortened from the left
/// ("'...folder/file.toml'"), so that the reason is never the part cut.
Error file_error(Status code, const char* kind, const std::string& path, const std::string& rest);
/// `e` (its own context, if any, after a ": ") said of the file at `path`, shortened the same way.
Error in_file(const Error& e, const char* kind, const std::string& path);

/// The bytes of the file at `path`, which must be a regular file (not a
/// directory, a FIFO, a device such as /dev/zero, or a socket: those are refused
/// before they are opened, so that nothing blocks or reads without end) of at
/// most `max_bytes`. Errors: "<kind> '<path>': is a directory" / "is not a regular
/// file (a FIFO, a device ...)" / "larger than N bytes" / "cannot be opened".
Result<std::string> read_regular_file(const std::string& path, const char* kind, std::size_t max_bytes);

/// One line describing an error; `index_name` names Error::index.
std::string describe(const Error& e, const char* index_name = "segment");

}  // namespace robotenis::config
