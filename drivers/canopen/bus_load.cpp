#include "drivers/canopen/bus_load.hpp"

namespace robotenis::canopen {

std::uint64_t frames_bits_on_wire(const can::Frame* frames, std::size_t n) {
  std::uint64_t bits = 0;
  for (std::size_t i = 0; i < n; ++i) {
    bits += can::frame_bits_on_wire(frames[i]);
  }
  return bits;
}

double bus_load(std::uint64_t bits, std::uint32_t bitrate_bps, double period_s) {
  if (bitrate_bps == 0 || !(period_s > 0.0)) {
    return 0.0;
  }
  return static_cast<double>(bits) / (static_cast<double>(bitrate_bps) * period_s);
}

}  // namespace robotenis::canopen
