#include "can/fdcan_layout.hpp"

#include "can/fdcan_regs.hpp"

namespace robotenis::mcu::fdcan {
namespace {

constexpr std::size_t kBytesPerWord = 4;
constexpr std::uint32_t kBitsPerByte = 8;
constexpr std::uint8_t kClassicMaxDlc = 8;
constexpr std::uint32_t kMaxStandardFilters = 128;
constexpr std::uint32_t kMaxRxFifoElements = 64;
constexpr std::uint32_t kMaxTxFifoElements = 32;
constexpr std::uint32_t kMinQuanta = 8;  // ISO 11898-1: a bit of 8..25 time quanta
constexpr std::uint32_t kMaxQuanta = 25;
constexpr std::uint32_t kMinSamplePoint = 500;
constexpr std::uint32_t kMaxSamplePoint = 950;
constexpr std::uint32_t kPerMille = 1000;

/// Data byte i sits in data word i / 4, bits 8 * (i % 4) upwards (byte 0 lowest).
std::uint32_t pack_data(const can::Frame& f, std::size_t word) {
  std::uint32_t w = 0;
  for (std::size_t b = 0; b < kBytesPerWord; ++b) {
    const std::size_t i = word * kBytesPerWord + b;
    if (i < f.dlc) {
      w |= static_cast<std::uint32_t>(f.data[i]) << (kBitsPerByte * b);
    }
  }
  return w;
}

}  // namespace

Result<Element> encode_tx_element(const can::Frame& f, std::uint8_t marker) {
  if (f.dlc > kClassicMaxDlc) {
    return Error{Status::kInvalidArgument, 0, "FDCAN Tx element: dlc", static_cast<double>(f.dlc), 8.0};
  }
  const std::uint32_t max_id = f.extended ? can::kMaxExtendedId : can::kMaxStandardId;
  if (f.id > max_id) {
    return Error{Status::kInvalidArgument, 0, "FDCAN Tx element: identifier", static_cast<double>(f.id),
                 static_cast<double>(max_id)};
  }
  Element e{};
  e[0] = f.extended ? (kXtd | f.id) : (f.id << kStandardIdShift);
  if (f.remote) {
    e[0] |= kRtr;
  }
  e[1] = (static_cast<std::uint32_t>(marker) << kTxMarkerShift) | (static_cast<std::uint32_t>(f.dlc) << kDlcShift);
  e[2] = pack_data(f, 0);
  e[3] = pack_data(f, 1);
  return e;
}

Status decode_rx_element(const Element& words, can::Frame& out, RxInfo& info) {
  const std::uint32_t r0 = words[0];
  const std::uint32_t r1 = words[1];
  if ((r1 & kFdf) != 0) {
    return Status::kMalformed;
  }
  out.extended = (r0 & kXtd) != 0;
  out.remote = (r0 & kRtr) != 0;
  out.id = out.extended ? (r0 & kExtendedIdMask) : ((r0 >> kStandardIdShift) & can::kMaxStandardId);
  const std::uint32_t dlc = (r1 >> kDlcShift) & kDlcMask;
  out.dlc = dlc > kClassicMaxDlc ? kClassicMaxDlc : static_cast<std::uint8_t>(dlc);
  out.data = {};
  if (!out.remote) {
    for (std::size_t i = 0; i < out.dlc; ++i) {
      const std::uint32_t w = words[2 + i / kBytesPerWord];
      out.data[i] = static_cast<std::uint8_t>(w >> (kBitsPerByte * (i % kBytesPerWord)));
    }
  }
  info.timestamp = static_cast<std::uint16_t>(r1 & kRxTimestampMask);
  info.filter_index = static_cast<std::uint8_t>((r1 >> kRxFidxShift) & kRxFidxMask);
  info.matched_filter = (r1 & kRxAnmf) == 0;
  info.error_passive = (r0 & kEsi) != 0;
  return Status::kOk;
}

Result<std::uint32_t> standard_filter_element(const can::Filter& filter, FilterAction action) {
  if (filter.extended) {
    return Error{Status::kInvalidArgument, 0, "FDCAN standard filter: an extended filter", 0.0, 0.0};
  }
  if (filter.id > kSfidMask) {
    return Error{Status::kInvalidArgument, 0, "FDCAN standard filter: identifier", static_cast<double>(filter.id),
                 static_cast<double>(kSfidMask)};
  }
  if (filter.mask > kSfidMask) {
    return Error{Status::kInvalidArgument, 0, "FDCAN standard filter: mask", static_cast<double>(filter.mask),
                 static_cast<double>(kSfidMask)};
  }
  return (kSftClassic << kSftShift) | (static_cast<std::uint32_t>(action) << kSfecShift) | (filter.id << kSfid1Shift) |
         filter.mask;
}

Result<RamPlan> plan_message_ram(const RamSizes& sizes, std::uint32_t start_word) {
  if (sizes.standard_filters > kMaxStandardFilters) {
    return Error{Status::kInvalidArgument, 0, "FDCAN standard filters", static_cast<double>(sizes.standard_filters),
                 static_cast<double>(kMaxStandardFilters)};
  }
  if (sizes.rx_fifo0 == 0 || sizes.rx_fifo0 > kMaxRxFifoElements) {
    return Error{Status::kInvalidArgument, 0, "FDCAN Rx FIFO 0 elements (1..64)", static_cast<double>(sizes.rx_fifo0),
                 static_cast<double>(kMaxRxFifoElements)};
  }
  if (sizes.tx_fifo == 0 || sizes.tx_fifo > kMaxTxFifoElements) {
    return Error{Status::kInvalidArgument, 0, "FDCAN Tx FIFO elements (1..32)", static_cast<double>(sizes.tx_fifo),
                 static_cast<double>(kMaxTxFifoElements)};
  }
  RamPlan p;
  p.filters_word = start_word;
  p.rx_fifo0_word = p.filters_word + sizes.standard_filters;  // one word a standard filter
  p.tx_fifo_word = p.rx_fifo0_word + sizes.rx_fifo0 * static_cast<std::uint32_t>(kElementWords);
  p.end_word = p.tx_fifo_word + sizes.tx_fifo * static_cast<std::uint32_t>(kElementWords);
  if (p.end_word > kMessageRamWords) {
    return Error{Status::kCapacityExceeded, 0, "FDCAN message RAM words", static_cast<double>(p.end_word),
                 static_cast<double>(kMessageRamWords)};
  }
  p.sidfc = (sizes.standard_filters << kSidfcLssShift) | (p.filters_word << kStartAddressShift);
  p.rxf0c = (sizes.rx_fifo0 << kRxf0cF0sShift) | (p.rx_fifo0_word << kStartAddressShift);
  p.txbc = (sizes.tx_fifo << kTxbcTfqsShift) | (p.tx_fifo_word << kStartAddressShift);
  p.rxesc = 0;
  p.txesc = 0;
  return p;
}

Result<BitTiming> nominal_bit_timing(std::uint32_t kernel_hz, std::uint32_t bitrate_bps,
                                     std::uint32_t sample_point_permille) {
  if (bitrate_bps == 0 || kernel_hz == 0) {
    return Error{Status::kInvalidArgument, 0, "FDCAN bit rate and kernel clock must not be zero", 0.0, 0.0};
  }
  if (sample_point_permille < kMinSamplePoint || sample_point_permille > kMaxSamplePoint) {
    return Error{Status::kInvalidArgument, 0, "FDCAN sample point [per mille]",
                 static_cast<double>(sample_point_permille), static_cast<double>(kMaxSamplePoint)};
  }
  BitTiming best;
  std::uint32_t best_error = kPerMille;
  for (std::uint32_t prescaler = 1; prescaler <= kMaxNbrp; ++prescaler) {
    const std::uint64_t per_bit = std::uint64_t{prescaler} * bitrate_bps;
    if (kernel_hz % per_bit != 0) {
      continue;
    }
    const auto quanta = static_cast<std::uint32_t>(kernel_hz / per_bit);
    if (quanta < kMinQuanta || quanta > kMaxQuanta) {
      continue;
    }
    // Phase segment 2 rounded to the nearest quantum; SYNC + seg1 the rest.
    const std::uint32_t seg2 = (quanta * (kPerMille - sample_point_permille) + kPerMille / 2) / kPerMille;
    BitTiming t;
    t.prescaler = prescaler;
    t.seg2 = seg2 == 0 ? 1 : seg2;
    t.seg1 = quanta - 1 - t.seg2;
    t.sjw = t.seg2;
    const std::uint32_t sp = t.sample_point_permille();
    const std::uint32_t error = sp > sample_point_permille ? sp - sample_point_permille : sample_point_permille - sp;
    if (error < best_error || (error == best_error && quanta > best.quanta())) {
      best = t;
      best_error = error;
    }
  }
  if (best.prescaler == 0) {
    return Error{Status::kUnreachable, 0, "FDCAN bit rate: no prescaler gives 8..25 quanta a bit",
                 static_cast<double>(bitrate_bps), static_cast<double>(kernel_hz)};
  }
  return best;
}

std::uint32_t nbtp_word(const BitTiming& t) {
  return ((t.sjw - 1) << kNbtpNsjwShift) | ((t.prescaler - 1) << kNbtpNbrpShift) | ((t.seg1 - 1) << kNbtpNtseg1Shift) |
         ((t.seg2 - 1) << kNbtpNtseg2Shift);
}

can::ErrorState error_state_from_psr(std::uint32_t psr) {
  if ((psr & kPsrBusOff) != 0) {
    return can::ErrorState::kBusOff;
  }
  if ((psr & kPsrErrorPassive) != 0) {
    return can::ErrorState::kErrorPassive;
  }
  return can::ErrorState::kErrorActive;
}

bool BusOffRecovery::clear_init_now(bool bus_off, bool init, std::uint64_t now_us) {
  switch (phase_) {
    case Phase::kOnBus:
    case Phase::kRecovering:
      if (bus_off && init) {  // entered bus-off (again): the core stopped and set INIT
        phase_ = Phase::kHoldOff;
        since_us_ = now_us;
        ++events_;
      } else if (!bus_off) {
        phase_ = Phase::kOnBus;
      }
      return false;
    case Phase::kHoldOff:
      if (!bus_off && !init) {
        phase_ = Phase::kOnBus;
        return false;
      }
      if (now_us - since_us_ < hold_off_us_) {
        return false;
      }
      phase_ = Phase::kRecovering;
      ++recoveries_;
      return true;
  }
  return false;
}

}  // namespace robotenis::mcu::fdcan
