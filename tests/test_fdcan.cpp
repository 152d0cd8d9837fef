// The FDCAN message-RAM encoding and bit timing of the STM32H743 backend
// (platform/mcu/can/fdcan_layout.*) against the reference manual RM0433:
// every expected word here is written by hand from the manual's tables of
// the Tx buffer element (T0: ESI 31, XTD 30, RTR 29, ID 28:0 with an 11-bit
// id in 28:18; T1: MM 31:24, EFC 23, FDF 21, BRS 20, DLC 19:16; T2/T3: data
// bytes 0..7, byte 0 in bits 7:0), the Rx FIFO element (R0 as T0; R1: ANMF 31,
// FIDX 30:24, FDF 21, BRS 20, DLC 19:16, RXTS 15:0), the standard message ID
// filter element (SFT 31:30, SFEC 29:27, SFID1 26:16, SFID2 10:0), the
// start-address registers (SIDFC: LSS 23:16, FLSSA 15:2; RXF0C: F0S 22:16,
// F0SA 15:2; TXBC: TFQS 29:24, TBSA 15:2) and NBTP (NSJW 31:25, NBRP 24:16,
// NTSEG1 15:8, NTSEG2 6:0, each the value minus one).
#include <array>
#include <cstdint>
#include <set>
#include <vector>

#include <CppUTest/TestHarness.h>

#include "can/fdcan_layout.hpp"
#include "can/fdcan_regs.hpp"
#include "drivers/canopen/codec.hpp"

namespace fdcan = robotenis::mcu::fdcan;
using robotenis::Status;
using robotenis::can::ErrorState;
using robotenis::can::Filter;
using robotenis::can::Frame;

namespace {

Frame frame(std::uint32_t id, std::initializer_list<std::uint8_t> data, bool extended = false) {
  Frame f;
  f.id = id;
  f.extended = extended;
  f.dlc = static_cast<std::uint8_t>(data.size());
  std::size_t i = 0;
  for (std::uint8_t b : data) f.data[i++] = b;
  return f;
}

/// The manual's acceptance filtering for standard data frames, applied to a
/// list of S0 words: the first enabled element that matches decides (SFEC
/// 001: store in FIFO 0, 011: reject); a classic filter (SFT 10) matches
/// when (id & SFID2) == (SFID1 & SFID2); nothing matched: GFC.ANFS = 10, reject.
bool hardware_accepts(const std::vector<std::uint32_t>& list, std::uint32_t id) {
  for (std::uint32_t s0 : list) {
    const std::uint32_t sft = s0 >> 30;
    const std::uint32_t sfec = (s0 >> 27) & 0x7;
    const std::uint32_t sfid1 = (s0 >> 16) & 0x7FF;
    const std::uint32_t sfid2 = s0 & 0x7FF;
    if (sft != 2 || sfec == 0) continue;  // only classic filters are written
    if ((id & sfid2) == (sfid1 & sfid2)) return sfec == 1;
  }
  return false;
}

}  // namespace

TEST_GROUP(FdcanTxElement){};

TEST(FdcanTxElement, StandardDataFrameWordsAsTheManualLaysThemOut) {
  const auto e = fdcan::encode_tx_element(frame(0x201, {1, 2, 3, 4, 5, 6, 7, 8}), 0x5A);
  CHECK_TRUE(e.ok());
  // T0: 0x201 in bits 28:18 = 0x201 * 2^18.
  UNSIGNED_LONGS_EQUAL(0x08040000, e.value()[0]);
  // T1: MM 0x5A in 31:24, DLC 8 in 19:16, EFC 0, FDF 0, BRS 0.
  UNSIGNED_LONGS_EQUAL(0x5A080000, e.value()[1]);
  UNSIGNED_LONGS_EQUAL(0x04030201, e.value()[2]);
  UNSIGNED_LONGS_EQUAL(0x08070605, e.value()[3]);
}

