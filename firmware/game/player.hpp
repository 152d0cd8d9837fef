// The firmware's player: camera detections in, run-time targets out. Two
// tasks in the controller's scheduler, after the controller's own:
//
//   ball   every tick: the detections that arrived (DetectionInbox, filled by
//          the receiver: the simulation's cameras, the board's UDP link) into
//          the ball estimator, at their exposure times
//   hit    every tick with a new estimate: the hit planner on it, and its hit
//          as a target into the controller's inbox when it moved enough from
//          the one sent before (newest wins), until the hit is too close to
//          refine (freeze lead); after the hit time the estimator is reset and
//          the player waits for the next serve (a ball coming towards the robot)
//
// The robot goes back to its ready point by itself after each target (the
// target plan's way back). Time: the detections' stamps are on the vision
// computer's clock; motion clock = vision clock + vision_to_motion_s.
// Allocation-free, bounded: one plan per camera frame at most.
#pragma once

#include <array>
#include <cstdint>

#include "controller/controller.hpp"
#include "game/ball_estimator.hpp"
#include "game/detection.hpp"
#include "game/hit_planner.hpp"
#include "game/scene.hpp"
#include "scheduler/scheduler.hpp"

namespace robotenis::game {

// The defaults: what 200 serves of the SPEC's scene were measured with (docs/game.md).
// NOLINTBEGIN(readability-magic-numbers)
struct PlayerConfig {
  BallEstimatorConfig estimator{};
  HitPlannerConfig planner{};
  /// A new plan is sent only when its hit moved by more than one of these from the one sent.
  double refine_position_m = 0.002;
  double refine_velocity_mps = 0.02;
  double refine_time_s = 0.002;
  /// Plans at most this often (the cameras deliver every 5 ms): each plan costs the hit planner's
  /// search and, when it moves the hit, the controller's planning of the new target. [s]
  double plan_interval_s = 0.01;
  /// No refinement closer than this to the hit time: the robot flies what it has. [s]
  double freeze_lead_s = 0.03;
  /// After the hit time, the player waits this long before it takes a new serve. [s]
  double after_hit_s = 0.05;
  /// A ball coming whose track is lost for this long is given up (no hit planned). [s]
  double give_up_s = 0.3;
  /// motion clock = detection time stamp + this. [s]
  double vision_to_motion_s = 0.0;
};
// NOLINTEND(readability-magic-numbers)

/// @retval kInvalidArgument  a field out of its domain (`what` says which)
Result<void> validate(const PlayerConfig& config);

enum class PlayerPhase : std::uint8_t {
  kWaiting,    // no ball coming: the robot at its ready point
  kTracking,   // a ball coming: planning and refining the hit
  kCommitted,  // the hit too close to refine: the robot flies the last target
  kAfterHit,   // past the hit time: waiting for the next serve
};

const char* to_string(PlayerPhase p);

struct PlayerCounters {
  std::uint64_t detections = 0;          // taken from the inbox
  std::uint64_t detections_refused = 0;  // the estimator could not use them (its error counted)
  std::uint64_t plans = 0;               // hit plans made
  std::uint64_t plans_refused = 0;       // the hit planner found no hit
  std::uint64_t targets_sent = 0;        // into the controller's inbox
  std::uint64_t targets_dropped = 0;     // the controller's inbox was full
  std::uint64_t serves = 0;              // balls taken as coming towards the robot
  /// The hit planner's refusals by reason (HitRefusal's values index it).
  std::array<std::uint64_t, kHitRefusals> refusals{};
};

class Player {
 public:
  /// For `scene`, the robot's workspace (params.limits) and `config`, sending
  /// targets to `controller` (which must outlive the player).
  /// @retval the configuration's error, the estimator's or the hit planner's
  Result<void> configure(const GameScene& scene, const RobotParams& params, const PlayerConfig& config,
                         Controller& controller);

  /// Adds the tasks `ball` and `hit` (after the controller's: they see this tick's motion clock).
  /// @retval kNotReady  not configured; the scheduler's error
  Status add_tasks(Scheduler& s);

  /// Where the receiver puts the detections (one producer).
  DetectionInbox& detections() { return inbox_; }

  PlayerPhase phase() const { return phase_; }
  const BallEstimator& estimator() const { return estimator_; }
  /// The last plan sent (valid once targets_sent > 0).
  const HitPlan& last_sent() const { return sent_; }
  /// The id of the last target sent (0: none yet).
  std::uint32_t last_target_id() const { return next_id_ - 1; }
  const PlayerCounters& counters() const { return counters_; }

  Status task_ball(const TickContext& tick);
  Status task_hit(const TickContext& tick);

 private:
  bool differs(const HitPlan& p) const;
  /// The phase before planning at `now`; false when there is nothing to plan on.
  bool ready_to_plan(double now);
  /// The plan `p` into the controller's inbox if it moved enough.
  Status send(const HitPlan& p, double now);

  GameScene scene_{};
  PlayerConfig config_{};
  Controller* controller_ = nullptr;
  BallEstimator estimator_{};
  HitPlanner planner_{};
  DetectionInbox inbox_{};
  PlayerPhase phase_ = PlayerPhase::kWaiting;
  std::uint64_t planned_updates_ = 0;
  double lost_since_s_ = -1.0;
  double planned_at_s_ =
      -1e9;  // the motion time of the last plan  // the motion time the track was lost at while a ball was coming (-1:
             // not lost)  // the estimator's update count the last plan was made on
  HitPlan sent_{};
  bool have_sent_ = false;
  std::uint32_t next_id_ = 1;
  PlayerCounters counters_{};
};

}  // namespace robotenis::game
