// The SLCAN codec of the MCU's serial CAN link (platform/mcu/can/slcan.*)
// against the Lawicel text protocol: lines written out by hand from the
// protocol's definition (t/T/r/R, hex id, DLC, hex data, CR; CR, BEL, z/Z
// answers; Sn bit rates), in both directions.
#include <cstring>
#include <string>

#include <CppUTest/TestHarness.h>

#include "can/slcan.hpp"

namespace slcan = robotenis::mcu::slcan;
using robotenis::can::Frame;

namespace {

std::string encode(const Frame& f) {
  char buf[slcan::kMaxLine];
  const std::size_t n = slcan::encode(f, buf, sizeof buf);
  return std::string(buf, n);
}

Frame frame(std::uint32_t id, std::initializer_list<std::uint8_t> data, bool extended = false) {
  Frame f;
  f.id = id;
  f.extended = extended;
  f.dlc = static_cast<std::uint8_t>(data.size());
  std::size_t i = 0;
  for (std::uint8_t b : data) f.data[i++] = b;
  return f;
}

/// Feeds `text` to a decoder; returns the last event and the frame it gave.
slcan::Event feed(slcan::Decoder& d, const std::string& text, Frame& out) {
  slcan::Event last = slcan::Event::kNone;
  for (char c : text) {
    const slcan::Event e = d.push(c, out);
    if (e != slcan::Event::kNone) last = e;
  }
  return last;
}

}  // namespace

TEST_GROUP(Slcan){};

TEST(Slcan, EncodesStandardFramesAsTheProtocolWritesThem) {
  // A CiA 402 TPDO1 of node 1 (0x181): statusword 0x0637, position 0x00001000.
  STRCMP_EQUAL("t1816370600100000\r", encode(frame(0x181, {0x37, 0x06, 0x00, 0x10, 0x00, 0x00})).c_str());
  STRCMP_EQUAL("t0800\r", encode(frame(0x080, {})).c_str());  // SYNC: no data
  STRCMP_EQUAL("t7FF8FFEEDDCCBBAA9988\r",
               encode(frame(0x7FF, {0xFF, 0xEE, 0xDD, 0xCC, 0xBB, 0xAA, 0x99, 0x88})).c_str());
}

TEST(Slcan, EncodesExtendedAndRemoteFrames) {
  STRCMP_EQUAL("T123456782DEAD\r", encode(frame(0x12345678, {0xDE, 0xAD}, true)).c_str());
  Frame r = frame(0x701, {});
  r.remote = true;
  r.dlc = 1;
  STRCMP_EQUAL("r7011\r", encode(r).c_str());
  r.extended = true;
  STRCMP_EQUAL("R000007011\r", encode(r).c_str());
}

TEST(Slcan, RefusesFramesItCannotWrite) {
  char buf[slcan::kMaxLine];
  LONGS_EQUAL(0, slcan::encode(frame(0x800, {1}), buf, sizeof buf));             // 12-bit standard id
  LONGS_EQUAL(0, slcan::encode(frame(0x20000000, {1}, true), buf, sizeof buf));  // 30-bit id
  Frame nine = frame(0x100, {});
  nine.dlc = 9;
  LONGS_EQUAL(0, slcan::encode(nine, buf, sizeof buf));
  LONGS_EQUAL(0, slcan::encode(frame(0x100, {1, 2}), buf, 9));  // "t10021202\r" needs 10
  LONGS_EQUAL(10, slcan::encode(frame(0x100, {1, 2}), buf, 10));
}

