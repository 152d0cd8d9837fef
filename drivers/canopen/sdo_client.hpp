// An SDO client for one server (node): expedited download (write) and upload
// (read), one transfer at a time, never blocking. A small state machine that
// the caller advances each cycle:
//
//   start_download() / start_upload()  send the request; state kWaiting
//   on_response()                      the decoded 0x580 + id frame; kDone or kAborted
//   poll()                             kTimedOut once timeout_us has passed
//                                      (it then sends the abort 0x05040000 to the server)
//   result() ... clear()               read the outcome, then back to kIdle
//
// Time comes in as arguments (µs); no clock is read.
#pragma once

#include <cstdint>

#include "core/status.hpp"
#include "drivers/can/can_bus.hpp"
#include "drivers/canopen/codec.hpp"

namespace robotenis::canopen {

enum class SdoState : std::uint8_t {
  kIdle,      // no transfer
  kWaiting,   // request sent, waiting for the response
  kDone,      // confirmed; for an upload, value() holds the data
  kAborted,   // the server aborted: abort_code()
  kTimedOut,  // no response within the timeout
};

const char* to_string(SdoState s);

class SdoClient {
 public:
  SdoClient() = default;
  void configure(std::uint8_t node, std::uint64_t timeout_us) {
    node_ = node;
    timeout_us_ = timeout_us;
    clear();
  }

  /// Writes `size` (1..4) bytes of `value` to index:subindex.
  /// @retval kOk               request sent, state kWaiting
  /// @retval kNotReady         a transfer is not finished or its result not cleared
  /// @retval kInvalidArgument  size outside 1..4
  /// @retval the bus's error   the request could not be sent (state unchanged)
  Status start_download(can::CanBus& bus, std::uint64_t now_us, std::uint16_t index, std::uint8_t subindex,
                        std::uint32_t value, std::uint8_t size);
  /// Reads index:subindex.
  /// @retval as start_download()
  Status start_upload(can::CanBus& bus, std::uint64_t now_us, std::uint16_t index, std::uint8_t subindex);

  /// A decoded response from this client's server.
  /// @return false when it does not answer the transfer in progress (no
  ///         transfer, another object, the wrong kind): the caller counts it.
  bool on_response(const SdoMessage& m);

  /// Checks the deadline; sends the timeout abort to the server once expired.
  SdoState poll(can::CanBus& bus, std::uint64_t now_us);

  SdoState state() const { return state_; }
  std::uint32_t value() const { return value_; }            // kDone of an upload
  std::uint8_t value_size() const { return size_; }         // bytes of that value
  std::uint32_t abort_code() const { return abort_code_; }  // kAborted
  void clear() {
    state_ = SdoState::kIdle;
    value_ = 0;
    size_ = 0;
    abort_code_ = 0;
  }

 private:
  Status start(can::CanBus& bus, std::uint64_t now_us, const SdoMessage& m);

  std::uint8_t node_ = 0;
  std::uint64_t timeout_us_ = 0;  // set by configure()
  SdoState state_ = SdoState::kIdle;
  SdoKind pending_ = SdoKind::kDownloadRequest;
  std::uint16_t index_ = 0;
  std::uint8_t subindex_ = 0;
  std::uint64_t started_us_ = 0;
  std::uint32_t value_ = 0;
  std::uint8_t size_ = 0;
  std::uint32_t abort_code_ = 0;
};

}  // namespace robotenis::canopen
