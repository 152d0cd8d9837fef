// The SLCAN (Lawicel CAN232/CANUSB) text protocol: CAN frames as ASCII lines
// over a serial link, the language of USB-serial CAN adapters and of
// python-can's `slcan` interface. Pure encoding and decoding, under the
// firmware's rules (no heap, no OS): the MCU's UART backend and the host's
// tests use the same code.
//
//   t iii l dd..  CR   a standard frame: 3 hex digits of id, the DLC, 2 hex digits a byte
//   T iiiiiiii l dd.. CR   an extended frame (29-bit id, 8 hex digits)
//   r iii l CR / R iiiiiiii l CR   remote frames
//   an optional 4-hex-digit time stamp may follow the data (adapters with Z1)
//   Sn CR   bit rate (S0 10 kbit/s ... S8 1 Mbit/s); O CR open; C CR close
//   answers: CR ok, BEL error; z CR / Z CR after a transmitted t / T frame
// Hex digits are written in upper case and read in either case.
#pragma once

#include <cstddef>
#include <cstdint>

#include "drivers/can/can_frame.hpp"

namespace robotenis::mcu::slcan {

inline constexpr char kEndOfLine = '\r';
inline constexpr char kBell = '\a';
/// The longest line: T, 8 id digits, the DLC, 16 data digits, a 4-digit time stamp, CR.
inline constexpr std::size_t kMaxLine = 1 + 8 + 1 + 16 + 4 + 1;
inline constexpr std::uint32_t kMaxStandardId = 0x7FF;
inline constexpr std::uint32_t kMaxExtendedId = 0x1FFFFFFF;
inline constexpr std::uint8_t kMaxDlc = 8;

/// Writes `f` as one line (with its CR) into `out`.
/// @return the line's length, or 0 when the frame is invalid (id out of
///         range, dlc > 8) or `size` is too small; nothing useful is written then
std::size_t encode(const can::Frame& f, char* out, std::size_t size);

/// Writes the bit-rate command for `bitrate_bps` ("S8\r" for 1 Mbit/s).
/// @return its length, or 0 when the rate is not one of SLCAN's nine
std::size_t encode_bitrate(std::uint32_t bitrate_bps, char* out, std::size_t size);

/// What a completed line was.
enum class Event : std::uint8_t {
  kNone,       // the line is not complete yet
  kFrame,      // a CAN frame (in `out`)
  kOk,         // CR alone: a command accepted
  kTxDone,     // z / Z: the adapter sent a frame
  kError,      // BEL: a command refused
  kMalformed,  // a line that is not SLCAN (counted, ignored)
};

/// Reads a byte stream, one byte at a time (in an interrupt, or from a ring
/// the interrupt fills), and reports each completed line.
class Decoder {
 public:
  /// Takes the next byte; when it completes a line, returns what it was
  /// (and fills `out` for kFrame).
  Event push(char byte, can::Frame& out);
  std::uint64_t malformed() const { return malformed_; }

 private:
  Event finish(can::Frame& out);

  char line_[kMaxLine] = {};
  std::size_t length_ = 0;
  bool overflow_ = false;
  std::uint64_t malformed_ = 0;
};

/// Decodes one whole line (without its CR) as a frame.
/// @retval true  `out` holds the frame
bool decode_frame(const char* line, std::size_t length, can::Frame& out);

}  // namespace robotenis::mcu::slcan
