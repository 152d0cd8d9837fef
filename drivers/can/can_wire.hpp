// The bit-level form of a classic CAN data or remote frame (ISO 11898-1), used
// to count its exact length on the wire. Separate from can_frame.hpp so that the
// tests can check each stage (bit layout, CRC-15, stuffing) on its own.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>

#include "drivers/can/can_frame.hpp"

namespace robotenis::can::wire {

/// Largest stuffed region (SOF up to the last CRC bit), unstuffed: an extended
/// frame with 8 data bytes: 1 + 11 + 1 + 1 + 18 + 1 + 1 + 1 + 4 + 64 + 15.
constexpr std::size_t kMaxRegionBits = 118;
/// Bits after the stuffed region, never stuffed: CRC delimiter, ACK slot, ACK
/// delimiter, 7 end-of-frame bits, 3 interframe-space bits.
constexpr std::size_t kFixedTailBits = 13;
/// A region of n bits holds at most (n - 1) / 4 stuff bits.
constexpr std::size_t kMaxStuffedBits = kMaxRegionBits + (kMaxRegionBits - 1) / 4;

/// A sequence of bits, one per byte (0 = dominant, 1 = recessive), in the order sent.
struct Bits {
  std::array<std::uint8_t, kMaxStuffedBits> bit{};
  std::size_t size = 0;
};

/// CRC-15/CAN (polynomial 0x4599, initial value 0) over `n` bits (one per byte).
std::uint16_t crc15(const std::uint8_t* bits, std::size_t n);

/// The unstuffed bits from SOF up to the last CRC bit: SOF, identifier
/// (with SRR and IDE for extended frames), RTR, IDE/r0 (r1/r0 for extended),
/// DLC, data (none for remote frames), CRC-15. A dlc above 8 is sent as its
/// 4-bit code with 8 data bytes, as classic CAN defines it; the identifier is
/// truncated to 11 or 29 bits.
Bits region_bits(const Frame& f);

/// Inserts a stuff bit of opposite polarity after every 5 equal bits; a stuff
/// bit starts the next run. Returns the stuffed sequence.
Bits stuff(const Bits& in);

}  // namespace robotenis::can::wire
