#include "drivers/can/can_frame.hpp"

#include "drivers/can/can_wire.hpp"

namespace robotenis::can {

const char* to_string(ErrorState s) {
  switch (s) {
    case ErrorState::kErrorActive: return "error active";
    case ErrorState::kErrorPassive: return "error passive";
    case ErrorState::kBusOff: return "bus off";
  }
  return "unknown error state";
}

std::uint32_t frame_bits_on_wire(const Frame& f) {
  const wire::Bits stuffed = wire::stuff(wire::region_bits(f));
  return static_cast<std::uint32_t>(stuffed.size + wire::kFixedTailBits);
}

std::uint32_t frame_bits_on_wire_worst_case(const Frame& f) {
  constexpr std::size_t kStuffFirstRun = 5;
  constexpr std::size_t kStuffNextRun = 4;
  const std::size_t n = wire::region_bits(f).size;
  const std::size_t stuff = n >= kStuffFirstRun ? 1 + (n - kStuffFirstRun) / kStuffNextRun : 0;
  return static_cast<std::uint32_t>(n + stuff + wire::kFixedTailBits);
}

namespace wire {
namespace {

// CRC-15/CAN (ISO 11898-1, section 10.4.2.6).
constexpr std::uint16_t kCrc15Polynomial = 0x4599U;
constexpr std::uint16_t kCrc15TopBit = 0x4000U;
constexpr std::uint16_t kCrc15Mask = 0x7FFFU;
// Field widths of a classic frame [bits].
constexpr std::size_t kStandardIdBits = 11;
constexpr std::size_t kIdExtensionBits = 18;
constexpr std::uint32_t kIdExtensionMask = (1U << kIdExtensionBits) - 1U;
constexpr std::size_t kDlcBits = 4;
constexpr std::uint32_t kDlcMask = (1U << kDlcBits) - 1U;
constexpr std::size_t kDataByteBits = 8;
constexpr std::size_t kCrcBits = 15;
/// After this many equal bits a stuff bit of the other polarity follows.
constexpr std::size_t kStuffRun = 5;
/// "No previous bit": neither 0 nor 1.
constexpr std::uint8_t kNoBit = 2;

}  // namespace

std::uint16_t crc15(const std::uint8_t* bits, std::size_t n) {
  // Shift register form of ISO 11898-1, section 10.4.2.6.
  std::uint16_t crc = 0;
  for (std::size_t i = 0; i < n; ++i) {
    const bool next = (bits[i] != 0) != ((crc & kCrc15TopBit) != 0);
    crc = static_cast<std::uint16_t>((static_cast<unsigned>(crc) << 1U) & kCrc15Mask);
    if (next) {
      crc = static_cast<std::uint16_t>(crc ^ kCrc15Polynomial);
    }
  }
  return crc;
}

namespace {

void push(Bits& b, std::uint32_t value, std::size_t width) {
  for (std::size_t i = width; i > 0; --i) {
    b.bit[b.size++] = static_cast<std::uint8_t>((value >> (i - 1)) & 1U);
  }
}

}  // namespace

Bits region_bits(const Frame& f) {
  Bits b;
  const std::uint32_t dlc_code = f.dlc & kDlcMask;
  const std::size_t n_data = f.remote ? 0 : (dlc_code > kMaxDataBytes ? kMaxDataBytes : dlc_code);
  push(b, 0, 1);  // SOF
  if (f.extended) {
    const std::uint32_t id = f.id & kMaxExtendedId;
    push(b, id >> kIdExtensionBits, kStandardIdBits);  // base identifier
    push(b, 1, 1);                                     // SRR, recessive
    push(b, 1, 1);                                     // IDE, recessive: extended
    push(b, id & kIdExtensionMask, kIdExtensionBits);  // identifier extension
    push(b, f.remote ? 1 : 0, 1);                      // RTR
    push(b, 0, 2);                                     // r1, r0
  } else {
    push(b, f.id & kMaxStandardId, kStandardIdBits);
    push(b, f.remote ? 1 : 0, 1);  // RTR
    push(b, 0, 2);                 // IDE dominant: standard; r0
  }
  push(b, dlc_code, kDlcBits);
  for (std::size_t i = 0; i < n_data; ++i) {
    push(b, f.data[i], kDataByteBits);
  }
  const std::uint16_t crc = crc15(b.bit.data(), b.size);
  push(b, crc, kCrcBits);
  return b;
}

Bits stuff(const Bits& in) {
  Bits out;
  const std::size_t n = in.size < kMaxRegionBits ? in.size : kMaxRegionBits;
  std::uint8_t last = kNoBit;
  std::size_t run = 0;
  for (std::size_t i = 0; i < n; ++i) {
    const std::uint8_t bit = in.bit[i];
    out.bit[out.size++] = bit;
    run = (bit == last) ? run + 1 : 1;
    last = bit;
    if (run == kStuffRun) {
      const std::uint8_t s = static_cast<std::uint8_t>(bit ^ 1U);
      out.bit[out.size++] = s;
      last = s;
      run = 1;
    }
  }
  return out;
}

}  // namespace wire
}  // namespace robotenis::can
