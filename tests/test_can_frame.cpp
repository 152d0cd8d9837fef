// The exact length of a classic CAN frame on the wire. Expected values come from
// hand counting, from the CRC-15/CAN catalogue check value, and from an
// independent reference (CRC by polynomial long division, stuffing by scanning
// the bit string) run outside this code base.
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <initializer_list>
#include <string>

#include "drivers/can/can_frame.hpp"
#include "drivers/can/can_wire.hpp"

#include <CppUTest/TestHarness.h>

using robotenis::can::ErrorState;
using robotenis::can::Frame;
using robotenis::can::frame_bits_on_wire;
namespace wire = robotenis::can::wire;

namespace {

Frame make(std::uint32_t id, std::initializer_list<std::uint8_t> data, bool extended = false) {
  Frame f;
  f.id = id;
  f.extended = extended;
  f.dlc = static_cast<std::uint8_t>(data.size());
  std::size_t i = 0;
  for (std::uint8_t b : data) {
    f.data[i++] = b;
  }
  return f;
}

// Unstuffed bits SOF..CRC: 34 + 8n (standard), 54 + 8n (extended); 13 fixed bits follow.
std::uint32_t unstuffed_total(const Frame& f) {
  const std::uint32_t n = f.remote ? 0U : f.dlc;
  return (f.extended ? 54U : 34U) + 8U * n + 13U;
}

std::uint32_t worst_case_total(const Frame& f) {
  const std::uint32_t region = unstuffed_total(f) - 13U;
  return unstuffed_total(f) + (region - 1U) / 4U;
}

// An independent reference for a standard data frame: the bits as a '0'/'1'
// string, the CRC-15 by polynomial long division (x^15 + x^14 + x^10 + x^8 +
// x^7 + x^4 + x^3 + 1), the stuff bits by scanning the string.
std::uint32_t reference_bits_on_wire(std::uint32_t id, std::initializer_list<std::uint8_t> data) {
  std::string m = "0";  // SOF
  auto put = [&m](std::uint32_t v, int width) {
    for (int i = width - 1; i >= 0; --i) m += ((v >> i) & 1U) != 0 ? '1' : '0';
  };
  put(id, 11);
  put(0, 3);  // RTR, IDE, r0: dominant
  put(static_cast<std::uint32_t>(data.size()), 4);
  for (const std::uint8_t b : data) put(b, 8);
  std::string r = m + std::string(15, '0');
  const std::string generator = "1100010110011001";
  for (std::size_t i = 0; i + generator.size() <= r.size(); ++i) {
    if (r[i] != '1') continue;
    for (std::size_t k = 0; k < generator.size(); ++k) r[i + k] = r[i + k] == generator[k] ? '0' : '1';
  }
  const std::string region = m + r.substr(r.size() - 15);
  std::uint32_t stuff = 0;
  char last = 'x';
  int run = 0;
  for (const char c : region) {
    run = c == last ? run + 1 : 1;
    last = c;
    if (run == 5) {
      ++stuff;
      last = c == '0' ? '1' : '0';
      run = 1;
    }
  }
  return static_cast<std::uint32_t>(region.size()) + stuff + 13U;  // + CRC delimiter, ACK, EOF, IFS
}

}  // namespace

TEST_GROUP(CanFrame){};

TEST(CanFrame, ErrorStateNames) {
  STRCMP_EQUAL("error active", robotenis::can::to_string(ErrorState::kErrorActive));
  STRCMP_EQUAL("error passive", robotenis::can::to_string(ErrorState::kErrorPassive));
  STRCMP_EQUAL("bus off", robotenis::can::to_string(ErrorState::kBusOff));
}

TEST(CanFrame, Crc15CatalogueCheckValue) {
  // CRC-15/CAN of the ASCII string "123456789" is 0x059E (CRC catalogue).
  const char* msg = "123456789";
  std::uint8_t bits[72];
  for (std::size_t i = 0; i < 9; ++i) {
    for (std::size_t b = 0; b < 8; ++b) {
      bits[i * 8 + b] = static_cast<std::uint8_t>((static_cast<unsigned>(msg[i]) >> (7 - b)) & 1U);
    }
  }
  LONGS_EQUAL(0x059E, wire::crc15(bits, 72));
}

