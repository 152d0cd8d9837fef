// The drive-specific part of a drive's bring-up, as data: the SDO writes a
// particular brand of CiA 402 drive needs beyond the master's own set-up
// (velocity factors, limits, quick-stop deceleration, manufacturer objects),
// each optionally read back and compared. A lab wires in its own drives by a
// file (config/drive_setup_file.hpp), not by changing code.
//
// The master's own set-up stays the master's, because its cyclic exchange
// depends on it: the mode of operation (0x6060 = 9, read back from 0x6061), the
// interpolation period (0x60C2, from the control period), the PDO mapping and
// communication (0x1400-0x1BFF), the heartbeat producer time (0x1017, from
// MasterOptions), and the objects the PDOs carry (0x6040, 0x6041, 0x6064,
// 0x60FF). A write to any of them is refused here, with its reason. The
// set-up's writes run after the master's own and before the read-back of the
// mode, in the order given, to every drive.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>

#include "core/status.hpp"

namespace robotenis::canopen {

/// The CiA 301 basic types a set-up write may carry (expedited: 1, 2 or 4 bytes).
enum class SdoType : std::uint8_t { kU8, kU16, kU32, kI8, kI16, kI32 };

const char* to_string(SdoType t);
/// Bytes on the wire: 1, 2 or 4.
std::uint8_t size_of(SdoType t);

struct SetupWrite {
  std::uint16_t index = 0;
  std::uint8_t subindex = 0;
  SdoType type = SdoType::kU32;
  std::int64_t value = 0;  // as the user wrote it; must fit `type`
  bool readback = true;    // read the object back after the write and compare
};

/// The writes a set-up holds at most (each takes one or two SDO transfers).
inline constexpr std::size_t kMaxSetupWrites = 16;

struct DriveSetup {
  std::array<SetupWrite, kMaxSetupWrites> writes{};
  std::uint8_t count = 0;
};

/// The value as the wire carries it (two's complement in `size_of(type)` bytes).
std::uint32_t wire_value(const SetupWrite& w);

/// Why this write may not be in a set-up, or kOk: a subindex or a value that
/// does not fit its type, or an object the master's own set-up or cyclic
/// exchange owns (named in the message, e.g. "0x1600 is the RPDO mapping, which the master sets").
Result<void> check_setup_write(const SetupWrite& w);
/// Every write checked; Error::index is the 1-based write that failed.
Result<void> check_setup(const DriveSetup& setup);

}  // namespace robotenis::canopen
