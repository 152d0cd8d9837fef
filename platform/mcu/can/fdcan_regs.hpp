// The FDCAN (Bosch M_CAN core) of the STM32H743, from the reference manual
// RM0433 (section "FDCAN registers" and "FDCAN message RAM"): register
// offsets from an instance's base, the fields this backend writes, and the
// message RAM's place. Pure constants: the host's tests build them too.
#pragma once

#include <cstdint>

namespace robotenis::mcu::fdcan {

// Instances and the message RAM (10 KB shared by FDCAN1 and FDCAN2; offsets
// in the start-address fields count from its first byte).
inline constexpr std::uintptr_t kFdcan1Base = 0x4000A000;
inline constexpr std::uintptr_t kMessageRamBase = 0x4000AC00;
inline constexpr std::uint32_t kMessageRamWords = 2560;

// Registers (offsets).
inline constexpr std::uintptr_t kCrel = 0x000;  // core release
inline constexpr std::uintptr_t kEndn = 0x004;  // endianness test value, reads 0x87654321
inline constexpr std::uintptr_t kTest = 0x010;
inline constexpr std::uintptr_t kCccr = 0x018;   // CC control
inline constexpr std::uintptr_t kNbtp = 0x01C;   // nominal bit timing and prescaler
inline constexpr std::uintptr_t kEcr = 0x040;    // error counters
inline constexpr std::uintptr_t kPsr = 0x044;    // protocol status
inline constexpr std::uintptr_t kIr = 0x050;     // interrupt flags (write 1 to clear)
inline constexpr std::uintptr_t kIe = 0x054;     // interrupt enables
inline constexpr std::uintptr_t kIls = 0x058;    // interrupt line select
inline constexpr std::uintptr_t kIle = 0x05C;    // interrupt line enable
inline constexpr std::uintptr_t kGfc = 0x080;    // global filter configuration
inline constexpr std::uintptr_t kSidfc = 0x084;  // standard ID filter configuration
inline constexpr std::uintptr_t kXidfc = 0x088;  // extended ID filter configuration
inline constexpr std::uintptr_t kRxf0c = 0x0A0;  // Rx FIFO 0 configuration
inline constexpr std::uintptr_t kRxf0s = 0x0A4;  // Rx FIFO 0 status
inline constexpr std::uintptr_t kRxf0a = 0x0A8;  // Rx FIFO 0 acknowledge
inline constexpr std::uintptr_t kRxbc = 0x0AC;   // Rx buffer configuration
inline constexpr std::uintptr_t kRxf1c = 0x0B0;  // Rx FIFO 1 configuration
inline constexpr std::uintptr_t kRxesc = 0x0BC;  // Rx buffer/FIFO element size
inline constexpr std::uintptr_t kTxbc = 0x0C0;   // Tx buffer configuration
inline constexpr std::uintptr_t kTxfqs = 0x0C4;  // Tx FIFO/queue status
inline constexpr std::uintptr_t kTxesc = 0x0C8;  // Tx buffer element size
inline constexpr std::uintptr_t kTxbrp = 0x0CC;  // Tx buffer request pending
inline constexpr std::uintptr_t kTxbar = 0x0D0;  // Tx buffer add request
inline constexpr std::uintptr_t kTxbcr = 0x0D4;  // Tx buffer cancellation request
inline constexpr std::uintptr_t kTxefc = 0x0F0;  // Tx event FIFO configuration

inline constexpr std::uint32_t kEndiannessValue = 0x87654321;

// CCCR.
inline constexpr std::uint32_t kCccrInit = 1U << 0;
inline constexpr std::uint32_t kCccrCce = 1U << 1;   // configuration change enable (with INIT)
inline constexpr std::uint32_t kCccrDar = 1U << 6;   // disable automatic retransmission
inline constexpr std::uint32_t kCccrFdoe = 1U << 8;  // FD operation
inline constexpr std::uint32_t kCccrBrse = 1U << 9;  // bit-rate switching

// NBTP fields (each holds the value minus one).
inline constexpr std::uint32_t kNbtpNsjwShift = 25;   // 7 bits
inline constexpr std::uint32_t kNbtpNbrpShift = 16;   // 9 bits
inline constexpr std::uint32_t kNbtpNtseg1Shift = 8;  // 8 bits
inline constexpr std::uint32_t kNbtpNtseg2Shift = 0;  // 7 bits
inline constexpr std::uint32_t kMaxNsjw = 128;
inline constexpr std::uint32_t kMaxNbrp = 512;
inline constexpr std::uint32_t kMaxNtseg1 = 256;
inline constexpr std::uint32_t kMaxNtseg2 = 128;

// PSR.
inline constexpr std::uint32_t kPsrLecMask = 0x7;  // last error code
inline constexpr std::uint32_t kPsrErrorPassive = 1U << 5;
inline constexpr std::uint32_t kPsrErrorWarning = 1U << 6;
inline constexpr std::uint32_t kPsrBusOff = 1U << 7;

// ECR.
inline constexpr std::uint32_t kEcrTecMask = 0xFF;
inline constexpr std::uint32_t kEcrRecShift = 8;
inline constexpr std::uint32_t kEcrRecMask = 0x7F;

// IR flags this backend reads.
inline constexpr std::uint32_t kIrRf0n = 1U << 0;   // Rx FIFO 0 new message
inline constexpr std::uint32_t kIrRf0f = 1U << 2;   // Rx FIFO 0 full
inline constexpr std::uint32_t kIrRf0l = 1U << 3;   // Rx FIFO 0 message lost
inline constexpr std::uint32_t kIrMraf = 1U << 17;  // message RAM access failure
inline constexpr std::uint32_t kIrEp = 1U << 23;    // error passive changed
inline constexpr std::uint32_t kIrBo = 1U << 25;    // bus-off status changed
inline constexpr std::uint32_t kIrPea = 1U << 27;   // protocol error in the arbitration phase

// GFC: what happens to frames no filter matched, and to remote frames.
inline constexpr std::uint32_t kGfcAnfsShift = 4;   // non-matching standard frames
inline constexpr std::uint32_t kGfcAnfeShift = 2;   // non-matching extended frames
inline constexpr std::uint32_t kGfcReject = 2;      // 10 (or 11): reject
inline constexpr std::uint32_t kGfcRrfs = 1U << 1;  // reject remote standard frames
inline constexpr std::uint32_t kGfcRrfe = 1U << 0;  // reject remote extended frames

// SIDFC / RXF0C / TXBC: start addresses (byte offsets, bits 15:2) and sizes.
inline constexpr std::uint32_t kStartAddressShift = 2;
inline constexpr std::uint32_t kStartAddressMask = 0x3FFF;  // in words
inline constexpr std::uint32_t kSidfcLssShift = 16;         // 8 bits: 0..128 filters
inline constexpr std::uint32_t kRxf0cF0sShift = 16;         // 7 bits: 0..64 elements
inline constexpr std::uint32_t kTxbcTfqsShift = 24;         // 6 bits: 0..32 elements
inline constexpr std::uint32_t kTxbcNdtbShift = 16;         // dedicated Tx buffers
inline constexpr std::uint32_t kTxbcTfqm = 1U << 30;        // 1: queue, 0: FIFO

// RXF0S / RXF0A.
inline constexpr std::uint32_t kRxf0sFillMask = 0x7F;  // F0FL
inline constexpr std::uint32_t kRxf0sGetShift = 8;     // F0GI, 6 bits
inline constexpr std::uint32_t kIndexMask = 0x3F;
inline constexpr std::uint32_t kRxf0sFull = 1U << 24;
inline constexpr std::uint32_t kRxf0sLost = 1U << 25;

// TXFQS.
inline constexpr std::uint32_t kTxfqsPutShift = 16;  // TFQPI, 5 bits
inline constexpr std::uint32_t kTxfqsPutMask = 0x1F;
inline constexpr std::uint32_t kTxfqsFull = 1U << 21;

}  // namespace robotenis::mcu::fdcan