TEST(CanFrame, RegionEndsWithCrcThatLeavesNoRemainder) {
  // A message followed by its CRC divides evenly by the generator.
  const Frame frames[] = {make(0x123, {1, 2, 3}), make(0x1ABCDE0F, {0xDE, 0xAD}, true), make(0x7FF, {})};
  for (const Frame& f : frames) {
    const wire::Bits b = wire::region_bits(f);
    LONGS_EQUAL(0, wire::crc15(b.bit.data(), b.size));
  }
}

TEST(CanFrame, LayoutOfAStandardFrame) {
  // id 0x555, 1 byte 0xA5: SOF 0 | 10101010101 | RTR 0 | IDE 0 | r0 0 | 0001 | 10100101 | CRC
  const wire::Bits b = wire::region_bits(make(0x555, {0xA5}));
  LONGS_EQUAL(34 + 8, b.size);
  const char* expected =
      "0"
      "10101010101"
      "0"
      "0"
      "0"
      "0001"
      "10100101";
  for (std::size_t i = 0; i < std::strlen(expected); ++i) {
    LONGS_EQUAL(expected[i] - '0', b.bit[i]);
  }
}

TEST(CanFrame, LayoutOfAnExtendedFrame) {
  // id 0x1ABCDE0F = base 0x6AF, extension 0x0DE0F; SRR and IDE recessive; r1 r0 dominant.
  Frame f = make(0x1ABCDE0F, {}, true);
  const wire::Bits b = wire::region_bits(f);
  LONGS_EQUAL(54, b.size);
  const char* expected =
      "0"
      "11010101111"
      "1"
      "1"
      "001101111000001111"
      "0"
      "00"
      "0000";
  for (std::size_t i = 0; i < std::strlen(expected); ++i) {
    LONGS_EQUAL(expected[i] - '0', b.bit[i]);
  }
}

TEST(CanFrame, AllDominantEmptyFrameByHand) {
  // id 0, dlc 0: 19 dominant bits and a CRC of 0 (15 more): 34 zeros, a stuff
  // bit after each 5 -> 6 stuff bits; 34 + 6 + 13 = 53.
  LONGS_EQUAL(53, frame_bits_on_wire(make(0, {})));
}

TEST(CanFrame, StuffBitCountsTowardTheNextRun) {
  // 00000 -> stuff 1; that 1 and the next four ones make five -> stuff 0.
  wire::Bits in;
  const char* s = "000001111";
  for (std::size_t i = 0; s[i] != 0; ++i) {
    in.bit[in.size++] = static_cast<std::uint8_t>(s[i] - '0');
  }
  const wire::Bits out = wire::stuff(in);
  const char* expected =
      "00000"
      "1"
      "1111"
      "0";
  LONGS_EQUAL(std::strlen(expected), out.size);
  for (std::size_t i = 0; i < out.size; ++i) {
    LONGS_EQUAL(expected[i] - '0', out.bit[i]);
  }
}

TEST(CanFrame, ReferenceFrames) {
  struct Case {
    Frame f;
    std::uint32_t bits;
  };
  Frame remote = make(0x555, {});
  remote.remote = true;
  remote.dlc = 8;
  const Case cases[] = {
      {make(0x000, {0, 0, 0, 0, 0, 0, 0, 0}), 127},  // 16 stuff bits
      {make(0x7FF, {0xFF, 0xFF, 0xFF, 0xFF, 0xFF, 0xFF, 0xFF, 0xFF}), 126},
      {make(0x123, {0x11, 0x22, 0x33, 0x44, 0x55, 0x66, 0x77, 0x88}), 112},
      {make(0x080, {}), 51},                                     // SYNC
      {make(0x201, {0x0F, 0x00, 0x10, 0x27, 0x00, 0x00}), 104},  // RPDO1
      {make(0x181, {0x37, 0x16, 0x00, 0x00, 0x00, 0x00}), 102},  // TPDO1
      {make(0x703, {0x05}), 58},                                 // heartbeat
      {make(0x1ABCDE0F, {0xDE, 0xAD, 0xBE, 0xEF}, true), 105},
      {make(0, {0, 0, 0, 0, 0, 0, 0, 0}, true), 150},
      {remote, 48},  // remote: DLC 8 but no data bits
  };
  for (const Case& c : cases) {
    LONGS_EQUAL(c.bits, frame_bits_on_wire(c.f));
  }
}