TEST(FdcanTxElement, ExtendedRemoteAndShortFrames) {
  Frame f = frame(0x1ABCDEF1, {}, true);
  f.remote = true;
  f.dlc = 2;  // a remote frame asks for 2 bytes
  auto e = fdcan::encode_tx_element(f);
  CHECK_TRUE(e.ok());
  UNSIGNED_LONGS_EQUAL(0x40000000 | 0x20000000 | 0x1ABCDEF1, e.value()[0]);
  UNSIGNED_LONGS_EQUAL(0x00020000, e.value()[1]);
  // The highest standard id fills bits 28:18 and nothing else; 3 bytes leave the rest zero.
  e = fdcan::encode_tx_element(frame(0x7FF, {0xAA, 0xBB, 0xCC}));
  CHECK_TRUE(e.ok());
  UNSIGNED_LONGS_EQUAL(0x1FFC0000, e.value()[0]);
  UNSIGNED_LONGS_EQUAL(0x00030000, e.value()[1]);
  UNSIGNED_LONGS_EQUAL(0x00CCBBAA, e.value()[2]);
  UNSIGNED_LONGS_EQUAL(0, e.value()[3]);
}

TEST(FdcanTxElement, RefusesWhatAClassicFrameCannotCarry) {
  Frame f = frame(0x100, {});
  f.dlc = 9;
  auto e = fdcan::encode_tx_element(f);
  CHECK_TRUE(e.status() == Status::kInvalidArgument);
  STRCMP_CONTAINS("dlc", e.error().what);
  e = fdcan::encode_tx_element(frame(0x800, {1}));
  CHECK_TRUE(e.status() == Status::kInvalidArgument);
  STRCMP_CONTAINS("identifier", e.error().what);
  e = fdcan::encode_tx_element(frame(0x20000000, {1}, true));
  CHECK_TRUE(e.status() == Status::kInvalidArgument);
}

TEST_GROUP(FdcanRxElement){};

TEST(FdcanRxElement, StandardFrameFromHandWrittenWords) {
  // TPDO1 of node 1 (0x181), 6 bytes, matched by filter 3, time stamp 0x1234.
  const fdcan::Element words{0x181U << 18, (3U << 24) | (6U << 16) | 0x1234U, 0x44332211, 0x00006655};
  Frame f;
  fdcan::RxInfo info;
  CHECK_TRUE(fdcan::decode_rx_element(words, f, info) == Status::kOk);
  UNSIGNED_LONGS_EQUAL(0x181, f.id);
  CHECK_FALSE(f.extended);
  CHECK_FALSE(f.remote);
  UNSIGNED_LONGS_EQUAL(6, f.dlc);
  const std::array<std::uint8_t, 8> expected{0x11, 0x22, 0x33, 0x44, 0x55, 0x66, 0, 0};
  CHECK_TRUE(f.data == expected);
  UNSIGNED_LONGS_EQUAL(0x1234, info.timestamp);
  UNSIGNED_LONGS_EQUAL(3, info.filter_index);
  CHECK_TRUE(info.matched_filter);
  CHECK_FALSE(info.error_passive);
}

TEST(FdcanRxElement, ExtendedFrameFlagsAndLongDlc) {
  // ESI, XTD, id 0x0123ABCD; ANMF; DLC 12 (a classic frame of 8 bytes).
  const fdcan::Element words{0x80000000U | 0x40000000U | 0x0123ABCDU, 0x80000000U | (12U << 16), 0x04030201,
                             0x08070605};
  Frame f;
  fdcan::RxInfo info;
  CHECK_TRUE(fdcan::decode_rx_element(words, f, info) == Status::kOk);
  CHECK_TRUE(f.extended);
  UNSIGNED_LONGS_EQUAL(0x0123ABCD, f.id);
  UNSIGNED_LONGS_EQUAL(8, f.dlc);
  UNSIGNED_LONGS_EQUAL(8, f.data[7]);
  CHECK_FALSE(info.matched_filter);
  CHECK_TRUE(info.error_passive);
}

TEST(FdcanRxElement, RemoteFrameHasNoDataAndFdFramesAreRefused) {
  Frame f = frame(0x700, {9, 9});
  fdcan::RxInfo info;
  CHECK_TRUE(fdcan::decode_rx_element({0x20000000U | (0x705U << 18), 1U << 16, 0xFFFFFFFF, 0xFFFFFFFF}, f, info) ==
             Status::kOk);
  CHECK_TRUE(f.remote);
  UNSIGNED_LONGS_EQUAL(0x705, f.id);
  UNSIGNED_LONGS_EQUAL(1, f.dlc);
  UNSIGNED_LONGS_EQUAL(0, f.data[0]);
  CHECK_TRUE(fdcan::decode_rx_element({0x181U << 18, (1U << 21) | (8U << 16), 0, 0}, f, info) == Status::kMalformed);
}

