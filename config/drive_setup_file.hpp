// The drives' set-up file: the SDO writes each drive gets at bring-up beyond
// the master's own set-up (drivers/canopen/drive_setup.hpp says which objects
// those are and why they are not the file's). TOML, one [[write]] table each:
//
//   [[write]]
//   name = "quick stop deceleration"   # optional, for messages
//   index = 0x6085
//   subindex = 0                       # optional, default 0
//   type = "u32"                       # u8 u16 u32 i8 i16 i32
//   value = 200000
//   readback = true                    # optional, default true: read back and compare
//
// Unknown keys, a missing key, a value that does not fit its type, a reserved
// object, more than kMaxSetupWrites writes: an error naming the write and the key.
#pragma once

#include <cstddef>
#include <string>

#include "core/status.hpp"
#include "drivers/canopen/drive_setup.hpp"

namespace robotenis::config {

inline constexpr std::size_t kMaxDriveSetupFileBytes = std::size_t{64} * 1024U;

/// The set-up in the file at `path` (a regular file of at most kMaxDriveSetupFileBytes).
Result<canopen::DriveSetup> load_drive_setup_file(const std::string& path);
/// The same from text; `name` names it in errors.
Result<canopen::DriveSetup> parse_drive_setup_text(const std::string& text, const std::string& name);

}  // namespace robotenis::config
