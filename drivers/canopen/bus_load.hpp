// Bus load: the share of the bus time that a cycle's frames occupy,
//   load = sum of frame_bits_on_wire(frame) / (bitrate * period),
// with the exact on-wire length of each frame (stuff bits, CRC, ACK, EOF and
// the 3-bit interframe space included). 1.0 means the bus is full.
#pragma once

#include <cstddef>
#include <cstdint>

#include "drivers/can/can_frame.hpp"

namespace robotenis::canopen {

/// Bits on the wire of `n` frames.
std::uint64_t frames_bits_on_wire(const can::Frame* frames, std::size_t n);

/// `bits` sent in `period_s` on a bus of `bitrate_bps`, as a share (0.65 = 65 %).
/// 0 when the bitrate or the period is not positive.
double bus_load(std::uint64_t bits, std::uint32_t bitrate_bps, double period_s);

}  // namespace robotenis::canopen