TEST(FdcanRxElement, WhatIsSentIsReadBackThroughTheSharedHeaderLayout) {
  // R0/R1 share T0/T1's id, format and DLC fields: a frame in loop-back
  // mode is received as sent (the marker bits are R1's FIDX/ANMF there).
  for (const Frame& sent :
       {frame(0x080, {}), frame(0x601, {0x40, 0x41, 0x60, 0, 0, 0, 0, 0}), frame(0x10000000, {1, 2, 3, 4, 5}, true)}) {
    auto e = fdcan::encode_tx_element(sent);
    CHECK_TRUE(e.ok());
    Frame got;
    fdcan::RxInfo info;
    CHECK_TRUE(fdcan::decode_rx_element(e.value(), got, info) == Status::kOk);
    UNSIGNED_LONGS_EQUAL(sent.id, got.id);
    CHECK_EQUAL(sent.extended, got.extended);
    UNSIGNED_LONGS_EQUAL(sent.dlc, got.dlc);
    CHECK_TRUE(sent.data == got.data);
  }
}

TEST_GROUP(FdcanFilter){};

TEST(FdcanFilter, ClassicFilterWordByHand) {
  // SFT 10, SFEC 001 (Rx FIFO 0), SFID1 0x181, SFID2 (mask) 0x7FF.
  const auto s0 = fdcan::standard_filter_element(robotenis::canopen::exact_cob_filter(0x181));
  CHECK_TRUE(s0.ok());
  UNSIGNED_LONGS_EQUAL(0x898107FF, s0.value());
  // A reject filter for 0x700..0x77F: SFEC 011, mask 0x780.
  const auto r = fdcan::standard_filter_element(Filter{0x700, 0x780, false}, fdcan::FilterAction::kReject);
  CHECK_TRUE(r.ok());
  UNSIGNED_LONGS_EQUAL(0x80000000U | (3U << 27) | (0x700U << 16) | 0x780U, r.value());
}

TEST(FdcanFilter, TheMastersFilterListPassesExactlyWhatTheMasterTakes) {
  const std::array<std::uint8_t, 3> nodes{1, 2, 3};
  const auto filters = robotenis::canopen::master_receive_filters(nodes);
  std::vector<std::uint32_t> list;
  for (const Filter& f : filters) {
    const auto s0 = fdcan::standard_filter_element(f);
    CHECK_TRUE(s0.ok());
    list.push_back(s0.value());
  }
  // The master takes TPDO1 (0x180+n), EMCY (0x080+n), SDO response (0x580+n), heartbeat (0x700+n).
  std::set<std::uint32_t> wanted;
  for (std::uint32_t n : nodes) {
    for (std::uint32_t base : {0x180U, 0x080U, 0x580U, 0x700U}) wanted.insert(base + n);
  }
  std::size_t accepted = 0;
  for (std::uint32_t id = 0; id <= 0x7FF; ++id) {
    const bool hw = hardware_accepts(list, id);
    CHECK_EQUAL(wanted.count(id) == 1, hw);
    accepted += hw ? 1 : 0;
  }
  UNSIGNED_LONGS_EQUAL(12, accepted);
}

TEST(FdcanFilter, RefusesWhatAStandardElementCannotHold) {
  auto s0 = fdcan::standard_filter_element(Filter{0x181, 0x7FF, true});
  CHECK_TRUE(s0.status() == Status::kInvalidArgument);
  STRCMP_CONTAINS("extended", s0.error().what);
  s0 = fdcan::standard_filter_element(Filter{0x800, 0x7FF, false});
  CHECK_TRUE(s0.status() == Status::kInvalidArgument);
  s0 = fdcan::standard_filter_element(Filter{0x100, 0xFFF, false});
  CHECK_TRUE(s0.status() == Status::kInvalidArgument);
  STRCMP_CONTAINS("mask", s0.error().what);
}

TEST_GROUP(FdcanRam){};

