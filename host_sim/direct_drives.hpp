// The in-process drives of the host simulation: a DrivePort whose three
// velocity-servo drives are the Plant's, with the same timing as the CANopen
// bus (drive_port.hpp):
//   tick k: read()  returns the encoder positions sampled at the start of
//                   tick k (the end of tick k−1's integration);
//           write() stores the command, which the plant applies from tick
//                   k+1 on (one tick of fieldbus delay);
//           advance_one_tick() then integrates the plant over tick k with
//                   the command that is due now (the one written at k−1).
// Enabling follows the same delay: after write() with `enable` = true at
// tick k, the drives produce torque during tick k+1 and read() reports them
// enabled from tick k+1 on; disabling is symmetric. A disabled drive
// produces no torque (its arm is free), unless the holding brakes are on:
// then, while every drive is disabled, the arms are held and the plant does
// not move (as the CAN drives' brakes, SimulatedDriveBus::set_brakes). No
// faults are simulated here.
// Nothing allocates after construction.
#pragma once

#include <cstdint>

#include "drive/drive_port.hpp"
#include "host_sim/plant.hpp"

namespace robotenis::host_sim {

struct DirectDrivesStats {
  std::uint64_t reads = 0;
  std::uint64_t writes = 0;           // accepted commands
  std::uint64_t rejected_writes = 0;  // non-finite velocities (kInvalidArgument)
  std::uint64_t ticks = 0;            // advance_one_tick() calls
};

class DirectDrives : public DrivePort {
 public:
  /// `plant` must outlive the drives. Starts disabled with zero velocity.
  explicit DirectDrives(Plant& plant);

  /// Integrates the plant over one control period with the command due now
  /// (written at the previous tick), then makes the latest written command
  /// the one due at the next tick. Call once per tick, after write().
  void advance_one_tick();

  /// Forgets both the due and the latest command (disabled, zero velocity)
  /// and clears the statistics. Call after Plant::reset() for a fresh run.
  void reset();

  /// Holding brakes: while no drive is enabled the plant is held (off by default).
  void set_brakes(bool on) { brakes_ = on; }

  /// The command the plant applies during the current tick.
  const DriveCommand& due_command() const { return due_; }
  const DirectDrivesStats& stats() const { return stats_; }

 private:
  /// @retval kOk  always: fresh encoder samples for all three axes
  Status DoRead(std::uint64_t now_us, DriveFeedback& out) override;
  /// @retval kOk               stored, applied from the next tick
  /// @retval kInvalidArgument  a velocity is not finite; nothing is stored
  Status DoWrite(std::uint64_t now_us, const DriveCommand& cmd) override;

  Plant& plant_;
  DriveCommand due_{};     // applied during the current tick
  DriveCommand latest_{};  // written during the current tick, due at the next
  DirectDrivesStats stats_{};
  bool brakes_ = false;
};

}  // namespace robotenis::host_sim
