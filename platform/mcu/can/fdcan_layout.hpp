// The FDCAN's message RAM and bit timing as data (RM0433, "FDCAN message
// RAM" and "Bit timing"): the words of the Rx FIFO and Tx buffer elements,
// the standard message ID filter element, the plan of the RAM's sections
// with the register words that point at them, the nominal bit timing and
// the bus-off recovery policy. Pure: no register is touched here, so the
// host's tests check every word against the manual's layout; the board's
// backend (fdcan_bus.*) only copies these words to and from the hardware.
//
// Classic CAN only (no FD frames, no bit-rate switching): an element is
// 4 words, 2 of header and 2 of data (the 8-byte element size, RXESC/TXESC = 0).
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>

#include "core/status.hpp"
#include "drivers/can/can_frame.hpp"

namespace robotenis::mcu::fdcan {

/// Words of one Rx or Tx element with an 8-byte data field.
inline constexpr std::size_t kElementWords = 4;
using Element = std::array<std::uint32_t, kElementWords>;

// Element header fields: word 0 (R0 / T0) and word 1 (R1 / T1).
inline constexpr std::uint32_t kEsi = 1U << 31;        // error state indicator
inline constexpr std::uint32_t kXtd = 1U << 30;        // extended (29-bit) identifier
inline constexpr std::uint32_t kRtr = 1U << 29;        // remote frame
inline constexpr std::uint32_t kStandardIdShift = 18;  // an 11-bit id sits in bits 28:18
inline constexpr std::uint32_t kExtendedIdMask = 0x1FFFFFFF;
inline constexpr std::uint32_t kDlcShift = 16;  // bits 19:16 of word 1
inline constexpr std::uint32_t kDlcMask = 0xF;
inline constexpr std::uint32_t kFdf = 1U << 21;      // FD frame
inline constexpr std::uint32_t kBrs = 1U << 20;      // bit-rate switch
inline constexpr std::uint32_t kTxEfc = 1U << 23;    // T1: store a Tx event
inline constexpr std::uint32_t kTxMarkerShift = 24;  // T1: message marker, 8 bits
inline constexpr std::uint32_t kRxAnmf = 1U << 31;   // R1: accepted non-matching frame
inline constexpr std::uint32_t kRxFidxShift = 24;    // R1: index of the filter that matched
inline constexpr std::uint32_t kRxFidxMask = 0x7F;
inline constexpr std::uint32_t kRxTimestampMask = 0xFFFF;  // R1: RXTS

/// T0..T3 of the Tx buffer element for `f` with message marker `marker`
/// (no Tx event stored, classic format).
/// @retval kInvalidArgument  dlc > 8, or the id does not fit its format
Result<Element> encode_tx_element(const can::Frame& f, std::uint8_t marker = 0);

/// What an Rx element carries besides the frame.
struct RxInfo {
  std::uint16_t timestamp = 0;  // RXTS, in the timestamp counter's units
  std::uint8_t filter_index = 0;
  bool matched_filter = true;  // false: accepted as non-matching (ANMF)
  bool error_passive = false;  // ESI: the transmitter was error passive
};

/// The frame of the Rx FIFO element R0..R3. A classic DLC of 9..15 means
/// 8 data bytes (ISO 11898-1); the frame then says dlc 8.
/// @retval kMalformed  an FD frame (FDF), which a classic controller never stores
Status decode_rx_element(const Element& words, can::Frame& out, RxInfo& info);

/// Where a standard filter sends what it matches (SFEC).
enum class FilterAction : std::uint8_t { kRxFifo0 = 1, kRxFifo1 = 2, kReject = 3 };
inline constexpr std::uint32_t kSftShift = 30;
inline constexpr std::uint32_t kSftClassic = 2;  // SFID1 = filter, SFID2 = mask
inline constexpr std::uint32_t kSftDisabled = 3;
inline constexpr std::uint32_t kSfecShift = 27;
inline constexpr std::uint32_t kSfid1Shift = 16;
inline constexpr std::uint32_t kSfidMask = 0x7FF;

/// The standard message ID filter element (S0) of `filter`: a classic
/// id/mask filter, so a standard frame matches when (id & mask) ==
/// (filter.id & mask), as can::Filter::admits says.
/// @retval kInvalidArgument  an extended filter, or an id or mask wider than 11 bits
Result<std::uint32_t> standard_filter_element(const can::Filter& filter, FilterAction action = FilterAction::kRxFifo0);

/// The sizes asked of the message RAM.
struct RamSizes {
  std::uint32_t standard_filters = 0;  // 0..128
  std::uint32_t rx_fifo0 = 0;          // 1..64 elements
  std::uint32_t tx_fifo = 0;           // 1..32 elements
};

/// The sections' word offsets from the message RAM's start, and the
/// register words that configure them.
struct RamPlan {
  std::uint32_t filters_word = 0;
  std::uint32_t rx_fifo0_word = 0;
  std::uint32_t tx_fifo_word = 0;
  std::uint32_t end_word = 0;  // first word after the plan
  std::uint32_t sidfc = 0;
  std::uint32_t rxf0c = 0;  // blocking mode, no watermark
  std::uint32_t txbc = 0;   // FIFO mode, no dedicated buffers
  std::uint32_t rxesc = 0;  // 8-byte data fields
  std::uint32_t txesc = 0;
};

/// Lays the standard filters, Rx FIFO 0 and the Tx FIFO out one after the
/// other from word `start_word` of the message RAM.
/// @retval kInvalidArgument   a size outside its range
/// @retval kCapacityExceeded  the plan does not fit the 2560-word RAM
Result<RamPlan> plan_message_ram(const RamSizes& sizes, std::uint32_t start_word = 0);

/// A nominal bit timing, in time quanta (the NBTP fields hold each minus one).
struct BitTiming {
  std::uint32_t prescaler = 0;  // kernel clock periods per time quantum
  std::uint32_t seg1 = 0;       // propagation + phase segment 1
  std::uint32_t seg2 = 0;       // phase segment 2
  std::uint32_t sjw = 0;        // resynchronization jump width
  std::uint32_t quanta() const { return 1 + seg1 + seg2; }
  /// [per mille] The sample point, from the start of the bit.
  std::uint32_t sample_point_permille() const { return 1000 * (1 + seg1) / quanta(); }
};

/// The bit timing that gives `bitrate_bps` exactly from `kernel_hz` with the
/// sample point nearest `sample_point_permille`: among the prescalers that
/// divide the bit exactly into 8..25 quanta, the smallest sample-point
/// error, then the most quanta. SJW = phase segment 2 (the widest allowed).
/// @retval kInvalidArgument  a zero rate, or a sample point outside 50..95 %
/// @retval kUnreachable      no prescaler divides the bit into 8..25 quanta
Result<BitTiming> nominal_bit_timing(std::uint32_t kernel_hz, std::uint32_t bitrate_bps,
                                     std::uint32_t sample_point_permille = 875);

/// The NBTP register word of `t` (fields in range: nominal_bit_timing's output).
std::uint32_t nbtp_word(const BitTiming& t);

/// The controller's error state from its protocol status register (PSR).
can::ErrorState error_state_from_psr(std::uint32_t psr);

/// Bus-off recovery (ISO 11898-1: a bus-off node rejoins after 128
/// occurrences of 11 recessive bits, which the M_CAN counts only once
/// software clears CCCR.INIT, set by the core on entering bus-off). This
/// policy waits `hold_off_us` after bus-off is seen before it clears INIT,
/// so a short on the bus does not turn into a storm of error frames; it
/// asks once per bus-off event.
class BusOffRecovery {
 public:
  explicit BusOffRecovery(std::uint64_t hold_off_us) : hold_off_us_(hold_off_us) {}

  /// Called with PSR.BO, CCCR.INIT and the time: true when INIT is to be
  /// cleared now (then the hardware runs the recovery sequence).
  bool clear_init_now(bool bus_off, bool init, std::uint64_t now_us);
  std::uint32_t bus_off_events() const { return events_; }
  std::uint32_t recoveries_started() const { return recoveries_; }

 private:
  enum class Phase : std::uint8_t { kOnBus, kHoldOff, kRecovering };
  std::uint64_t hold_off_us_;
  Phase phase_ = Phase::kOnBus;
  std::uint64_t since_us_ = 0;
  std::uint32_t events_ = 0;
  std::uint32_t recoveries_ = 0;
};

}  // namespace robotenis::mcu::fdcan
