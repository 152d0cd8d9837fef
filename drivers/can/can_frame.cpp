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

// The fast count, for a 32-bit core: the frame's bits packed into bytes (most significant bit
// first) behind enough leading zeros to end the CRC's input on a byte boundary (a CRC register
// that starts at 0 stays 0 through leading zeros), the CRC-15 a byte at a time from a table, and
// the stuff bits a byte at a time from tables of the stuffing's state (3 968 B beside the CRC's 512 B). The same result
// as stuffing the bit-per-byte form of wire::region_bits (the reference the tests compare it with), in about a tenth of
// the instructions of a bit at a time: the CANopen master counts every frame of every cycle on the microcontroller.

constexpr std::uint16_t kCrc15Poly = 0x4599U;
constexpr std::uint16_t kCrc15Top = 0x4000U;
constexpr std::uint16_t kCrc15Bits = 0x7FFFU;
constexpr unsigned kCrc15Width = 15;
constexpr unsigned kByteBits = 8;
constexpr unsigned kByteMask8 = 0xFFU;
constexpr unsigned kByteValues = 256;

/// The register after shifting the byte `x` through the CRC-15 register that held x << 7.
constexpr std::array<std::uint16_t, kByteValues> make_crc15_table() {
  std::array<std::uint16_t, kByteValues> t{};
  for (unsigned x = 0; x < kByteValues; ++x) {
    unsigned c = x << (kCrc15Width - kByteBits);
    for (unsigned k = 0; k < kByteBits; ++k)
      c = (c & kCrc15Top) != 0 ? ((c << 1U) & kCrc15Bits) ^ kCrc15Poly : (c << 1U) & kCrc15Bits;
    t[x] = static_cast<std::uint16_t>(c);
  }
  return t;
}
constexpr std::array<std::uint16_t, kByteValues> kCrc15Table = make_crc15_table();

// The stuffing's state between two bits: 0 before the first bit; 1..4 after a run of that many
// zeros; 5..8 after a run of 1..4 ones. A run never reaches 5 in the state: the fifth equal bit
// takes a stuff bit of the other value, which starts the next run (ISO 11898-1, 10.5).
constexpr unsigned kStuffRun = 5;
constexpr unsigned kOnesBase = kStuffRun - 1;
constexpr unsigned kStuffStates = 1 + 2 * kOnesBase;
constexpr unsigned kStuffCountShift = 4;  // a table entry: the state after, then the stuff bits << 4
constexpr unsigned kStuffStateMask = (1U << kStuffCountShift) - 1U;
constexpr std::size_t kStuffTableSize = std::size_t{kStuffStates} * kByteValues;

/// One bit through the stuffing: the state after it; `stuff` counts the stuff bit it took.
constexpr unsigned stuff_step(unsigned state, unsigned bit, unsigned& stuff) {
  unsigned value = bit;
  unsigned run = 1;
  if (state != 0) {
    const unsigned last = state > kOnesBase ? 1U : 0U;
    const unsigned last_run = state > kOnesBase ? state - kOnesBase : state;
    if (bit == last) run = last_run + 1;
  }
  if (run == kStuffRun) {
    ++stuff;
    value ^= 1U;
    run = 1;
  }
  return value != 0 ? kOnesBase + run : run;
}

/// The `bits` low bits of `x`, most significant first, through the stuffing from `state`: the
/// state after them | their stuff bits << 4 (at most 2 in 8 bits).
constexpr std::uint8_t stuff_entry(unsigned state, unsigned x, unsigned bits) {
  unsigned stuff = 0;
  for (unsigned k = bits; k > 0; --k) state = stuff_step(state, (x >> (k - 1)) & 1U, stuff);
  return static_cast<std::uint8_t>(state | (stuff << kStuffCountShift));
}

/// For each state and byte: stuff_entry of its 8 bits.
constexpr std::array<std::uint8_t, kStuffTableSize> make_stuff_table() {
  std::array<std::uint8_t, kStuffTableSize> t{};
  for (unsigned s = 0; s < kStuffStates; ++s) {
    for (unsigned x = 0; x < kByteValues; ++x) t[s * kByteValues + x] = stuff_entry(s, x, kByteBits);
  }
  return t;
}
constexpr std::array<std::uint8_t, kStuffTableSize> kStuffTable = make_stuff_table();

// The stuffed region (SOF .. CRC) of a standard and of an extended frame, and the leading zeros
// that end its CRC's input (SOF .. data) on a byte boundary.
constexpr unsigned kIdBits = 11, kExtBits = 18, kDlcWidth = 4;
constexpr unsigned kStandardHeaderBits = 1 + kIdBits + 1 + 2 + kDlcWidth;  // SOF .. DLC
constexpr unsigned kExtendedHeaderBits = 1 + kIdBits + 2 + kExtBits + 1 + 2 + kDlcWidth;
constexpr unsigned kStandardPad = (kByteBits - kStandardHeaderBits % kByteBits) % kByteBits;
constexpr unsigned kExtendedPad = (kByteBits - kExtendedHeaderBits % kByteBits) % kByteBits;
/// Both formats end their region 7 bits into its last byte, whatever the data's length.
constexpr unsigned kTailBits = 7;
static_assert((kStandardPad + kStandardHeaderBits + kCrc15Width) % kByteBits == kTailBits, "standard tail");
static_assert((kExtendedPad + kExtendedHeaderBits + kCrc15Width) % kByteBits == kTailBits, "extended tail");
constexpr unsigned kTailValues = 1U << kTailBits;
constexpr std::size_t kTailTableSize = std::size_t{kStuffStates} * kTailValues;

