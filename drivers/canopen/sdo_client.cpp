#include "drivers/canopen/sdo_client.hpp"

namespace robotenis::canopen {

const char* to_string(SdoState s) {
  switch (s) {
    case SdoState::kIdle: return "idle";
    case SdoState::kWaiting: return "waiting";
    case SdoState::kDone: return "done";
    case SdoState::kAborted: return "aborted";
    case SdoState::kTimedOut: return "timed out";
  }
  return "unknown";
}

Status SdoClient::start(can::CanBus& bus, std::uint64_t now_us, const SdoMessage& m) {
  if (state_ != SdoState::kIdle) {
    return Status::kNotReady;
  }
  can::Frame f;
  ROBOTENIS_TRY(encode_sdo_request(node_, m, f));
  ROBOTENIS_TRY(bus.send(f));
  state_ = SdoState::kWaiting;
  pending_ = m.kind;
  index_ = m.index;
  subindex_ = m.subindex;
  started_us_ = now_us;
  return Status::kOk;
}

Status SdoClient::start_download(can::CanBus& bus, std::uint64_t now_us, std::uint16_t index, std::uint8_t subindex,
                                 std::uint32_t value, std::uint8_t size) {
  SdoMessage m;
  m.kind = SdoKind::kDownloadRequest;
  m.index = index;
  m.subindex = subindex;
  m.value = value;
  m.size = size;
  return start(bus, now_us, m);
}

Status SdoClient::start_upload(can::CanBus& bus, std::uint64_t now_us, std::uint16_t index, std::uint8_t subindex) {
  SdoMessage m;
  m.kind = SdoKind::kUploadRequest;
  m.index = index;
  m.subindex = subindex;
  return start(bus, now_us, m);
}

bool SdoClient::on_response(const SdoMessage& m) {
  if (state_ != SdoState::kWaiting || m.index != index_ || m.subindex != subindex_) {
    return false;
  }
  if (m.kind == SdoKind::kAbort) {
    state_ = SdoState::kAborted;
    abort_code_ = m.abort_code;
    return true;
  }
  const bool matches = (pending_ == SdoKind::kDownloadRequest && m.kind == SdoKind::kDownloadResponse) ||
                       (pending_ == SdoKind::kUploadRequest && m.kind == SdoKind::kUploadResponse);
  if (!matches) {
    return false;
  }
  state_ = SdoState::kDone;
  if (m.kind == SdoKind::kUploadResponse) {
    value_ = m.value;
    size_ = m.size;
  }
  return true;
}

SdoState SdoClient::poll(can::CanBus& bus, std::uint64_t now_us) {
  if (state_ == SdoState::kWaiting && now_us >= started_us_ && now_us - started_us_ >= timeout_us_) {
    state_ = SdoState::kTimedOut;
    SdoMessage abort;
    abort.kind = SdoKind::kAbort;
    abort.index = index_;
    abort.subindex = subindex_;
    abort.abort_code = kAbortTimeout;
    can::Frame f;
    if (encode_sdo_request(node_, abort, f) == Status::kOk) {
      (void)bus.send(f);  // best effort: the server may be gone
    }
  }
  return state_;
}

}  // namespace robotenis::canopen
