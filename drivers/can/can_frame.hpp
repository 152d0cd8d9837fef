// A classic CAN frame (11-bit or 29-bit id, up to 8 data bytes), with the time
// it was received. Independent of any OS header.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>

namespace robotenis::can {

/// Data bytes of a classic CAN frame, at most.
inline constexpr std::size_t kMaxDataBytes = 8;
/// Largest 11-bit (standard) and 29-bit (extended) identifiers.
inline constexpr std::uint32_t kMaxStandardId = 0x7FFU;
inline constexpr std::uint32_t kMaxExtendedId = 0x1FFFFFFFU;

struct Frame {
  std::uint32_t id = 0;   // 11-bit (standard) or 29-bit (extended) identifier
  bool extended = false;  // 29-bit identifier
  bool remote = false;    // remote transmission request
  std::uint8_t dlc = 0;   // 0..8 data bytes
  std::array<std::uint8_t, kMaxDataBytes> data{};
  std::uint64_t timestamp_us = 0;  // receive time (bus clock); 0 on frames to send
};

/// A receive filter, the form every backend takes: a frame passes when it has
/// the filter's format and (frame.id & mask) == (id & mask).
struct Filter {
  std::uint32_t id = 0;
  std::uint32_t mask = 0;
  bool extended = false;

  bool admits(const Frame& f) const { return f.extended == extended && (f.id & mask) == (id & mask); }
};

/// Controller error state, as CAN (ISO 11898-1) defines it.
enum class ErrorState : std::uint8_t { kErrorActive, kErrorPassive, kBusOff };

const char* to_string(ErrorState s);

/// Counters every backend keeps. Failures on the data path are counted, never asserted.
struct BusCounters {
  std::uint64_t frames_sent = 0;
  std::uint64_t frames_received = 0;
  std::uint64_t tx_queue_full = 0;  // send() refused: no room
  std::uint64_t rx_dropped = 0;     // received but lost (queue overflow, kernel drop)
  std::uint64_t malformed = 0;      // frames that could not be decoded (bad dlc, ...)
  std::uint64_t error_frames = 0;   // error frames / error reports seen
  std::uint64_t bits_sent = 0;      // on-the-wire bits of sent frames, stuffing included
};

/// Bits on the wire of one classic data frame, with worst-case-free exact bit
/// stuffing computed over the stuffed region (SOF to CRC), plus the fixed CRC
/// delimiter, ACK, EOF and the 3-bit interframe space.
std::uint32_t frame_bits_on_wire(const Frame& f);

/// The most bits a frame of `f`'s format and length can take on the wire,
/// whatever its identifier and data: the stuffed region (SOF to CRC, n bits)
/// at its worst, n + (n - 1) / 4 (a stuff bit after the first 5 equal bits,
/// then after every 4 more), plus the fixed tail. frame_bits_on_wire(f) never
/// exceeds it.
std::uint32_t frame_bits_on_wire_worst_case(const Frame& f);

}  // namespace robotenis::can
