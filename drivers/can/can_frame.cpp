#include "drivers/can/can_frame.hpp"

#include <array>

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

namespace {

// The fast count: the frame's bits packed into words (most significant bit first), the CRC-15 a
// byte at a time from a table, the stuff bits counted run by run. The same result as stuffing the
// bit-per-byte form of wire::region_bits (the reference the tests compare it with), in a fraction
// of the instructions: the CANopen master counts every frame of every cycle on the microcontroller.

constexpr std::uint16_t kCrc15Poly = 0x4599U;
constexpr std::uint16_t kCrc15Top = 0x4000U;
constexpr std::uint16_t kCrc15Bits = 0x7FFFU;
constexpr unsigned kCrc15Width = 15;
constexpr unsigned kByteBits = 8;
constexpr unsigned kByteMask8 = 0xFFU;
constexpr unsigned kWordBits = 64;
constexpr std::uint32_t kStuffEvery = 5;

/// The register after shifting the byte `x` through the CRC-15 register that held x << 7.
constexpr std::array<std::uint16_t, 256> make_crc15_table() {
  std::array<std::uint16_t, 256> t{};
  for (unsigned x = 0; x < 256U; ++x) {
    unsigned c = x << (kCrc15Width - kByteBits);
    for (unsigned k = 0; k < kByteBits; ++k)
      c = (c & kCrc15Top) != 0 ? ((c << 1U) & kCrc15Bits) ^ kCrc15Poly : (c << 1U) & kCrc15Bits;
    t[x] = static_cast<std::uint16_t>(c);
  }
  return t;
}
constexpr std::array<std::uint16_t, 256> kCrc15Table = make_crc15_table();

/// Up to 192 bits, most significant first; bits past `n` are 0.
struct Packed {
  std::array<std::uint64_t, 3> w{};
  unsigned n = 0;
  void put(std::uint32_t value, unsigned width) {  // width 1..32
    const std::uint64_t v = value & ((std::uint64_t{1} << width) - 1U);
    const unsigned word = n / kWordBits, used = n % kWordBits;
    if (used + width <= kWordBits) {
      w[word] |= v << (kWordBits - used - width);
    } else {
      const unsigned first = kWordBits - used;  // bits into this word, the rest into the next
      w[word] |= v >> (width - first);
      w[word + 1] |= v << (kWordBits - (width - first));
    }
    n += width;
  }
  /// The 64 bits from `pos` on.
  std::uint64_t window(unsigned pos) const {
    const unsigned word = pos / kWordBits, off = pos % kWordBits;
    if (off == 0) return w[word];
    return (w[word] << off) | (word + 1 < w.size() ? w[word + 1] >> (kWordBits - off) : 0U);
  }
  unsigned bit(unsigned pos) const { return static_cast<unsigned>(window(pos) >> (kWordBits - 1)); }
};

std::uint16_t packed_crc15(const Packed& p) {
  unsigned crc = 0;
  unsigned pos = 0;
  for (; pos + kByteBits <= p.n; pos += kByteBits) {
    const auto byte = static_cast<unsigned>(p.window(pos) >> (kWordBits - kByteBits));
    crc = ((crc << kByteBits) & kCrc15Bits) ^ kCrc15Table[((crc >> (kCrc15Width - kByteBits)) ^ byte) & kByteMask8];
  }
  for (; pos < p.n; ++pos) {
    const bool next = (p.bit(pos) != 0) != ((crc & kCrc15Top) != 0);
    crc = (crc << 1U) & kCrc15Bits;
    if (next) crc ^= kCrc15Poly;
  }
  return static_cast<std::uint16_t>(crc);
}

/// Stuff bits of the first `n` bits: a run of L equal bits, with c = 1 when the stuff bit
/// before it has its polarity (it counts towards the run), takes floor((L + c) / 5) stuff bits,
/// and the next run starts with c = 1 when the last of them closes this one.
std::uint32_t packed_stuff_bits(const Packed& p) {
  std::uint32_t stuff = 0, carry = 0;
  unsigned pos = 0;
  while (pos < p.n) {
    const bool ones = p.bit(pos) != 0;
    unsigned run = 0;
    for (;;) {  // a run longer than a window goes on in the next one
      std::uint64_t win = p.window(pos + run);
      if (ones) win = ~win;  // a run of ones: count the leading zeros of the inverse
      const unsigned more = win == 0 ? kWordBits : static_cast<unsigned>(__builtin_clzll(win));
      run += more;
      if (more < kWordBits || pos + run >= p.n) break;
    }
    if (run > p.n - pos) run = p.n - pos;
    const std::uint32_t total = run + carry;
    stuff += total / kStuffEvery;
    carry = total % kStuffEvery == 0 ? 1U : 0U;
    pos += run;
  }
  return stuff;
}

}  // namespace

std::uint32_t frame_bits_on_wire(const Frame& f) {
  constexpr unsigned kIdBits = 11, kExtBits = 18, kDlcWidth = 4;
  Packed p;
  const std::uint32_t dlc_code = f.dlc & 0xFU;
  const std::size_t n_data = f.remote ? 0 : (dlc_code > kMaxDataBytes ? kMaxDataBytes : dlc_code);
  p.put(0, 1);  // SOF
  if (f.extended) {
    const std::uint32_t id = f.id & kMaxExtendedId;
    p.put(id >> kExtBits, kIdBits);
    p.put(3U, 2);  // SRR, IDE: recessive
    p.put(id, kExtBits);
    p.put(f.remote ? 1U : 0U, 1);
    p.put(0, 2);  // r1, r0
  } else {
    p.put(f.id & kMaxStandardId, kIdBits);
    p.put(f.remote ? 1U : 0U, 1);
    p.put(0, 2);  // IDE, r0
  }
  p.put(dlc_code, kDlcWidth);
  for (std::size_t i = 0; i < n_data; ++i) p.put(f.data[i], kByteBits);
  p.put(packed_crc15(p), kCrc15Width);
  return p.n + packed_stuff_bits(p) + static_cast<std::uint32_t>(wire::kFixedTailBits);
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