TEST(FdcanRam, PlanAndRegisterWordsByHand) {
  // 12 filters (words 0..11), 32 Rx elements of 4 words (12..139), 16 Tx elements (140..203).
  const auto p = fdcan::plan_message_ram({12, 32, 16});
  CHECK_TRUE(p.ok());
  UNSIGNED_LONGS_EQUAL(0, p.value().filters_word);
  UNSIGNED_LONGS_EQUAL(12, p.value().rx_fifo0_word);
  UNSIGNED_LONGS_EQUAL(140, p.value().tx_fifo_word);
  UNSIGNED_LONGS_EQUAL(204, p.value().end_word);
  UNSIGNED_LONGS_EQUAL(0x000C0000, p.value().sidfc);  // LSS 12, FLSSA 0
  UNSIGNED_LONGS_EQUAL(0x00200030, p.value().rxf0c);  // F0S 32, F0SA = 12 words = byte 0x30
  UNSIGNED_LONGS_EQUAL(0x10000230, p.value().txbc);   // TFQS 16, TBSA = 140 words = byte 0x230, FIFO mode
  UNSIGNED_LONGS_EQUAL(0, p.value().rxesc);           // F0DS 000: 8-byte data field
  UNSIGNED_LONGS_EQUAL(0, p.value().txesc);
  // Behind another instance's share: every start moves by the offset.
  const auto q = fdcan::plan_message_ram({12, 32, 16}, 1280);
  CHECK_TRUE(q.ok());
  UNSIGNED_LONGS_EQUAL((12U << 16) | (1280U << 2), q.value().sidfc);
  UNSIGNED_LONGS_EQUAL((32U << 16) | ((1280U + 12U) << 2), q.value().rxf0c);
}

TEST(FdcanRam, RefusesSizesTheRegistersOrTheRamCannotHold) {
  CHECK_TRUE(fdcan::plan_message_ram({129, 32, 16}).status() == Status::kInvalidArgument);
  CHECK_TRUE(fdcan::plan_message_ram({12, 0, 16}).status() == Status::kInvalidArgument);
  CHECK_TRUE(fdcan::plan_message_ram({12, 65, 16}).status() == Status::kInvalidArgument);
  CHECK_TRUE(fdcan::plan_message_ram({12, 32, 33}).status() == Status::kInvalidArgument);
  // 128 + 64 * 4 + 32 * 4 = 512 words fit at 2048 exactly, not one word later.
  CHECK_TRUE(fdcan::plan_message_ram({128, 64, 32}, 2048).ok());
  const auto full = fdcan::plan_message_ram({128, 64, 32}, 2049);
  CHECK_TRUE(full.status() == Status::kCapacityExceeded);
  STRCMP_CONTAINS("message RAM", full.error().what);
}

TEST_GROUP(FdcanBitTiming){};

TEST(FdcanBitTiming, OneMegabitFrom80MHzAt87Point5Percent) {
  const auto t = fdcan::nominal_bit_timing(80'000'000, 1'000'000, 875);
  CHECK_TRUE(t.ok());
  // 80 MHz / 1 Mbit/s = 80 kernel clocks a bit; 5 x 16 quanta: SYNC 1 + 13, then 2.
  UNSIGNED_LONGS_EQUAL(5, t.value().prescaler);
  UNSIGNED_LONGS_EQUAL(16, t.value().quanta());
  UNSIGNED_LONGS_EQUAL(13, t.value().seg1);
  UNSIGNED_LONGS_EQUAL(2, t.value().seg2);
  UNSIGNED_LONGS_EQUAL(2, t.value().sjw);
  UNSIGNED_LONGS_EQUAL(875, t.value().sample_point_permille());
  // NSJW 1 << 25 | NBRP 4 << 16 | NTSEG1 12 << 8 | NTSEG2 1.
  UNSIGNED_LONGS_EQUAL(0x02040C01, fdcan::nbtp_word(t.value()));
}

