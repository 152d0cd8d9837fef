#include "game/player.hpp"

#include <cmath>

namespace robotenis::game {

namespace {

bool positive(double x) { return std::isfinite(x) && x > 0.0; }

}  // namespace

Result<void> validate(const PlayerConfig& c) {
  if (!positive(c.refine_position_m)) {
    return make_error(Status::kInvalidArgument, "player: refine position must be > 0 (got %g m)", c.refine_position_m);
  }
  if (!positive(c.refine_velocity_mps)) {
    return make_error(Status::kInvalidArgument, "player: refine velocity must be > 0 (got %g m/s)",
                      c.refine_velocity_mps);
  }
  if (!positive(c.refine_time_s)) {
    return make_error(Status::kInvalidArgument, "player: refine time must be > 0 (got %g s)", c.refine_time_s);
  }
  if (!(std::isfinite(c.freeze_lead_s) && c.freeze_lead_s >= 0.0)) {
    return make_error(Status::kInvalidArgument, "player: freeze lead must be >= 0 (got %g s)", c.freeze_lead_s);
  }
  if (!(std::isfinite(c.after_hit_s) && c.after_hit_s >= 0.0)) {
    return make_error(Status::kInvalidArgument, "player: the wait after a hit must be >= 0 (got %g s)", c.after_hit_s);
  }
  if (!(std::isfinite(c.plan_interval_s) && c.plan_interval_s >= 0.0)) {
    return make_error(Status::kInvalidArgument, "player: the plan interval must be >= 0 (got %g s)", c.plan_interval_s);
  }
  if (!(std::isfinite(c.give_up_s) && c.give_up_s > 0.0)) {
    return make_error(Status::kInvalidArgument, "player: the give-up time must be > 0 (got %g s)", c.give_up_s);
  }
  if (!std::isfinite(c.vision_to_motion_s)) {
    return make_error(Status::kInvalidArgument, "player: the vision-to-motion clock offset is not a number");
  }
  return {};
}

const char* to_string(PlayerPhase p) {
  switch (p) {
    case PlayerPhase::kWaiting: return "waiting";
    case PlayerPhase::kTracking: return "tracking";
    case PlayerPhase::kCommitted: return "committed";
    case PlayerPhase::kAfterHit: return "after hit";
  }
  return "?";
}

Result<void> Player::configure(const GameScene& scene, const RobotParams& params, const PlayerConfig& config,
                               Controller& controller) {
  ROBOTENIS_TRY(validate(config));
  ROBOTENIS_TRY(estimator_.configure(scene, config.estimator));
  const Vec3 ws_min(params.limits.workspace_min_m[0], params.limits.workspace_min_m[1],
                    params.limits.workspace_min_m[2]);
  const Vec3 ws_max(params.limits.workspace_max_m[0], params.limits.workspace_max_m[1],
                    params.limits.workspace_max_m[2]);
  ROBOTENIS_TRY(planner_.configure(scene, ws_min, ws_max, config.planner));
  scene_ = scene;
  config_ = config;
  controller_ = &controller;
  phase_ = PlayerPhase::kWaiting;
  return {};
}

Status Player::add_tasks(Scheduler& s) {
  if (controller_ == nullptr) return Status::kNotReady;
  const Result<std::size_t> ball = s.add_task(
      "ball", [](void* c, const TickContext& t) { return static_cast<Player*>(c)->task_ball(t); }, this);
  if (!ball.ok()) return ball.status();
  const Result<std::size_t> hit = s.add_task(
      "hit", [](void* c, const TickContext& t) { return static_cast<Player*>(c)->task_hit(t); }, this);
  return hit.ok() ? Status::kOk : hit.status();
}

Status Player::task_ball(const TickContext& tick) {
  (void)tick;
  Detection d;
  Status last = Status::kOk;
  while (inbox_.pop(d)) {
    ++counters_.detections;
    const Result<void> r = estimator_.update(d);
    if (!r.ok()) {
      ++counters_.detections_refused;
      last = r.status();
    }
  }
  return last;
}

bool Player::differs(const HitPlan& p) const {
  if (!have_sent_) return true;
  return (p.platform_B - sent_.platform_B).norm() > config_.refine_position_m ||
         (p.platform_velocity_B - sent_.platform_velocity_B).norm() > config_.refine_velocity_mps ||
         std::fabs(p.t_hit_s - sent_.t_hit_s) > config_.refine_time_s;
}

bool Player::ready_to_plan(double now) {
  (void)estimator_.expire(now - config_.vision_to_motion_s);  // a track without detections for too long ends
  if ((phase_ == PlayerPhase::kTracking || phase_ == PlayerPhase::kCommitted) && have_sent_ &&
      now > sent_.t_hit_s + config_.after_hit_s) {
    phase_ = PlayerPhase::kAfterHit;
    estimator_.reset();
  }
  if (!estimator_.tracking()) {
    if (phase_ == PlayerPhase::kAfterHit) phase_ = PlayerPhase::kWaiting;
    // A coming ball whose track is lost: the target in force stays; given up after give_up_s without a track.
    if (phase_ == PlayerPhase::kTracking) {
      if (lost_since_s_ < 0.0) lost_since_s_ = now;
      if (!have_sent_ && now - lost_since_s_ > config_.give_up_s) phase_ = PlayerPhase::kWaiting;
    }
    return false;
  }
  lost_since_s_ = -1.0;
  if (estimator_.counters().updates == planned_updates_) return false;  // no estimate since the last plan
  if (phase_ == PlayerPhase::kTracking && now - planned_at_s_ < config_.plan_interval_s - 1e-9) return false;
  planned_updates_ = estimator_.counters().updates;
  if (phase_ == PlayerPhase::kWaiting || phase_ == PlayerPhase::kAfterHit) {
    // A new serve: a ball coming towards the robot. A ball going away (a return) is not ours.
    if (estimator_.state().v.x() >= 0.0) return false;
    phase_ = PlayerPhase::kTracking;
    have_sent_ = false;
    planner_.reset();
    ++counters_.serves;
  }
  return phase_ == PlayerPhase::kTracking;
}

Status Player::send(const HitPlan& p, double now) {
  if (have_sent_ && p.t_hit_s - now < config_.freeze_lead_s) {
    phase_ = PlayerPhase::kCommitted;
    return Status::kOk;
  }
  if (!differs(p)) return Status::kOk;
  TargetRequest r;
  r.id = next_id_;
  r.p_m = p.platform_B;
  r.t_arrive_s = p.t_hit_s;
  r.v_m_s = p.platform_velocity_B;
  if (!controller_->target_inbox().push(r)) {
    ++counters_.targets_dropped;
    return Status::kCapacityExceeded;
  }
  ++next_id_;
  ++counters_.targets_sent;
  sent_ = p;
  have_sent_ = true;
  return Status::kOk;
}

Status Player::task_hit(const TickContext& tick) {
  (void)tick;
  const double now = controller_->motion_time_s();
  if (!ready_to_plan(now)) return Status::kOk;
  planned_at_s_ = now;
  ++counters_.plans;
  const Result<HitPlan> plan = planner_.plan(estimator_.state(), estimator_.time_s() + config_.vision_to_motion_s);
  if (!plan.ok()) {
    ++counters_.plans_refused;
    const auto why = static_cast<std::size_t>(planner_.last_refusal());
    if (why < kHitRefusals) ++counters_.refusals[why];
    return Status::kOk;  // counted; the plan in force (if any) goes on
  }
  return send(plan.value(), now);
}

}  // namespace robotenis::game
