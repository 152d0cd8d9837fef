// Three simulated CiA 402 drives on a MemoryBus, wired to the software plant:
// the plant's drive input comes from the drives' latched targets, the drives'
// position actual from the plant's encoders.
//
// Per tick k (t_k = k x period), in lock step, one thread:
//   bus.set_time_us(t_k)
//   master.read(t_k, feedback)     TPDOs of SYNC k-1, positions sampled at t_k
//   controller computes
//   master.write(t_k, cmd_k)       SDO / NMT, RPDO1 x 3, SYNC k
//   drives.advance_one_tick(t_k):
//     process_frames(t_k)          the drives latch cmd_k at SYNC k
//     plant.tick()                 integrates [t_k, t_k+1] with cmd_{k-1}
//     publish_feedback()           positions sampled at t_k+1 -> TPDOs of SYNC k;
//                                  plant input := cmd_k, acting over [t_k+1, t_k+2]
// SYNC k is so modelled at the boundary t_k+1: the drives sample and latch
// there. The result is the DrivePort contract, the same one-tick delay as the
// direct drives: read() at tick k returns the position at t_k, and the command
// written at tick k acts from tick k+1 on.
#pragma once

#include <array>
#include <cstdint>
#include <memory>

#include "drivers/can/memory_bus.hpp"
#include "host_sim/canopen/simulated_drive.hpp"
#include "host_sim/plant.hpp"
#include "params/robot_params.hpp"

namespace robotenis::host_sim {

class SimulatedDriveBus {
 public:
  /// Attaches three endpoints to `bus` (node ids from params.can.node_ids) and
  /// wires them to `plant`. Allocates here only. The drive's positions start
  /// from the plant's current encoder counts.
  SimulatedDriveBus(can::MemoryBus& bus, Plant& plant, const RobotParams& params,
                    std::uint64_t quick_stop_time_us = 100000);
  /// The same on three buses of the caller's (e.g. one SocketCAN socket per
  /// drive, as robotenis-plant does); endpoint() is not available then.
  SimulatedDriveBus(const std::array<can::CanBus*, kNumArms>& buses, Plant& plant, const RobotParams& params,
                    std::uint64_t quick_stop_time_us = 100000, std::uint64_t sync_timeout_us = 10000);

  /// 1. The drives take their frames (NMT, SDO, RPDO1, SYNC) and send heartbeats.
  void process_frames(std::uint64_t now_us);
  /// 1 for one control period of a backlog: each drive takes its frames up to and
  /// including its next SYNC, the later ones left queued. True when drive 1 took a SYNC.
  bool process_frames_to_sync(std::uint64_t now_us);
  /// 3. After plant.tick(): the encoder counts to the drives, the TPDOs due for
  ///    the last SYNC, the drives' latched targets to the plant's drive input.
  void publish_feedback();
  /// plant.tick() (unless the brakes hold every arm still), then 3: the rest of a
  /// period once its SYNC is taken.
  void finish_period();
  /// 1, then finish_period(): the drives' part of one tick.
  void advance_one_tick(std::uint64_t now_us);

  SimulatedCia402Drive& node(int axis) { return *nodes_[static_cast<std::size_t>(axis)]; }
  const SimulatedCia402Drive& node(int axis) const { return *nodes_[static_cast<std::size_t>(axis)]; }
  /// The drive endpoints, e.g. to force one bus-off (memory-bus construction only).
  can::MemoryBus::Endpoint& endpoint(int axis) { return *endpoints_[static_cast<std::size_t>(axis)]; }
  /// Holding brakes: while no drive is enabled the arms are held and the plant
  /// does not move (as a real robot's brakes hold it; off by default).
  void set_brakes(bool on) { brakes_ = on; }

  /// Sensor faults of drive `axis` (0-based), from the next feedback on: the
  /// position it reports jumps by `counts` (motor side) and keeps the offset;
  /// or it stays at the value it reports now (a frozen encoder).
  void jump_encoder(int axis, std::int64_t counts) { encoder_offset_[static_cast<std::size_t>(axis)] += counts; }
  void freeze_encoder(int axis);

  /// plant.set_drive_input() refusals (a non-finite velocity; never expected).
  std::uint64_t input_refused() const { return input_refused_; }

 private:
  void add_node(std::size_t i, can::CanBus& bus, const RobotParams& params, std::uint64_t quick_stop_time_us,
                std::uint64_t sync_timeout_us);

  Plant& plant_;
  std::array<can::MemoryBus::Endpoint*, kNumArms> endpoints_{};
  std::array<std::unique_ptr<SimulatedCia402Drive>, kNumArms> nodes_{};
  std::uint64_t input_refused_ = 0;
  bool brakes_ = false;
  std::array<std::int64_t, kNumArms> encoder_offset_{};
  std::array<bool, kNumArms> encoder_frozen_{};
  std::array<std::int64_t, kNumArms> frozen_counts_{};
};

}  // namespace robotenis::host_sim