TEST(FdcanBitTiming, EveryCiaRateIsExactWithTheSamplePointNear87Point5) {
  for (std::uint32_t rate : {1'000'000U, 800'000U, 500'000U, 250'000U, 125'000U, 50'000U, 20'000U, 10'000U}) {
    const auto t = fdcan::nominal_bit_timing(80'000'000, rate);
    CHECK_TRUE(t.ok());
    const fdcan::BitTiming& b = t.value();
    // The bit time is exact: kernel clocks a bit = prescaler x quanta.
    UNSIGNED_LONGS_EQUAL(80'000'000U / rate, b.prescaler * b.quanta());
    CHECK_TRUE(b.quanta() >= 8 && b.quanta() <= 25);
    CHECK_TRUE(b.prescaler <= 512 && b.seg1 <= 256 && b.seg2 <= 128 && b.sjw <= b.seg2);
    // 1000 * (1 + seg1) / quanta within 0.5 % of 87.5 %, measured from the segments.
    const double sp = static_cast<double>(1 + b.seg1) / static_cast<double>(b.quanta());
    DOUBLES_EQUAL(0.875, sp, 0.0051);
  }
}

TEST(FdcanBitTiming, FromTheEightMegahertzOscillator) {
  // HSE 8 MHz: 8 quanta of one clock, 7 before the sample point.
  const auto t = fdcan::nominal_bit_timing(8'000'000, 1'000'000);
  CHECK_TRUE(t.ok());
  UNSIGNED_LONGS_EQUAL(1, t.value().prescaler);
  UNSIGNED_LONGS_EQUAL(6, t.value().seg1);
  UNSIGNED_LONGS_EQUAL(1, t.value().seg2);
  UNSIGNED_LONGS_EQUAL(0x00000500, fdcan::nbtp_word(t.value()));
}

TEST(FdcanBitTiming, RefusesWhatCannotBeTimed) {
  auto t = fdcan::nominal_bit_timing(7'000'000, 1'000'000);  // 7 clocks a bit: fewer than 8 quanta
  CHECK_TRUE(t.status() == Status::kUnreachable);
  t = fdcan::nominal_bit_timing(80'000'000, 0);
  CHECK_TRUE(t.status() == Status::kInvalidArgument);
  t = fdcan::nominal_bit_timing(80'000'000, 1'000'000, 990);
  CHECK_TRUE(t.status() == Status::kInvalidArgument);
  STRCMP_CONTAINS("sample point", t.error().what);
  t = fdcan::nominal_bit_timing(80'000'000, 1'000'003);  // no integer division of the bit
  CHECK_TRUE(t.status() == Status::kUnreachable);
}

TEST_GROUP(FdcanErrorState){};

TEST(FdcanErrorState, FromTheProtocolStatusBits) {
  // PSR: EP bit 5, EW bit 6, BO bit 7; LEC in 2:0.
  CHECK_TRUE(fdcan::error_state_from_psr(0x00000007) == ErrorState::kErrorActive);
  CHECK_TRUE(fdcan::error_state_from_psr(0x00000040) == ErrorState::kErrorActive);
  CHECK_TRUE(fdcan::error_state_from_psr(0x00000060) == ErrorState::kErrorPassive);
  CHECK_TRUE(fdcan::error_state_from_psr(0x000000E0) == ErrorState::kBusOff);
  CHECK_TRUE(fdcan::error_state_from_psr(0x00000080) == ErrorState::kBusOff);
}

TEST(FdcanErrorState, BusOffRecoveryWaitsThenClearsInitOncePerEvent) {
  fdcan::BusOffRecovery r(100'000);
  CHECK_FALSE(r.clear_init_now(false, false, 0));
  CHECK_FALSE(r.clear_init_now(true, true, 1'000));  // bus-off seen: the hold-off starts
  UNSIGNED_LONGS_EQUAL(1, r.bus_off_events());
  CHECK_FALSE(r.clear_init_now(true, true, 100'999));
  CHECK_TRUE(r.clear_init_now(true, true, 101'000));
  UNSIGNED_LONGS_EQUAL(1, r.recoveries_started());
  // INIT cleared, BO still set while the 128 x 11 recessive bits are counted: nothing more.
  CHECK_FALSE(r.clear_init_now(true, false, 101'500));
  CHECK_FALSE(r.clear_init_now(true, false, 500'000));
  CHECK_FALSE(r.clear_init_now(false, false, 502'000));  // back on the bus
  // A second bus-off is a second event with its own hold-off.
  CHECK_FALSE(r.clear_init_now(true, true, 600'000));
  CHECK_FALSE(r.clear_init_now(true, true, 650'000));
  CHECK_TRUE(r.clear_init_now(true, true, 700'000));
  UNSIGNED_LONGS_EQUAL(2, r.bus_off_events());
  UNSIGNED_LONGS_EQUAL(2, r.recoveries_started());
}
