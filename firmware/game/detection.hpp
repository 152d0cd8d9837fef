// What the vision computer sends for each synchronised exposure of the two
// cameras: the ball's centre in each image where it was found, and the
// exposure's time stamp (the vision computer's clock, which the game maps to
// the motion clock). Detections enter the core through a SpscQueue, as targets do.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>

#include "core/spsc_queue.hpp"
#include "game/camera.hpp"

namespace robotenis::game {

struct Detection {
  std::uint32_t frame = 0;     // the exposure's number
  double t_exposure_s = 0.0;   // when the exposure was taken
  std::array<bool, 2> seen{};  // found in camera 1, camera 2
  std::array<Pixel, 2> px{};   // where (meaningful only where seen)
};

inline constexpr std::size_t kDetectionInbox = 16;
using DetectionInbox = SpscQueue<Detection, kDetectionInbox>;

}  // namespace robotenis::game
