// What the command-line programs share beyond parsing: output paths and
// interface names checked before any work.
#pragma once

#include <string>

#include "core/status.hpp"

namespace robotenis::tools {

/// Checks before any work that `path` (when not empty) can be written, without
/// touching an existing file's contents; the error names `option`.
Result<void> check_output_file(const std::string& path, const std::string& option);

/// Checks that `iface` can be a network interface name (1 to 15 characters); the error names `option`.
Result<void> check_interface_name(const std::string& iface, const std::string& option = "--can");

}  // namespace robotenis::tools
