#include "host_sim/canopen/simulated_drive_bus.hpp"

namespace robotenis::host_sim {

SimulatedDriveBus::SimulatedDriveBus(can::MemoryBus& bus, Plant& plant, const RobotParams& params,
                                     std::uint64_t quick_stop_time_us)
    : plant_(plant) {
  for (std::size_t i = 0; i < kNumArms; ++i) {
    endpoints_[i] = &bus.attach();
    add_node(i, *endpoints_[i], params, quick_stop_time_us, SimDriveOptions{}.sync_timeout_us);
  }
}

SimulatedDriveBus::SimulatedDriveBus(const std::array<can::CanBus*, kNumArms>& buses, Plant& plant,
                                     const RobotParams& params, std::uint64_t quick_stop_time_us,
                                     std::uint64_t sync_timeout_us)
    : plant_(plant) {
  for (std::size_t i = 0; i < kNumArms; ++i) add_node(i, *buses[i], params, quick_stop_time_us, sync_timeout_us);
}

void SimulatedDriveBus::add_node(std::size_t i, can::CanBus& bus, const RobotParams& params,
                                 std::uint64_t quick_stop_time_us, std::uint64_t sync_timeout_us) {
  SimDriveOptions o;
  o.sync_timeout_us = sync_timeout_us;
  o.node_id = params.can.node_ids[i];
  o.drive = params.drive;
  o.quick_stop_time_us = quick_stop_time_us;
  nodes_[i] = std::make_unique<SimulatedCia402Drive>(bus, o);
  nodes_[i]->set_position_counts(plant_.encoder_counts()[i]);
}

void SimulatedDriveBus::process_frames(std::uint64_t now_us) {
  for (auto& n : nodes_) {
    n->process(now_us);
  }
}

bool SimulatedDriveBus::process_frames_to_sync(std::uint64_t now_us) {
  bool first_took_sync = false;
  for (std::size_t i = 0; i < kNumArms; ++i) {
    const bool took = nodes_[i]->process(now_us, true);
    if (i == 0) first_took_sync = took;
  }
  return first_took_sync;
}

void SimulatedDriveBus::publish_feedback() {
  DriveInput in;
  for (std::size_t i = 0; i < kNumArms; ++i) {
    SimulatedCia402Drive& n = *nodes_[i];
    const std::int64_t counts = plant_.encoder_counts()[i] + encoder_offset_[i];
    n.set_position_counts(encoder_frozen_[i] ? frozen_counts_[i] : counts);
    n.publish_feedback();
    in.velocity_ref_rad_s[i] = n.velocity_ref_rad_s();
    in.enabled[i] = n.enabled();
    in.let_go[i] = n.power_state() == SimPowerState::kFault || n.power_state() == SimPowerState::kFaultReactionActive;
  }
  if (plant_.set_drive_input(in) != Status::kOk) {
    ++input_refused_;
  }
}

void SimulatedDriveBus::freeze_encoder(int axis) {
  const auto i = static_cast<std::size_t>(axis);
  if (encoder_frozen_[i]) return;
  encoder_frozen_[i] = true;
  frozen_counts_[i] = plant_.encoder_counts()[i] + encoder_offset_[i];
}

void SimulatedDriveBus::finish_period() {
  bool any_enabled = false;
  for (const auto& n : nodes_) any_enabled = any_enabled || n->enabled();
  if (!brakes_ || any_enabled || !plant_.braked_still(kBrakeHeldRate_rad_s)) plant_.tick();
  publish_feedback();
}

void SimulatedDriveBus::advance_one_tick(std::uint64_t now_us) {
  process_frames(now_us);
  finish_period();
}

}  // namespace robotenis::host_sim
