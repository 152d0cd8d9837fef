#include "can/slcan.hpp"

namespace robotenis::mcu::slcan {
namespace {

constexpr std::size_t kStandardIdDigits = 3;
constexpr std::size_t kExtendedIdDigits = 8;
constexpr std::size_t kDigitsPerByte = 2;
constexpr std::size_t kTimestampDigits = 4;
constexpr std::uint32_t kNibbleBits = 4;
constexpr std::uint32_t kNibbleMask = 0xF;
constexpr int kDigitsBeforeLetters = 10;
constexpr int kNotHex = -1;

/// The nine SLCAN bit rates, S0 to S8.
constexpr std::uint32_t kBitrates_bps[] = {10'000,  20'000,  50'000,  100'000,  125'000,
                                           250'000, 500'000, 800'000, 1'000'000};

constexpr char kHexDigits[] = "0123456789ABCDEF";

char hex_digit(std::uint32_t v) { return kHexDigits[v & kNibbleMask]; }

int hex_value(char c) {
  if (c >= '0' && c <= '9') {
    return c - '0';
  }
  if (c >= 'A' && c <= 'F') {
    return c - 'A' + kDigitsBeforeLetters;
  }
  if (c >= 'a' && c <= 'f') {
    return c - 'a' + kDigitsBeforeLetters;
  }
  return kNotHex;
}

void put_hex(std::uint32_t v, std::size_t digits, char* out) {
  for (std::size_t i = 0; i < digits; ++i) {
    out[digits - 1 - i] = hex_digit(v >> (kNibbleBits * i));
  }
}

/// @retval false  a character is not a hex digit
bool read_hex(const char* text, std::size_t digits, std::uint32_t& out) {
  out = 0;
  for (std::size_t i = 0; i < digits; ++i) {
    const int v = hex_value(text[i]);
    if (v == kNotHex) {
      return false;
    }
    out = (out << kNibbleBits) | static_cast<std::uint32_t>(v);
  }
  return true;
}

}  // namespace

std::size_t encode(const can::Frame& f, char* out, std::size_t size) {
  const std::size_t id_digits = f.extended ? kExtendedIdDigits : kStandardIdDigits;
  const std::uint32_t max_id = f.extended ? kMaxExtendedId : kMaxStandardId;
  const std::size_t data_digits = f.remote ? 0 : kDigitsPerByte * f.dlc;
  const std::size_t length = 1 + id_digits + 1 + data_digits + 1;
  if (f.id > max_id || f.dlc > kMaxDlc || out == nullptr || size < length) {
    return 0;
  }
  char* p = out;
  *p++ = f.remote ? (f.extended ? 'R' : 'r') : (f.extended ? 'T' : 't');
  put_hex(f.id, id_digits, p);
  p += id_digits;
  *p++ = static_cast<char>('0' + f.dlc);
  for (std::size_t i = 0; i < data_digits / kDigitsPerByte; ++i, p += kDigitsPerByte) {
    put_hex(f.data[i], kDigitsPerByte, p);
  }
  *p++ = kEndOfLine;
  return length;
}

std::size_t encode_bitrate(std::uint32_t bitrate_bps, char* out, std::size_t size) {
  constexpr std::size_t kLength = 3;  // S, the digit, CR
  for (std::size_t i = 0; i < sizeof kBitrates_bps / sizeof kBitrates_bps[0]; ++i) {
    if (kBitrates_bps[i] == bitrate_bps && out != nullptr && size >= kLength) {
      out[0] = 'S';
      out[1] = static_cast<char>('0' + static_cast<int>(i));
      out[2] = kEndOfLine;
      return kLength;
    }
  }
  return 0;
}

bool decode_frame(const char* line, std::size_t length, can::Frame& out) {
  if (length == 0) {
    return false;
  }
  const char kind = line[0];
  if (kind != 't' && kind != 'T' && kind != 'r' && kind != 'R') {
    return false;
  }
  can::Frame f{};
  f.extended = kind == 'T' || kind == 'R';
  f.remote = kind == 'r' || kind == 'R';
  const std::size_t id_digits = f.extended ? kExtendedIdDigits : kStandardIdDigits;
  std::uint32_t dlc = 0;
  if (length < 1 + id_digits + 1 || !read_hex(line + 1, id_digits, f.id) ||
      f.id > (f.extended ? kMaxExtendedId : kMaxStandardId) || !read_hex(line + 1 + id_digits, 1, dlc) ||
      dlc > kMaxDlc) {
    return false;
  }
  f.dlc = static_cast<std::uint8_t>(dlc);
  const std::size_t data_start = 1 + id_digits + 1;
  const std::size_t data_digits = f.remote ? 0 : kDigitsPerByte * f.dlc;
  const std::size_t rest = length - data_start;
  if (rest != data_digits && rest != data_digits + kTimestampDigits) {
    return false;
  }
  for (std::size_t i = 0; i < data_digits / kDigitsPerByte; ++i) {
    std::uint32_t byte = 0;
    if (!read_hex(line + data_start + kDigitsPerByte * i, kDigitsPerByte, byte)) {
      return false;
    }
    f.data[i] = static_cast<std::uint8_t>(byte);
  }
  std::uint32_t stamp = 0;
  if (rest != data_digits && !read_hex(line + data_start + data_digits, kTimestampDigits, stamp)) {
    return false;
  }
  out = f;
  return true;
}

Event Decoder::push(char byte, can::Frame& out) {
  if (byte == kBell) {
    length_ = 0;
    overflow_ = false;
    return Event::kError;
  }
  if (byte != kEndOfLine) {
    if (length_ < kMaxLine) {
      line_[length_++] = byte;
    } else {
      overflow_ = true;
    }
    return Event::kNone;
  }
  return finish(out);
}

Event Decoder::finish(can::Frame& out) {
  const std::size_t length = length_;
  const bool overflow = overflow_;
  length_ = 0;
  overflow_ = false;
  if (!overflow && length == 0) {
    return Event::kOk;
  }
  if (!overflow && length == 1 && (line_[0] == 'z' || line_[0] == 'Z')) {
    return Event::kTxDone;
  }
  if (!overflow && decode_frame(line_, length, out)) {
    return Event::kFrame;
  }
  ++malformed_;
  return Event::kMalformed;
}

}  // namespace robotenis::mcu::slcan
