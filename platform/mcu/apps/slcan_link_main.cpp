// robotenis-slcan-link: the serial CAN link end to end, the first step of
// the processor-in-the-loop run. Opens the SLCAN link on UART1, sends
// kFrames frames of every shape the CANopen master uses (RPDOs, SYNC, SDO,
// NMT), and expects the host peer (tools/mcu/slcan_peer.py) to answer each
// with the same frame under id + 1. The CPU sleeps in WFI until UART1's
// receive interrupt brings bytes. Exit 0 when every answer came back intact.
#include <cstdint>

#include "board/mps2-an500/slcan_uart_bus.hpp"
#include "common/board.hpp"
#include "common/console.hpp"
#include "common/mmio.hpp"
#include "common/runtime.hpp"

namespace robotenis::mcu {
namespace {

constexpr int kFrames = 64;
constexpr std::uint32_t kBitrate_bps = 1'000'000;
constexpr std::uint32_t kFirstId = 0x200;  // RPDO1 of node 0 and up
constexpr std::uint32_t kIdSpan = 0x500;
constexpr std::uint8_t kMaxDlc = 8;
constexpr std::uint32_t kByteStride = 37;
constexpr std::uint64_t kNsPerUs = 1000;

BoardClock g_clock;
std::uint64_t micros() { return g_clock.now_ns() / kNsPerUs; }
SlcanUartBus g_bus(&micros);

can::Frame frame_number(int k) {
  can::Frame f;
  const auto u = static_cast<std::uint32_t>(k);
  f.id = kFirstId + (u * kByteStride) % kIdSpan;
  f.dlc = static_cast<std::uint8_t>(u % (kMaxDlc + 1));
  for (std::uint8_t i = 0; i < f.dlc; ++i) {
    f.data[i] = static_cast<std::uint8_t>(u * kByteStride + i);
  }
  return f;
}

bool is_answer(const can::Frame& got, const can::Frame& sent) {
  bool same = got.id == sent.id + 1 && got.dlc == sent.dlc && !got.extended && !got.remote;
  for (std::uint8_t i = 0; same && i < sent.dlc; ++i) {
    same = got.data[i] == sent.data[i];
  }
  return same;
}

/// Sleeps until the next frame arrives.
can::Frame wait_frame() {
  can::Frame f;
  while (g_bus.receive(f) != Status::kOk) {
    wait_for_interrupt();
  }
  return f;
}

}  // namespace
}  // namespace robotenis::mcu

extern "C" void Uart1Rx_Handler() { robotenis::mcu::g_bus.on_receive_interrupt(); }
extern "C" void Uart1Tx_Handler() { robotenis::mcu::g_bus.on_transmit_interrupt(); }

int mcu_main() {
  using namespace robotenis;
  using namespace robotenis::mcu;
  put("robotenis-slcan-link: SLCAN over UART1, receive interrupt and WFI\n");
  if (!g_bus.open(kBitrate_bps).ok()) {
    return static_cast<int>(kExitTestFailed);
  }
  enable_interrupts();
  int good = 0;
  for (int k = 0; k < kFrames; ++k) {
    const can::Frame sent = frame_number(k);
    if (g_bus.send(sent) != Status::kOk) {
      break;
    }
    good += is_answer(wait_frame(), sent) ? 1 : 0;
  }
  const can::BusCounters& c = g_bus.counters();
  put_kv("frames_sent", c.frames_sent);
  put_kv("answers_intact", static_cast<std::uint64_t>(good));
  put_kv("frames_received", c.frames_received);
  put_kv("adapter_ok", g_bus.answers_ok());
  put_kv("adapter_tx_done", g_bus.tx_done());
  put_kv("malformed", c.malformed);
  put_kv("rx_dropped", c.rx_dropped);
  const bool ok = good == kFrames && c.malformed == 0 && c.rx_dropped == 0 && g_bus.answers_ok() >= 2;
  put(ok ? "robotenis-slcan-link: PASS\n" : "robotenis-slcan-link: FAIL\n");
  return static_cast<int>(ok ? kExitOk : kExitTestFailed);
}
