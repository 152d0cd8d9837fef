#include "controller/reference_generator.hpp"

namespace robotenis {

const MotionPath* ReferenceGenerator::path_of(const ReferencePlan& plan) const {
  return plan.kind == ReferenceKind::kTargets ? plan.path : motion_;
}

CartesianSample ReferenceGenerator::path_at(const ReferencePlan& plan, double tau_s) const {
  if (plan.kind == ReferenceKind::kApproach) return plan.approach.eval(tau_s);
  return path_of(plan)->eval(tau_s, hint_);
}

void ReferenceGenerator::fly(TickSignals& pins) {
  const ReferencePlan& plan = pins.plan;
  if (plan.stop && !stopping_) {
    stop_.begin(last_tau_ + period_, last_speed_);
    stopping_ = true;
  }
  double tau = 0.0;
  if (stopping_) {
    const PathStop::Samples s = stop_.step([&](double t) { return path_at(plan, t); });
    tau = stop_.path_time_s();
    pins.desired = s.now;
    pins.lead = s.lead;
  } else {
    // Time from the tick index, never accumulated: a run is exact and deterministic.
    tau = pins.tick > plan.start_tick ? static_cast<double>(pins.tick - plan.start_tick) * period_ : 0.0;
    if (plan.kind != ReferenceKind::kApproach) hint_ = path_of(plan)->piece_at(tau, hint_);
    pins.desired = path_at(plan, tau);
    pins.lead = path_at(plan, tau + lead_);
  }
  const bool targets = plan.kind == ReferenceKind::kTargets;
  const bool in_motion = plan.kind == ReferenceKind::kMotion || targets;
  const MotionPath* path = path_of(plan);
  if (in_motion) hint_ = path->piece_at(tau, hint_);
  pins.path_time_s = tau;
  // The target clock runs with the ticks, also while a stop slows the plan.
  const double origin_s =
      pins.tick > plan.origin_tick ? static_cast<double>(pins.tick - plan.origin_tick) * period_ : 0.0;
  pins.motion_time_s = targets ? origin_s : (in_motion ? tau : 0.0);
  pins.segment = in_motion && tau <= path->duration_s() ? path->segment_of_piece(hint_) + 1 : 0;
  pins.path_speed_m_s = pins.desired.v_m_s.norm();
  pins.path_at_rest = stopping_ && stop_.at_rest();
  last_tau_ = tau;
  last_speed_ = pins.path_speed_m_s;
}

void ReferenceGenerator::ramp(TickSignals& pins) const {
  const ReferencePlan& plan = pins.plan;
  const double tau = pins.tick > plan.start_tick ? static_cast<double>(pins.tick - plan.start_tick) * period_ : 0.0;
  pins.desired = plan.ramp.at(tau);
  pins.lead = plan.ramp.at(tau + lead_);
  pins.path_time_s = tau;
  pins.motion_time_s = 0.0;
  pins.segment = 0;
  pins.path_speed_m_s = pins.desired.v_m_s.norm();
  pins.path_at_rest = tau >= plan.ramp.duration_s();
}

void ReferenceGenerator::update(TickSignals& pins) {
  const ReferencePlan& plan = pins.plan;
  if (plan.kind != kind_ || plan.start_tick != start_tick_ || plan.path != path_) {
    // A new reference: it starts from its beginning, at full rate.
    kind_ = plan.kind;
    start_tick_ = plan.start_tick;
    path_ = plan.path;
    stopping_ = false;
    hint_ = 0;
    last_tau_ = 0.0;
    last_speed_ = 0.0;
  }
  const bool moving = (plan.kind == ReferenceKind::kMotion && motion_ != nullptr) ||
                      (plan.kind == ReferenceKind::kTargets && plan.path != nullptr) ||
                      plan.kind == ReferenceKind::kApproach;
  pins.reference_valid = plan.kind != ReferenceKind::kNone;
  if (plan.kind == ReferenceKind::kRamp) {
    ramp(pins);
    return;
  }
  if (moving) {
    fly(pins);
    return;
  }
  CartesianSample rest;
  rest.p_m = plan.hold_p_m;
  pins.desired = rest;
  pins.lead = rest;
  pins.path_time_s = 0.0;
  pins.motion_time_s = 0.0;
  pins.segment = 0;
  pins.path_speed_m_s = 0.0;
  pins.path_at_rest = true;
}

}  // namespace robotenis