/// The region's first byte, its `pad` leading zeros skipped: the state after | stuff bits << 4.
constexpr std::array<std::uint8_t, kByteValues> make_head_table(unsigned pad) {
  std::array<std::uint8_t, kByteValues> t{};
  for (unsigned x = 0; x < kByteValues; ++x) t[x] = stuff_entry(0, x, kByteBits - pad);
  return t;
}
constexpr std::array<std::uint8_t, kByteValues> kStuffHeadStandard = make_head_table(kStandardPad);
constexpr std::array<std::uint8_t, kByteValues> kStuffHeadExtended = make_head_table(kExtendedPad);

/// The region's last 7 bits, from each state: their stuff bits.
constexpr std::array<std::uint8_t, kTailTableSize> make_tail_table() {
  std::array<std::uint8_t, kTailTableSize> t{};
  for (unsigned s = 0; s < kStuffStates; ++s) {
    for (unsigned x = 0; x < kTailValues; ++x)
      t[s * kTailValues + x] = stuff_entry(s, x, kTailBits) >> kStuffCountShift;
  }
  return t;
}
constexpr std::array<std::uint8_t, kTailTableSize> kStuffTail = make_tail_table();

/// The stuffed region behind its leading zeros, a byte at a time, most significant bit first.
struct PackedBytes {
  static constexpr unsigned kMaxBytes = (wire::kMaxRegionBits + kByteBits - 1) / kByteBits + 1;
  std::uint8_t b[kMaxBytes] = {};
  unsigned bytes = 0;
  std::uint32_t acc = 0;                           // the bits not yet in b[], the newest lowest
  unsigned acc_bits = 0;                           // < 8 between calls
  void put(std::uint32_t value, unsigned width) {  // width 1..18
    acc = (acc << width) | (value & ((1U << width) - 1U));
    acc_bits += width;
    while (acc_bits >= kByteBits) {
      acc_bits -= kByteBits;
      b[bytes++] = static_cast<std::uint8_t>(acc >> acc_bits);
    }
  }
  void flush() {  // the last bits, padded with zeros to a byte
    if (acc_bits > 0) b[bytes++] = static_cast<std::uint8_t>(acc << (kByteBits - acc_bits));
  }
};

/// The stuff bits of the region in p.b[0 .. p.bytes): its head byte (behind the leading zeros
/// of `head`), the whole bytes, then the 7 bits of the last byte.
std::uint32_t stuff_bits(const PackedBytes& p, const std::array<std::uint8_t, kByteValues>& head) {
  unsigned e = head[p.b[0]];
  unsigned state = e & kStuffStateMask, stuff = e >> kStuffCountShift;
  const unsigned last = p.bytes - 1;
  for (unsigned i = 1; i < last; ++i) {
    e = kStuffTable[state * kByteValues + p.b[i]];
    state = e & kStuffStateMask;
    stuff += e >> kStuffCountShift;
  }
  return stuff + kStuffTail[state * kTailValues + (p.b[last] >> (kByteBits - kTailBits))];
}

}  // namespace

std::uint32_t frame_bits_on_wire(const Frame& f) {
  const std::uint32_t dlc_code = f.dlc & 0xFU;
  const std::size_t n_data = f.remote ? 0 : (dlc_code > kMaxDataBytes ? kMaxDataBytes : dlc_code);
  PackedBytes p;
  p.put(0, f.extended ? kExtendedPad + 1 : kStandardPad + 1);  // the leading zeros and SOF
  unsigned header = kStandardHeaderBits;
  if (f.extended) {
    const std::uint32_t id = f.id & kMaxExtendedId;
    p.put(id >> kExtBits, kIdBits);
    p.put(3U, 2);  // SRR, IDE: recessive
    p.put(id, kExtBits);
    p.put(f.remote ? 1U : 0U, 1);
    p.put(0, 2);  // r1, r0
    header = kExtendedHeaderBits;
  } else {
    p.put(f.id & kMaxStandardId, kIdBits);
    p.put(f.remote ? 1U : 0U, 1);
    p.put(0, 2);  // IDE, r0
  }
  p.put(dlc_code, kDlcWidth);
  for (std::size_t i = 0; i < n_data; ++i) p.put(f.data[i], kByteBits);
  unsigned crc = 0;
  for (unsigned i = 0; i < p.bytes; ++i)
    crc = ((crc << kByteBits) & kCrc15Bits) ^ kCrc15Table[((crc >> (kCrc15Width - kByteBits)) ^ p.b[i]) & kByteMask8];
  p.put(crc, kCrc15Width);
  p.flush();
  const unsigned region = header + static_cast<unsigned>(kByteBits * n_data) + kCrc15Width;
  return region + stuff_bits(p, f.extended ? kStuffHeadExtended : kStuffHeadStandard) +
         static_cast<std::uint32_t>(wire::kFixedTailBits);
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