TEST(CanFrame, StuffedSequenceIsValidAndDestuffsBack) {
  // Pseudo-random frames: the stuffed sequence never holds 6 equal bits, every
  // stuff bit follows 5 equal bits and is their complement, and removing the
  // stuff bits gives back the input.
  std::uint32_t x = 12345;
  auto next = [&x]() {
    x = x * 1664525U + 1013904223U;
    return x >> 8;
  };
  for (int k = 0; k < 2000; ++k) {
    Frame f;
    f.extended = (next() & 1U) != 0;
    f.id = next() & (f.extended ? 0x1FFFFFFFU : 0x7FFU);
    f.dlc = static_cast<std::uint8_t>(next() % 9U);
    // Bias towards long runs: bytes of 0x00 and 0xFF are common.
    for (std::size_t i = 0; i < 8; ++i) {
      const std::uint32_t r = next() % 4U;
      f.data[i] = r == 0 ? 0x00 : r == 1 ? 0xFF : static_cast<std::uint8_t>(next());
    }
    const wire::Bits in = wire::region_bits(f);
    const wire::Bits out = wire::stuff(in);
    std::size_t run = 0;
    int last = -1;
    std::size_t j = 0;  // index into `in`
    for (std::size_t i = 0; i < out.size; ++i) {
      const int bit = out.bit[i];
      CHECK(j < in.size);
      LONGS_EQUAL(in.bit[j], bit);
      ++j;
      run = bit == last ? run + 1 : 1;
      last = bit;
      CHECK(run <= 5);
      if (run == 5) {
        // A stuff bit of the opposite value follows, even after the last CRC bit.
        CHECK(i + 1 < out.size);
        ++i;
        CHECK(out.bit[i] != bit);
        last = out.bit[i];
        run = 1;
      }
    }
    LONGS_EQUAL(in.size, j);
    const std::uint32_t total = frame_bits_on_wire(f);
    CHECK(total >= unstuffed_total(f));
    CHECK(total <= worst_case_total(f));
    LONGS_EQUAL(out.size + 13, total);
  }
}

TEST(CanFrame, TheFastCountIsTheReferencesForEveryFormat) {
  // frame_bits_on_wire packs the bits into bytes, takes the CRC and the stuff bits a byte at a
  // time from tables: against the bit-per-byte reference (wire::region_bits, crc15,
  // stuff) over every format - standard, extended, remote, DLC codes 0..15 - with long runs.
  std::uint32_t x = 777;
  auto next = [&x]() {
    x = x * 1664525U + 1013904223U;
    return x >> 8;
  };
  int checked = 0;
  for (int k = 0; k < 20000; ++k) {
    Frame f;
    f.extended = (next() & 1U) != 0;
    f.remote = next() % 5U == 0;
    const std::uint32_t id_pattern = next() % 3U;
    f.id = id_pattern == 0 ? 0U : id_pattern == 1 ? 0x1FFFFFFFU : next();
    f.id &= f.extended ? 0x1FFFFFFFU : 0x7FFU;
    f.dlc = static_cast<std::uint8_t>(next() % 16U);
    for (std::size_t i = 0; i < 8; ++i) {
      const std::uint32_t r = next() % 5U;
      f.data[i] = r == 0 ? 0x00 : r == 1 ? 0xFF : r == 2 ? 0xF0 : r == 3 ? 0x1F : static_cast<std::uint8_t>(next());
    }
    const wire::Bits ref = wire::stuff(wire::region_bits(f));
    LONGS_EQUAL(ref.size + wire::kFixedTailBits, frame_bits_on_wire(f));
    ++checked;
  }
  // And every format with uniform data, where the runs are longest (a run of ones across 64 bits).
  for (const bool extended : {false, true}) {
    for (const bool remote : {false, true}) {
      for (std::uint8_t dlc = 0; dlc < 16; ++dlc) {
        for (const unsigned fill : {0x00U, 0xFFU, 0xF0U, 0x0FU, 0xAAU, 0x80U}) {
          for (const std::uint32_t id : {0U, 0x1FFFFFFFU, 0x15555555U}) {
            Frame f;
            f.extended = extended;
            f.remote = remote;
            f.dlc = dlc;
            f.id = id & (extended ? 0x1FFFFFFFU : 0x7FFU);
            f.data.fill(static_cast<std::uint8_t>(fill));
            const wire::Bits ref = wire::stuff(wire::region_bits(f));
            LONGS_EQUAL(ref.size + wire::kFixedTailBits, frame_bits_on_wire(f));
            ++checked;
          }
        }
      }
    }
  }
  LONGS_EQUAL(20000 + 2 * 2 * 16 * 6 * 3, checked);
}

