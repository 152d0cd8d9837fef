// The trajectory task: the desired Cartesian motion of the tick, now and at the
// feed-forward lead instant, from the reference the sequencer plans (a hold, the
// approach segment, the motion) and, when the plan says stop, slowed along that
// path to rest (PathStop); or the stop ramp re-anchored at the measured state
// (StopRamp), which is its own path. In the target mode the path is the
// target planner's plan in force (ReferencePlan::path), which a replan swaps
// for a new one starting where the old one stands at that tick; the motion
// clock then counts the ticks from the plan's origin_tick.
//
// Reads:  tick, plan.   Writes: reference_valid, desired, lead, path_time_s,
//         motion_time_s, segment, path_speed_m_s, path_at_rest.
#pragma once

#include <cstdint>

#include "controller/tick_signals.hpp"
#include "trajectory/path_stop.hpp"
#include "trajectory/trajectory.hpp"

namespace robotenis {

class ReferenceGenerator {
 public:
  ReferenceGenerator() = default;
  /// lead_s: how far ahead the feed-forward sample is; stop_decel_m_s2 > 0.
  ReferenceGenerator(double period_s, double lead_s, double stop_decel_m_s2)
      : period_(period_s), lead_(lead_s), stop_(stop_decel_m_s2, period_s, lead_s) {}

  void set_motion(const MotionPath* motion) { motion_ = motion; }
  void update(TickSignals& pins);

 private:
  /// The path a plan flies: the target plan, or the loaded motion.
  const MotionPath* path_of(const ReferencePlan& plan) const;
  CartesianSample path_at(const ReferencePlan& plan, double tau_s) const;
  void fly(TickSignals& pins);
  void ramp(TickSignals& pins) const;

  double period_ = 0.0;
  double lead_ = 0.0;
  PathStop stop_{};
  const MotionPath* motion_ = nullptr;
  int hint_ = 0;  // the motion piece of the last sample (constant-time lookup)
  ReferenceKind kind_ = ReferenceKind::kNone;
  std::uint64_t start_tick_ = 0;
  const MotionPath* path_ = nullptr;
  bool stopping_ = false;
  double last_tau_ = 0.0;    // path time of the last tick's sample
  double last_speed_ = 0.0;  // its speed
};

}  // namespace robotenis
