// Run-time targets: "be at p at t_arrive with velocity v", then back to rest at
// the ready point unless a newer target replaces the plan (newest wins). What
// enters the core (TargetRequest, through a SpscQueue from whoever received it:
// the simulation's replay, the firmware's UDP receiver, a bus frame handler) and
// what comes out of it (TargetEvent: accepted, rejected with a reason,
// superseded, met). Times are on the motion clock: 0 is the tick at which the
// robot, holding at the ready point, starts taking targets.
#pragma once

#include <cstdint>

#include "core/spsc_queue.hpp"
#include "kinematics/kinematics.hpp"

namespace robotenis {

struct TargetRequest {
  std::uint32_t id = 0;       // the sender's number for it (the UDP sequence number, the file's line)
  Vec3 p_m = Vec3::Zero();    // where to be
  double t_arrive_s = 0.0;    // when, on the motion clock
  Vec3 v_m_s = Vec3::Zero();  // with which velocity
};

enum class TargetVerdict : std::uint8_t {
  kAccepted,    // planned and validated; the plan in force from the next tick
  kRejected,    // not planned (reason); the plan in force goes on untouched
  kSuperseded,  // accepted earlier, replaced by a newer target before its arrival
  kMet,         // its arrival time passed with the plan flying it
};

/// Why a target was refused. The numeric values are part of the UDP protocol (docs/targets.md).
enum class TargetRejection : std::uint8_t {
  kNone = 0,
  kInvalid = 1,           // a non-finite number in the request
  kNotInFuture = 2,       // t_arrive not after the motion clock
  kTooSoon = 3,           // t_arrive closer than the minimum lead
  kTooFar = 4,            // t_arrive further ahead than the planner looks
  kOutsideWorkspace = 5,  // the plan (target, or the way to it or back) leaves the workspace
  kNoKinematics = 6,      // a point of the plan without inverse kinematics, or past a joint limit
  kSpeedLimit = 7,        // the plan exceeds the speed limit somewhere
  kAccelLimit = 8,        // the plan exceeds the acceleration limit somewhere
  kDriveLimit = 9,        // the plan needs more torque or joint rate than the drives give
  kNotReady = 10,         // the controller is not taking targets (not holding at the ready point, stopped)
  kQueueFull = 11,        // the inbox was full (counted by the receiver, never reached the planner)
};

const char* to_string(TargetVerdict v);
const char* to_string(TargetRejection r);

struct TargetEvent {
  std::uint32_t id = 0;
  TargetVerdict verdict = TargetVerdict::kRejected;
  TargetRejection reason = TargetRejection::kNone;
  std::uint64_t tick = 0;      // the controller tick it was decided at
  double motion_time_s = 0.0;  // the motion clock then
};

/// Targets waiting for the planner, and the planner's decisions on them.
inline constexpr std::size_t kTargetInbox = 16;
inline constexpr std::size_t kTargetEvents = 64;
using TargetInbox = SpscQueue<TargetRequest, kTargetInbox>;
using TargetEventQueue = SpscQueue<TargetEvent, kTargetEvents>;

}  // namespace robotenis