TEST(CanFrame, BoundsOfEveryLength) {
  // 47 + 8n <= bits <= 47 + 8n + (33 + 8n) / 4 for standard frames (44 + 8n
  // without the interframe space), 67 + 8n ... for extended.
  for (std::uint8_t n = 0; n <= 8; ++n) {
    Frame f;
    f.dlc = n;
    f.id = 0x2AA;
    for (std::size_t i = 0; i < 8; ++i) {
      f.data[i] = 0x55;
    }
    const std::uint32_t bits = frame_bits_on_wire(f);
    CHECK(bits >= 47U + 8U * n);
    CHECK(bits <= 47U + 8U * n + (33U + 8U * n) / 4U);
    f.extended = true;
    f.id = 0x0AAAAAAA;
    const std::uint32_t ebits = frame_bits_on_wire(f);
    CHECK(ebits >= 67U + 8U * n);
    CHECK(ebits <= 67U + 8U * n + (53U + 8U * n) / 4U);
  }
}

TEST(CanFrame, SevenControlFramesPerMillisecondLoadTheBus) {
  // SPEC: SYNC + 3 RPDO1 (6 bytes) + 3 TPDO1 (6 bytes) per 1 ms at 1 Mbit/s:
  // each frame's exact length against the independent reference above, and
  // the cycle between its unstuffed length and its worst-case stuffing.
  LONGS_EQUAL(53, reference_bits_on_wire(0, {}));  // the reference itself, on the frame counted by hand
  std::uint32_t bits = frame_bits_on_wire(make(0x080, {}));
  std::uint32_t reference = reference_bits_on_wire(0x080, {});
  LONGS_EQUAL(reference, bits);
  std::uint32_t worst = worst_case_total(make(0x080, {}));
  for (std::uint32_t node = 1; node <= 3; ++node) {
    const Frame rpdo = make(0x200 + node, {0x0F, 0x00, 0x10, 0x27, 0x00, 0x00});
    const Frame tpdo = make(0x180 + node, {0x37, 0x06, 0xA0, 0x86, 0x01, 0x00});
    LONGS_EQUAL(reference_bits_on_wire(0x200 + node, {0x0F, 0x00, 0x10, 0x27, 0x00, 0x00}), frame_bits_on_wire(rpdo));
    LONGS_EQUAL(reference_bits_on_wire(0x180 + node, {0x37, 0x06, 0xA0, 0x86, 0x01, 0x00}), frame_bits_on_wire(tpdo));
    bits += frame_bits_on_wire(rpdo) + frame_bits_on_wire(tpdo);
    reference += reference_bits_on_wire(0x200 + node, {0x0F, 0x00, 0x10, 0x27, 0x00, 0x00}) +
                 reference_bits_on_wire(0x180 + node, {0x37, 0x06, 0xA0, 0x86, 0x01, 0x00});
    worst += worst_case_total(rpdo) + worst_case_total(tpdo);
  }
  LONGS_EQUAL(reference, bits);
  CHECK(bits >= 47U + 6U * (47U + 48U));  // 617: no stuff bit at all
  CHECK(bits <= worst);
  std::printf("\n  7-frame cycle: %u bits = %.1f %% of 1 Mbit/s x 1 ms (unstuffed 617, worst %u)\n", bits,
              static_cast<double>(bits) / 10.0, worst);
}
