#include "drivers/canopen/drive_setup.hpp"

namespace robotenis::canopen {
namespace {

struct Reserved {
  std::uint16_t first;
  std::uint16_t last;
  const char* why;
};

// The objects the master owns (see the header).
constexpr Reserved kReserved[] = {
    {0x1017, 0x1017, "the heartbeat producer time, which the master sets from its options"},
    {0x1400, 0x15FF, "an RPDO's communication parameters, which the master sets"},
    {0x1600, 0x17FF, "an RPDO's mapping, which the master sets"},
    {0x1800, 0x19FF, "a TPDO's communication parameters, which the master sets"},
    {0x1A00, 0x1BFF, "a TPDO's mapping, which the master sets"},
    {0x6040, 0x6040, "the controlword, which the master's power state machine writes"},
    {0x6041, 0x6041, "the statusword, read-only"},
    {0x6060, 0x6060, "the mode of operation, which the master sets to cyclic synchronous velocity"},
    {0x6061, 0x6061, "the mode of operation display, read-only"},
    {0x6064, 0x6064, "the position actual value, read-only"},
    {0x60C2, 0x60C2, "the interpolation period, which the master sets from the control period"},
    {0x60FF, 0x60FF, "the target velocity, which the RPDO carries every cycle"},
};

constexpr std::int64_t kU8Max = 0xFF;
constexpr std::int64_t kU16Max = 0xFFFF;
constexpr std::int64_t kU32Max = 0xFFFFFFFF;
constexpr std::int64_t kI8Min = -128;
constexpr std::int64_t kI8Max = 127;
constexpr std::int64_t kI16Min = -32768;
constexpr std::int64_t kI16Max = 32767;
constexpr std::int64_t kI32Min = -2147483648LL;
constexpr std::int64_t kI32Max = 2147483647LL;

bool fits(SdoType t, std::int64_t v) {
  switch (t) {
    case SdoType::kU8: return v >= 0 && v <= kU8Max;
    case SdoType::kU16: return v >= 0 && v <= kU16Max;
    case SdoType::kU32: return v >= 0 && v <= kU32Max;
    case SdoType::kI8: return v >= kI8Min && v <= kI8Max;
    case SdoType::kI16: return v >= kI16Min && v <= kI16Max;
    case SdoType::kI32: return v >= kI32Min && v <= kI32Max;
  }
  return false;
}

}  // namespace

const char* to_string(SdoType t) {
  switch (t) {
    case SdoType::kU8: return "u8";
    case SdoType::kU16: return "u16";
    case SdoType::kU32: return "u32";
    case SdoType::kI8: return "i8";
    case SdoType::kI16: return "i16";
    case SdoType::kI32: return "i32";
  }
  return "?";
}

std::uint8_t size_of(SdoType t) {
  switch (t) {
    case SdoType::kU8:
    case SdoType::kI8: return 1;
    case SdoType::kU16:
    case SdoType::kI16: return 2;
    case SdoType::kU32:
    case SdoType::kI32: return 4;
  }
  return 4;
}

std::uint32_t wire_value(const SetupWrite& w) {
  // Two's complement, truncated to the type's bytes (the value fits: check_setup_write).
  const auto bits = static_cast<std::uint64_t>(w.value);
  const std::uint8_t size = size_of(w.type);
  const std::uint64_t mask = size >= 4 ? 0xFFFFFFFFULL : ((std::uint64_t{1} << (8U * size)) - 1U);
  return static_cast<std::uint32_t>(bits & mask);
}

Result<void> check_setup_write(const SetupWrite& w) {
  if (w.index == 0) return make_error(Status::kInvalidArgument, "index 0x0000 is not an object");
  for (const Reserved& r : kReserved) {
    if (w.index >= r.first && w.index <= r.last) {
      return make_error(Status::kInvalidArgument, "0x%04X is %s", static_cast<unsigned>(w.index), r.why);
    }
  }
  if (!fits(w.type, w.value)) {
    return make_error(Status::kInvalidArgument, "0x%04X:%02X: value %lld does not fit %s",
                      static_cast<unsigned>(w.index), static_cast<unsigned>(w.subindex),
                      static_cast<long long>(w.value), to_string(w.type));
  }
  return {};
}

Result<void> check_setup(const DriveSetup& setup) {
  if (setup.count > kMaxSetupWrites) {
    return make_error(Status::kCapacityExceeded, "%u set-up writes, at most %u", static_cast<unsigned>(setup.count),
                      static_cast<unsigned>(kMaxSetupWrites));
  }
  for (std::size_t i = 0; i < setup.count; ++i) {
    Result<void> r = check_setup_write(setup.writes[i]);
    if (!r.ok()) {
      Error e = r.error();
      e.index = static_cast<int>(i + 1);
      return e;
    }
  }
  return {};
}

}  // namespace robotenis::canopen