TEST(Slcan, BitRateCommands) {
  char buf[4];
  LONGS_EQUAL(3, slcan::encode_bitrate(1'000'000, buf, sizeof buf));
  STRCMP_EQUAL("S8\r", std::string(buf, 3).c_str());
  LONGS_EQUAL(3, slcan::encode_bitrate(10'000, buf, sizeof buf));
  STRCMP_EQUAL("S0\r", std::string(buf, 3).c_str());
  LONGS_EQUAL(3, slcan::encode_bitrate(125'000, buf, sizeof buf));
  STRCMP_EQUAL("S4\r", std::string(buf, 3).c_str());
  LONGS_EQUAL(0, slcan::encode_bitrate(333'333, buf, sizeof buf));
}

TEST(Slcan, DecodesFramesInEitherCaseWithOrWithoutTimeStamp) {
  slcan::Decoder d;
  Frame f;
  CHECK(slcan::Event::kFrame == feed(d, "t0A1311aaBB\r", f));
  LONGS_EQUAL(0x0A1, f.id);
  CHECK_FALSE(f.extended);
  LONGS_EQUAL(3, f.dlc);
  LONGS_EQUAL(0x11, f.data[0]);
  LONGS_EQUAL(0xAA, f.data[1]);
  LONGS_EQUAL(0xBB, f.data[2]);
  CHECK(slcan::Event::kFrame == feed(d, "t08001F2A\r", f));  // SYNC with a time stamp
  LONGS_EQUAL(0x080, f.id);
  LONGS_EQUAL(0, f.dlc);
  CHECK(slcan::Event::kFrame == feed(d, "T1FFFFFFF10F\r", f));
  CHECK(f.extended);
  LONGS_EQUAL(0x1FFFFFFF, f.id);
  LONGS_EQUAL(0x0F, f.data[0]);
  CHECK(slcan::Event::kFrame == feed(d, "r7011\r", f));
  CHECK(f.remote);
  LONGS_EQUAL(1, f.dlc);
}

TEST(Slcan, DecodesTheAdaptersAnswers) {
  slcan::Decoder d;
  Frame f;
  CHECK(slcan::Event::kOk == feed(d, "\r", f));
  CHECK(slcan::Event::kTxDone == feed(d, "z\r", f));
  CHECK(slcan::Event::kTxDone == feed(d, "Z\r", f));
  CHECK(slcan::Event::kError == feed(d, "\a", f));
  LONGS_EQUAL(0, d.malformed());
}

TEST(Slcan, CountsMalformedLinesAndRecovers) {
  slcan::Decoder d;
  Frame f;
  CHECK(slcan::Event::kMalformed == feed(d, "x12\r", f));                      // not a frame
  CHECK(slcan::Event::kMalformed == feed(d, "t1009\r", f));                    // dlc 9
  CHECK(slcan::Event::kMalformed == feed(d, "t80011\r", f));                   // id 0x800 in a standard frame
  CHECK(slcan::Event::kMalformed == feed(d, "t1001123\r", f));                 // 3 data digits for dlc 1
  CHECK(slcan::Event::kMalformed == feed(d, "t1001G0\r", f));                  // not hex
  CHECK(slcan::Event::kMalformed == feed(d, std::string(60, '1') + "\r", f));  // far too long
  LONGS_EQUAL(6, d.malformed());
  CHECK(slcan::Event::kFrame == feed(d, "t1231FF\r", f));  // and the next line is read
  LONGS_EQUAL(0x123, f.id);
}

TEST(Slcan, EveryFrameItWritesItReadsBack) {
  slcan::Decoder d;
  for (std::uint32_t id : {0x000u, 0x080u, 0x181u, 0x7FFu}) {
    for (std::uint8_t dlc = 0; dlc <= 8; ++dlc) {
      for (bool extended : {false, true}) {
        Frame in;
        in.id = extended ? id << 18 | 0x2A5A5u : id;
        in.extended = extended;
        in.dlc = dlc;
        for (std::uint8_t i = 0; i < dlc; ++i) in.data[i] = static_cast<std::uint8_t>(0x11 * i + id);
        Frame out;
        CHECK(slcan::Event::kFrame == feed(d, encode(in), out));
        LONGS_EQUAL(in.id, out.id);
        CHECK_EQUAL(in.extended, out.extended);
        LONGS_EQUAL(in.dlc, out.dlc);
        MEMCMP_EQUAL(in.data.data(), out.data.data(), dlc);
      }
    }
  }
}
