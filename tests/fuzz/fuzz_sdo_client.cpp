// The SDO client (drivers/canopen/sdo_client.*): the input is a sequence of
// operations: start a download or an upload (any object, size 0..5), deliver
// a response (any frame through decode_sdo_response, or one forged to match
// the transfer), advance time and poll, clear. Properties, against a model of
// the transfer the harness keeps itself:
//   - a start when not idle, or with a bad size, is refused and sends nothing;
//     an accepted one sends exactly one request that decodes to what was asked;
//   - a response changes the state only when it answers the transfer in
//     progress (its object, its kind, or an abort); an upload's value and an
//     abort's code are the response's;
//   - poll() times out exactly when timeout_us has passed since the start,
//     never before, and then sends one abort (0x05040000) for that object.
#include "drivers/canopen/sdo_client.hpp"
#include "fake_bus.hpp"
#include "fuzz_check.hpp"

namespace {

using robotenis::Status;
using robotenis::can::Frame;
using robotenis::fuzz::FakeBus;
using robotenis::fuzz::FuzzInput;
namespace co = robotenis::canopen;

constexpr std::uint8_t kNode = 5;
constexpr std::uint64_t kTimeout = 20000;

struct Model {
  bool waiting = false;
  bool upload = false;
  std::uint16_t index = 0;
  std::uint8_t sub = 0;
  std::uint64_t started = 0;
};

void start(FuzzInput& in, co::SdoClient& c, FakeBus& bus, Model& m, std::uint64_t now) {
  const bool upload = in.boolean();
  const std::uint16_t index = in.u16();
  const std::uint8_t sub = in.u8();
  const std::uint8_t size = in.u8() % 6;
  const std::uint32_t value = in.u32();
  const co::SdoState before = c.state();
  bus.clear_sent();
  const Status s = upload ? c.start_upload(bus, now, index, sub) : c.start_download(bus, now, index, sub, value, size);
  if (before != co::SdoState::kIdle) {
    FUZZ_CHECK(s == Status::kNotReady && bus.sent_count() == 0 && c.state() == before, "a start while busy");
    return;
  }
  if (!upload && (size < 1 || size > 4)) {
    FUZZ_CHECK(s != Status::kOk && bus.sent_count() == 0 && c.state() == co::SdoState::kIdle, "size %u taken", size);
    return;
  }
  if (bus.refuse_sends) {  // the bus's refusal comes back, and the client stays idle
    FUZZ_CHECK(s == Status::kWouldBlock && bus.sent_count() == 0 && c.state() == co::SdoState::kIdle, "refused");
    return;
  }
  FUZZ_CHECK(s == Status::kOk && bus.sent_count() == 1 && c.state() == co::SdoState::kWaiting, "a start refused");
  std::uint8_t node = 0;
  co::SdoMessage req;
  FUZZ_CHECK(co::decode_sdo_request(bus.sent(0), node, req) == Status::kOk && node == kNode, "the request");
  FUZZ_CHECK(req.index == index && req.subindex == sub, "the request's object");
  FUZZ_CHECK(req.kind == (upload ? co::SdoKind::kUploadRequest : co::SdoKind::kDownloadRequest), "the request's kind");
  if (!upload) FUZZ_CHECK(req.size == size && req.value == (value & co::sdo_value_mask(size)), "the request's value");
  m = Model{true, upload, index, sub, now};
}

void respond(FuzzInput& in, co::SdoClient& c, Model& m) {
  co::SdoMessage r;
  if (in.boolean()) {  // forged to the transfer, with an input-chosen kind
    const std::uint8_t k = in.u8() % 3;
    r.kind = k == 0 ? co::SdoKind::kDownloadResponse : (k == 1 ? co::SdoKind::kUploadResponse : co::SdoKind::kAbort);
    r.index = in.boolean() ? m.index : in.u16();
    r.subindex = in.boolean() ? m.sub : in.u8();
    r.size = static_cast<std::uint8_t>(1 + in.u8() % 4);
    r.value = in.u32() & co::sdo_value_mask(r.size);
    r.abort_code = in.u32();
  } else {  // any frame that decodes
    Frame f;
    f.id = co::kCobSdoResponseBase + kNode;
    f.dlc = 8;
    for (auto& b : f.data) b = in.u8();
    std::uint8_t node = 0;
    if (co::decode_sdo_response(f, node, r) != Status::kOk) return;
  }
  const co::SdoState before = c.state();
  const bool answers = m.waiting && r.index == m.index && r.subindex == m.sub &&
                       (r.kind == co::SdoKind::kAbort ||
                        r.kind == (m.upload ? co::SdoKind::kUploadResponse : co::SdoKind::kDownloadResponse));
  const bool taken = c.on_response(r);
  FUZZ_CHECK(taken == answers, "response taken %d, answers the transfer %d", taken, answers);
  if (!taken) {
    FUZZ_CHECK(c.state() == before, "a response that answers nothing changed the state");
    return;
  }
  m.waiting = false;
  if (r.kind == co::SdoKind::kAbort) {
    FUZZ_CHECK(c.state() == co::SdoState::kAborted && c.abort_code() == r.abort_code, "abort");
  } else {
    FUZZ_CHECK(c.state() == co::SdoState::kDone, "done");
    if (m.upload) FUZZ_CHECK(c.value() == r.value && c.value_size() == r.size, "the uploaded value");
  }
}

void poll(co::SdoClient& c, FakeBus& bus, Model& m, std::uint64_t now) {
  bus.clear_sent();
  const co::SdoState before = c.state();
  const co::SdoState s = c.poll(bus, now);
  const bool expired = m.waiting && now - m.started >= kTimeout;
  if (!expired) {
    FUZZ_CHECK(s == before && bus.sent_count() == 0, "a poll before the timeout acted");
    return;
  }
  FUZZ_CHECK(s == co::SdoState::kTimedOut, "no timeout after %llu us",
             static_cast<unsigned long long>(now - m.started));
  m.waiting = false;
  if (bus.refuse_sends) {  // the abort is best effort
    FUZZ_CHECK(bus.sent_count() == 0, "%s", "");
    return;
  }
  FUZZ_CHECK(bus.sent_count() == 1, "the timeout sent %zu frames", bus.sent_count());
  std::uint8_t node = 0;
  co::SdoMessage a;
  FUZZ_CHECK(co::decode_sdo_request(bus.sent(0), node, a) == Status::kOk && a.kind == co::SdoKind::kAbort &&
                 a.abort_code == co::kAbortTimeout && a.index == m.index && a.subindex == m.sub,
             "the timeout abort");
  m.waiting = false;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  FuzzInput in(data, size);
  FakeBus bus;
  co::SdoClient c;
  c.configure(kNode, kTimeout);
  Model m;
  std::uint64_t now = 0;
  while (!in.empty()) {
    switch (in.u8() % 5) {
      case 0: start(in, c, bus, m, now); break;
      case 1: respond(in, c, m); break;
      case 2:
        now += in.u16();  // time only goes forward
        poll(c, bus, m, now);
        break;
      case 3:
        c.clear();
        m.waiting = false;
        FUZZ_CHECK(c.state() == co::SdoState::kIdle, "clear");
        break;
      default: bus.refuse_sends = in.boolean(); break;
    }
  }
  return 0;
}
