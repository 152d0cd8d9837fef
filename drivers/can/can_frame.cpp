#include "drivers/can/can_frame.hpp"

#include "drivers/can/can_wire.hpp"

namespace robotenis::can {

const char* to_string(ErrorState s) {
  switch (s) {
    case ErrorState::kErrorActive:
      return "error active";
    case ErrorState::kErrorPassive:
      return "error passive";
    case ErrorState::kBusOff:
      return "bus off";
  }
  return "unknown error state";
}

std::uint32_t frame_bits_on_wire(const Frame& f) {
  const wire::Bits stuffed = wire::stuff(wire::region_bits(f));
  return static_cast<std::uint32_t>(stuffed.size + wire::kFixedTailBits);
}

namespace wire {

std::uint16_t crc15(const std::uint8_t* bits, std::size_t n) {
  // Shift register form of ISO 11898-1, section 10.4.2.6.
  std::uint16_t crc = 0;
  for (std::size_t i = 0; i < n; ++i) {
    const bool next = (bits[i] != 0) != ((crc & 0x4000U) != 0);
    crc = static_cast<std::uint16_t>((static_cast<unsigned>(crc) << 1U) & 0x7FFFU);
    if (next) {
      crc = static_cast<std::uint16_t>(crc ^ 0x4599U);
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
  const std::uint32_t dlc_code = f.dlc & 0x0FU;
  const std::size_t n_data = f.remote ? 0 : (dlc_code > 8 ? 8 : dlc_code);
  push(b, 0, 1);  // SOF
  if (f.extended) {
    const std::uint32_t id = f.id & 0x1FFFFFFFU;
    push(b, id >> 18, 11);       // base identifier
    push(b, 1, 1);               // SRR, recessive
    push(b, 1, 1);               // IDE, recessive: extended
    push(b, id & 0x3FFFFU, 18);  // identifier extension
    push(b, f.remote ? 1 : 0, 1);  // RTR
    push(b, 0, 2);               // r1, r0
  } else {
    push(b, f.id & 0x7FFU, 11);
    push(b, f.remote ? 1 : 0, 1);  // RTR
    push(b, 0, 2);               // IDE dominant: standard; r0
  }
  push(b, dlc_code, 4);
  for (std::size_t i = 0; i < n_data; ++i) {
    push(b, f.data[i], 8);
  }
  const std::uint16_t crc = crc15(b.bit.data(), b.size);
  push(b, crc, 15);
  return b;
}

Bits stuff(const Bits& in) {
  Bits out;
  const std::size_t n = in.size < kMaxRegionBits ? in.size : kMaxRegionBits;
  std::uint8_t last = 2;  // no previous bit
  std::size_t run = 0;
  for (std::size_t i = 0; i < n; ++i) {
    const std::uint8_t bit = in.bit[i];
    out.bit[out.size++] = bit;
    run = (bit == last) ? run + 1 : 1;
    last = bit;
    if (run == 5) {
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
